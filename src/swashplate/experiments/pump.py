"""Pump experiments: plain functions returning data and a summary (no files, no printing).

:func:`run_pump` runs the per-chamber pump at a fixed swash angle, speed and working pressure and summarises
it over whole revolutions after the start-up transient. Conventions of the summary:

* ``mean_flow_l_min`` is the mean flow out of port A (negative over centre, where A is the suction line);
  ``flow_ripple_pct`` and ``volumetric_efficiency`` refer to the delivering port (A for γ ≥ 0, B for γ < 0).
* ``mean_delivery_pressure_mpa`` and ``pressure_ripple_mpa`` (peak-to-peak) refer to the delivering line.
* moments: positive tends to increase the swash angle; ripple values are peak-to-peak.
* the quantities of the Hopsan reference (``examples/hopsan_inline.toml``): delivery and suction line pressure
  (mean, min, max, p-p), delivering port flow (mean, min, max) and suction flow (into the pump, positive), chamber
  pressure range over every chamber, mean and p-p shaft torque at constant speed, the dominant frequency of the
  delivery flow and of the delivery pressure.
* ripple statistics (means, peak-to-peak, min/max of flow, pressure, moment and torque) do not depend on the
  output sample rate: :func:`run_pump` evaluates the solver's dense output at ``RIPPLE_POINTS_PER_REV`` points
  per revolution, uniform in time between the exact whole-revolution crossings of the analysis window (found by
  linear interpolation of the sampled shaft angle); ``ripple_sampling`` in the summary states it. (The max - min
  of a sampled trace depends on its rate: the valve plate's flow spikes are a few samples wide at common rates.)
  Spectra use the sampled trace over the same whole revolutions.
* ``volumetric_efficiency`` is the delivered over the geometric flow ``η_v = Q_out / (z A 2R tan|γ| n)``. It is not
  a leakage figure: it also counts the oil compressed in the chambers and carried back by the valve timing (and
  the volume the cavitation clamp adds), so it is below 1 with leakage off. Its parts are stated:
  ``leakage_loss_fraction = Q̄_leak / Q_geo`` (mean chamber leakage over the geometric flow) and
  ``compression_loss_fraction = 1 - η_v - leakage_loss_fraction`` (compression and everything else that is not
  leakage).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.ripple import fundamental, revolution_window, ripple, spectrum
from ..errors import ConfigError
from ..solve import SimulationResult, SolverOptions, simulate
from ..systems.models.pump import PumpModel, SwashInput, line_signals, pump_model, pump_system

__all__ = ["PumpRun", "run_pump", "summarise_pump", "pump_system_with_jacobian", "revolution_resampling", "SETTLE_REVS",
           "RIPPLE_POINTS_PER_REV"]

#: Revolutions discarded as start-up transient before ripple statistics.
SETTLE_REVS = 2
#: Dense-output points per shaft revolution for the ripple statistics (2^15: 1.2 us at 1500 rpm, so the
#: valve-plate flow spikes, ~0.1 ms wide, are resolved to well under 1 % of their height).
RIPPLE_POINTS_PER_REV = 32768


def revolution_resampling(angle_index: int, settle_revs: float, points_per_rev: int = RIPPLE_POINTS_PER_REV):
    """``resample(t, Y) -> times`` for :func:`~swashplate.solve.simulate`: ``points_per_rev`` points per
    revolution, uniform in time from the first whole revolution after ``settle_revs`` to the last complete one
    (crossing times interpolated linearly in the sampled shaft angle ``Y[angle_index]``); none if the shaft
    angle does not increase (the summary then falls back to the sampled trace)."""

    def resample(t, y):
        phi = np.asarray(y[angle_index], dtype=float)
        revs = (phi - phi[0]) / (2 * math.pi)
        start, end = math.ceil(settle_revs - 1e-9), math.floor(revs[-1] + 1e-9)
        if end - start < 1 or np.any(np.diff(revs) <= 0):
            return np.zeros(0)
        t0, t1 = np.interp([start, end], revs, t)
        n = (end - start) * points_per_rev
        return t0 + (t1 - t0) * np.arange(n) / n

    return resample


@dataclass(frozen=True)
class PumpRun:
    model: PumpModel
    result: SimulationResult
    summary: dict
    spectra: dict  # name -> (f_hz, amplitude)


def pump_system_with_jacobian(model: PumpModel, options: SolverOptions | None = None, atol: np.ndarray | None = None):
    """The pump's :class:`OdeSystem` with its compiled finite-difference Jacobian on ``OdeSystem.jac`` (what
    :func:`~swashplate.systems.models.pump.pump_system` gives: the composition generates it, steps from the states'
    absolute tolerances). Used by the scipy backends (LSODA, BDF, Radau): n + 1 right-hand sides in one compiled
    call per Jacobian instead of the backend's own differences, so fewer right-hand side calls for the same
    answer. ``options`` and ``atol`` are accepted for callers and not needed."""
    return pump_system(model)


def summarise_pump(model: PumpModel, result: SimulationResult, settle_revs: float = SETTLE_REVS) -> tuple[dict, dict]:
    """Summary dict (the CLI's summary.json keys) and the spectra of the delivering line's flow and pressure and of
    the swash moment (``delivery_flow``, ``delivery_pressure``, ``swash_moment``: ``(f_hz, amplitude)`` each)."""
    gamma = float(model.swash.angle_rad) if model.swash.kind == "constant" else float(np.median(result["swash_angle_rad"]))
    z = model.z
    omega = float(np.mean(result["shaft_speed_rad_s"]))
    n_hz = omega / (2 * math.pi)
    mask = revolution_window(result["shaft_angle_rad"], settle_revs)
    t = result.time_s[mask]
    deliver_b = gamma < 0
    line_a, line_b = line_signals(model)
    q_out = result["port_b_flow_m3_s"] if deliver_b else result["port_a_flow_m3_s"]
    p_del = result[line_b] if deliver_b else result[line_a]
    dense = result.metadata.get("resampled")
    if dense is not None and len(dense["time_s"]):
        sig, smask = dense["signals"], None
        sampling = (f"solver dense output, {len(dense['time_s']) // max(round((t[-1] - t[0]) * n_hz), 1)} points "
                    "per revolution, uniform in time over whole revolutions")
    else:
        sig, smask = result.signals, mask
        sampling = f"sampled trace, {1 / (result.time_s[1] - result.time_s[0]):.6g} Hz"
    qa = ripple(sig["port_a_flow_m3_s"], smask)
    qd = ripple(sig["port_b_flow_m3_s"] if deliver_b else sig["port_a_flow_m3_s"], smask)
    pr = ripple(sig[line_b] if deliver_b else sig[line_a], smask)
    ps = ripple(sig[line_a] if deliver_b else sig[line_b], smask)
    qs = ripple(sig["port_a_flow_m3_s"] if deliver_b else sig["port_b_flow_m3_s"], smask)
    chamber = [ripple(sig[f"chamber_pressure_{i + 1}_pa"], smask) for i in range(z)]
    mr = ripple(sig["swash_moment_nm"], smask)
    tr = ripple(sig["shaft_torque_nm"], smask)
    d_angle = z * model.piston_area_m2 * 2 * model.pitch_radius_m * math.tan(abs(gamma))  # z A 2R tan|γ|
    q_theory = d_angle * n_hz
    eta_v = qd.mean / q_theory if q_theory > 0 else None
    leak_frac = ripple(sig["leakage_flow_m3_s"], smask).mean / q_theory if q_theory > 0 else None
    spectra = {}
    f_min = 0.5 * n_hz
    for name, x in (
        ("delivery_flow", q_out),
        ("delivery_pressure", p_del),
        ("swash_moment", result["swash_moment_nm"]),
    ):
        spectra[name] = spectrum(t, x[mask])
    f_fund = fundamental(*spectra["delivery_flow"], f_min_hz=f_min) if abs(gamma) > 0 else None
    f_p = fundamental(*spectra["delivery_pressure"], f_min_hz=f_min) if abs(gamma) > 0 else None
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
        "delivery_pressure_min_mpa": pr.minimum / 1e6,
        "delivery_pressure_max_mpa": pr.maximum / 1e6,
        "pressure_ripple_fundamental_hz": f_p,
        "delivery_flow_min_l_min": qd.minimum * 6e4,
        "delivery_flow_max_l_min": qd.maximum * 6e4,
        "mean_suction_pressure_mpa": ps.mean / 1e6,
        "suction_pressure_min_mpa": ps.minimum / 1e6,
        "suction_pressure_max_mpa": ps.maximum / 1e6,
        "suction_pressure_ripple_mpa": ps.peak_to_peak / 1e6,
        "mean_suction_flow_l_min": -qs.mean * 6e4,
        "suction_flow_min_l_min": -qs.maximum * 6e4,
        "suction_flow_max_l_min": -qs.minimum * 6e4,
        "chamber_pressure_min_mpa": min(c.minimum for c in chamber) / 1e6,
        "chamber_pressure_max_mpa": max(c.maximum for c in chamber) / 1e6,
        "mean_swash_moment_nm": mr.mean,
        "swash_moment_ripple_nm": mr.peak_to_peak,
        "swash_moment_min_nm": mr.minimum,
        "swash_moment_max_nm": mr.maximum,
        "mean_shaft_torque_nm": tr.mean,
        "shaft_torque_ripple_nm": tr.peak_to_peak,
        "volumetric_efficiency": eta_v,
        "leakage_loss_fraction": leak_frac,
        "compression_loss_fraction": 1.0 - eta_v - leak_frac if eta_v is not None else None,
        "ripple_sampling": sampling,
        "analysis_window_s": [float(t[0]), float(t[-1])],
        "analysis_revolutions": round((t[-1] - t[0]) * n_hz),
        "settle_revs": settle_revs,
        "solver": result.stats.as_dict(),
        "sim_seconds_per_wall_second": float(result.time_s[-1] - result.time_s[0]) / result.stats.wall_time_s,
    }
    return summary, spectra


def _operating_point(params, speed_rpm: float | None, pressure_mpa: float | None) -> tuple[float, str, float, str]:
    """(speed in rpm for the duration check, where it is from, pressure in MPa, where it is from).

    ``None`` means "from the parameter file": ``circuit.shaft_speed_rad_s`` (or, when set,
    ``circuit.speed_table_csv``, whose mean speed sets the check) and ``circuit.delivery_pressure_pa``.
    """
    for name, v in (("speed_rpm", speed_rpm), ("pressure_mpa", pressure_mpa)):
        if v is not None and not (isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)):
            raise ConfigError(f"--{name.replace('_', '-')} = {v!r}: must be a finite number")
    ci = params.circuit
    if speed_rpm is not None:
        if speed_rpm <= 0:
            raise ConfigError(f"--speed-rpm = {speed_rpm}: must be positive (e.g. 1500)")
        speed, speed_from = float(speed_rpm), "--speed-rpm"
    elif ci.speed_table_csv:
        from ..params import check_referenced_files
        from ..params.files import referenced_files

        check_referenced_files(params)
        from ..io import read_csv_columns

        rpm = read_csv_columns(referenced_files(params)["circuit.speed_table_csv"], ("time_s", "speed_rpm"))["speed_rpm"]
        speed, speed_from = float(np.mean(rpm)), "circuit.speed_table_csv"
        if speed <= 0:
            raise ConfigError(f"circuit.speed_table_csv = {ci.speed_table_csv}: mean speed {speed:g} rpm; the pump "
                              "needs a positive speed (or give --speed-rpm)")
    else:
        speed, speed_from = ci.shaft_speed_rad_s * 30 / math.pi, "circuit.shaft_speed_rad_s"
        if speed <= 0:
            raise ConfigError(f"circuit.shaft_speed_rad_s = {ci.shaft_speed_rad_s}: the pump needs a positive shaft "
                              "speed; set it (157.08 rad/s = 1500 rpm) or give --speed-rpm")
    if pressure_mpa is not None:
        pressure, pressure_from = float(pressure_mpa), "--pressure-mpa"
    else:
        pressure, pressure_from = ci.delivery_pressure_pa / 1e6, "circuit.delivery_pressure_pa"
    return speed, speed_from, pressure, pressure_from


def run_pump(
    params,
    *,
    speed_rpm: float | None = None,
    pressure_mpa: float | None = None,
    angle_deg: float,
    duration_s: float,
    options: SolverOptions | None = None,
    settle_revs: float = SETTLE_REVS,
    leakage: bool | None = None,
) -> PumpRun:
    """Run the per-chamber pump at a fixed swash angle and return the result, summary and spectra.

    ``speed_rpm`` and ``pressure_mpa`` override the parameter file; ``None`` (the default) takes the operating
    point from ``[circuit]``: ``shaft_speed_rad_s`` or the ``speed_table_csv`` time series, and
    ``delivery_pressure_pa``. The summary says where each came from (``speed_from``, ``pressure_from``).
    """
    for name, v in (("angle_deg", angle_deg), ("duration_s", duration_s)):
        if not (isinstance(v, int | float) and math.isfinite(v)):
            raise ConfigError(f"--{name.replace('_', '-')} = {v!r}: must be a finite number")
    speed, speed_from, pressure, pressure_from = _operating_point(params, speed_rpm, pressure_mpa)
    n_hz = speed / 60.0
    need = (settle_revs + 1) / n_hz
    if duration_s < need:
        raise ConfigError(
            f"--duration-s = {duration_s}: too short for {settle_revs} settling + 1 whole revolution at "
            f"{speed:.6g} rpm ({speed_from}); use at least {need:.3g} s"
        )
    model = pump_model(
        params,
        swash=SwashInput.constant(math.radians(angle_deg)),
        speed_rad_s=None if speed_rpm is None else speed_rpm * math.pi / 30.0,
        delivery_pressure_pa=None if pressure_mpa is None else pressure_mpa * 1e6,
        leakage=leakage,
    )
    system = pump_system_with_jacobian(model, options)
    resample = revolution_resampling(system.state_names.index("pump.shaft_angle"), settle_revs)
    result = simulate(system, duration_s, options or SolverOptions(progress=False), description="pump",
                      resample=resample)
    summary, spectra = summarise_pump(model, result, settle_revs)
    summary.update(requested_pressure_mpa=pressure, pressure_from=pressure_from, speed_from=speed_from)
    return PumpRun(model=model, result=result, summary=summary, spectra=spectra)
