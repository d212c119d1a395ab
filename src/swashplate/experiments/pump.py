"""Pump experiments: plain functions returning data and a summary (no files, no printing).

:func:`run_pump` runs the per-chamber pump at a fixed swash angle, speed and working pressure and summarises
it over whole revolutions after the start-up transient. Conventions of the summary:

* ``mean_flow_l_min`` is the mean flow out of port A (negative over centre, where A is the suction line);
  ``flow_ripple_pct`` and ``volumetric_efficiency`` refer to the delivering port (A for γ ≥ 0, B for γ < 0).
* ``mean_delivery_pressure_mpa`` and ``pressure_ripple_mpa`` (peak-to-peak) refer to the delivering line.
* moments: positive tends to increase the swash angle; ripple values are peak-to-peak.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.ripple import fundamental, revolution_window, ripple, spectrum
from ..errors import ConfigError
from ..solve import SimulationResult, SolverOptions, simulate
from ..systems.pump import PumpModel, SwashInput, pump_jacobian, pump_model, pump_system

__all__ = ["PumpRun", "run_pump", "summarise_pump", "pump_system_with_jacobian", "SETTLE_REVS"]

#: Revolutions discarded as start-up transient before ripple statistics.
SETTLE_REVS = 2


@dataclass(frozen=True)
class PumpRun:
    model: PumpModel
    result: SimulationResult
    summary: dict
    spectra: dict  # name -> (f_hz, amplitude)


def pump_system_with_jacobian(model: PumpModel, options: SolverOptions | None = None, atol: np.ndarray | None = None):
    """The pump's :class:`OdeSystem` with its compiled finite-difference Jacobian on ``OdeSystem.jac``.

    Used by the scipy backends (LSODA, BDF, Radau): cuts the right-hand side calls by ~60 % and the wall time by
    ~25 % with LSODA (same answer). The compiled backends compute their own Jacobian in compiled code.
    """
    from dataclasses import replace

    from ..systems.pump import state_atol

    options = options or SolverOptions(progress=False)
    P = model.P
    arrs = model.arrays
    at = (state_atol(model) if atol is None else np.asarray(atol, dtype=float)) * options.atol_scale

    def jac(t, y):
        return pump_jacobian(t, y, P, *arrs, at)

    return replace(pump_system(model), jac=jac)


def summarise_pump(model: PumpModel, result: SimulationResult, settle_revs: float = SETTLE_REVS) -> tuple[dict, dict]:
    """Summary dict (the CLI's summary.json keys) and spectra of flow, pressure and moment."""
    gamma = float(model.swash.angle_rad) if model.swash.kind == "constant" else float(np.median(result["swash_angle_rad"]))
    z = model.z
    P = model.P
    omega = float(np.mean(result["shaft_speed_rad_s"]))
    n_hz = omega / (2 * math.pi)
    mask = revolution_window(result["shaft_angle_rad"], settle_revs)
    t = result.time_s[mask]
    deliver_b = gamma < 0
    q_out = result["port_b_flow_m3_s"] if deliver_b else result["port_a_flow_m3_s"]
    p_del = result["line_b_pressure_pa"] if deliver_b else result["delivery_pressure_pa"]
    qa = ripple(result["delivery_flow_m3_s"], mask)
    qd = ripple(q_out, mask)
    pr = ripple(p_del, mask)
    mr = ripple(result["swash_moment_nm"], mask)
    tr = ripple(result["shaft_torque_nm"], mask)
    d_angle = z * float(P[1]) * 2 * float(P[2]) * math.tan(abs(gamma))  # z A 2R tan|γ|
    q_theory = d_angle * n_hz
    spectra = {}
    f_min = 0.5 * n_hz
    for name, x in (
        ("delivery_flow_m3_s", q_out),
        ("delivery_pressure_pa", p_del),
        ("swash_moment_nm", result["swash_moment_nm"]),
    ):
        spectra[name] = spectrum(t, x[mask])
    f_fund = fundamental(*spectra["delivery_flow_m3_s"], f_min_hz=f_min) if abs(gamma) > 0 else None
    summary = {
        "displacement_cm3_per_rev": model.displacement_m3 * 1e6,
        "displacement_at_angle_cm3_per_rev": d_angle * 1e6,
        "swash_angle_deg": math.degrees(gamma),
        "shaft_speed_rpm": omega * 30 / math.pi,
        "mean_flow_l_min": qa.mean * 6e4,
        "theoretical_flow_l_min": math.copysign(q_theory * 6e4, gamma) if gamma != 0 else 0.0,
        "flow_ripple_pct": qd.ratio * 100 if math.isfinite(qd.ratio) and abs(gamma) > 0 else None,
        "flow_ripple_peak_to_peak_l_min": qd.peak_to_peak * 6e4,
        "flow_ripple_fundamental_hz": f_fund,
        "flow_ripple_fundamental_order": f_fund / n_hz if f_fund else None,
        "delivering_line": "B" if deliver_b else "A",
        "mean_delivery_pressure_mpa": pr.mean / 1e6,
        "pressure_ripple_mpa": pr.peak_to_peak / 1e6,
        "mean_swash_moment_nm": mr.mean,
        "swash_moment_ripple_nm": mr.peak_to_peak,
        "swash_moment_min_nm": mr.minimum,
        "swash_moment_max_nm": mr.maximum,
        "mean_shaft_torque_nm": tr.mean,
        "shaft_torque_ripple_nm": tr.peak_to_peak,
        "volumetric_efficiency": qd.mean / q_theory if q_theory > 0 else None,
        "analysis_window_s": [float(t[0]), float(t[-1])],
        "analysis_revolutions": round((t[-1] - t[0]) * n_hz),
        "settle_revs": settle_revs,
        "solver": result.stats.as_dict(),
        "sim_seconds_per_wall_second": float(result.time_s[-1] - result.time_s[0]) / result.stats.wall_time_s,
    }
    return summary, spectra


def run_pump(
    params,
    *,
    speed_rpm: float,
    pressure_mpa: float,
    angle_deg: float,
    duration_s: float,
    options: SolverOptions | None = None,
    settle_revs: float = SETTLE_REVS,
    leakage: bool | None = None,
) -> PumpRun:
    """Run the per-chamber pump at a fixed swash angle and return the result, summary and spectra."""
    for name, v in (("speed_rpm", speed_rpm), ("pressure_mpa", pressure_mpa), ("angle_deg", angle_deg), ("duration_s", duration_s)):
        if not (isinstance(v, int | float) and math.isfinite(v)):
            raise ConfigError(f"--{name.replace('_', '-')} = {v!r}: must be a finite number")
    if speed_rpm <= 0:
        raise ConfigError(f"--speed-rpm = {speed_rpm}: must be positive (e.g. 1500)")
    n_hz = speed_rpm / 60.0
    need = (settle_revs + 1) / n_hz
    if duration_s < need:
        raise ConfigError(
            f"--duration-s = {duration_s}: too short for {settle_revs} settling + 1 whole revolution at "
            f"{speed_rpm} rpm; use at least {need:.3g} s"
        )
    model = pump_model(
        params,
        swash=SwashInput.constant(math.radians(angle_deg)),
        speed_rad_s=speed_rpm * math.pi / 30.0,
        delivery_pressure_pa=pressure_mpa * 1e6,
        leakage=leakage,
    )
    system = pump_system_with_jacobian(model, options)
    result = simulate(system, duration_s, options or SolverOptions(progress=False), description="pump")
    summary, spectra = summarise_pump(model, result, settle_revs)
    return PumpRun(model=model, result=result, summary=summary, spectra=spectra)
