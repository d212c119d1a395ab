"""Step-response experiments of the electromechanical mechanism (paper Figs 9 and 11).

Plain functions returning data: the CLI and the report call them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.step_metrics import step_metrics
from ..errors import ConfigError
from ..solve import SimulationResult, SolverOptions, simulate
from ..systems.models.electromechanical import MechanismInputs, build_electromechanical, load_moment_signal
from ..systems.signals import Signal

__all__ = ["PumpLoad", "StepRun", "fit_lumped_pump", "check_angle", "check_step_request", "run_step", "friction_comparison", "excess_variation", "TRACE_COLUMNS"]

#: Columns written first to trace.csv (then every other signal).
TRACE_COLUMNS = [
    "command_deg",
    "swash_angle_deg",
    "nut_position_m",
    "motor_speed_rad_s",
    "motor_current_a",
    "motor_voltage_v",
    "drive_force_n",
    "friction_force_n",
    "stiffness_n_per_m",
]


@dataclass(frozen=True)
class StepRun:
    from_deg: float
    target_deg: float
    friction: bool
    result: SimulationResult
    metrics: dict


def check_step_request(params, target_deg: float, from_deg: float, duration_s: float) -> None:
    """A step needs two different angles within the plate's range and a duration in (0, 100] s."""
    check_angle("--target-deg", target_deg, params)
    check_angle("--from-deg", from_deg, params)
    if target_deg == from_deg:
        raise ConfigError(f"--target-deg = {target_deg}: equals --from-deg; a step needs two different angles")
    if not (0 < duration_s <= 100):
        raise ConfigError(f"--duration-s = {duration_s}: must be in (0, 100] s")


def check_angle(name: str, value_deg: float, params) -> None:
    gmax = math.degrees(params.swash_plate.max_angle_rad)
    if not math.isfinite(value_deg) or abs(value_deg) > gmax + 1e-9:
        raise ConfigError(f"{name} = {value_deg}: must be within +-{gmax:.4g} deg (swash_plate.max_angle_rad)")


@dataclass(frozen=True)
class PumpLoad:
    """Couple the per-chamber pump: its moment loads the mechanism. The pump runs ``pre_roll_s`` at the initial
    angle before the step (t < 0 in the trace) so the step starts from its periodic regime."""

    speed_rpm: float | None = None
    pressure_mpa: float | None = None
    pre_roll_s: float = 0.04
    #: "chambers": the per-chamber model in the same simulation; "lumped": its mean moment + ripple harmonics,
    #: fitted to a short per-chamber run at the target angle (systems/models/pump.py LumpedMoment: adequate while the
    #: control bandwidth is far below z n and no drive mode sits near z n or 2 z n)
    model: str = "chambers"


def run_step(
    params,
    *,
    target_deg: float,
    from_deg: float = 0.0,
    duration_s: float = 0.2,
    friction: bool = True,
    options: SolverOptions | None = None,
    pump: PumpLoad | None = None,
) -> StepRun:
    """Simulate a swash-angle step from rest at ``from_deg`` to ``target_deg`` applied at t = 0.

    With ``pump``, the mechanism drives the per-chamber pump model and carries its moment (one simulation).
    """
    check_step_request(params, target_deg, from_deg, duration_s)
    pre = 0.0 if pump is None else float(pump.pre_roll_s)
    if pre < 0:
        raise ConfigError(f"--pre-roll-s = {pre}: must be >= 0")
    command = (
        Signal.constant(math.radians(target_deg))
        if pre == 0
        else Signal.steps([-pre, 0.0], [math.radians(from_deg), math.radians(target_deg)])
    )
    inputs = MechanismInputs(
        command_rad=command,
        load_moment_nm=load_moment_signal(params),
        piezo_force_n=Signal.constant(params.piezo_preload.force_n),
    )
    if pump is not None and pump.model not in ("chambers", "lumped"):
        raise ConfigError(f"--pump-model {pump.model!r}: allowed 'chambers', 'lumped'")
    if pump is None:
        system = build_electromechanical(params, inputs, initial_angle_rad=math.radians(from_deg), friction=friction)
    elif pump.model == "lumped":
        lumped, omega = fit_lumped_pump(params, pump, target_deg if target_deg != 0 else from_deg)
        system = build_electromechanical(params, inputs, initial_angle_rad=math.radians(from_deg), friction=friction,
                                         t0=-pre, lumped_pump=lumped, pump_speed_rad_s=omega)
    else:
        from ..systems.models.coupled import build_coupled

        model = pump_held_at(params, from_deg, pump.speed_rpm, pump.pressure_mpa)
        system = build_coupled(params, inputs, model, initial_angle_rad=math.radians(from_deg), friction=friction,
                               t0=-pre)
    res = simulate(system, duration_s + pre, options, t_start_s=-pre,
                   description=f"step {from_deg:g} -> {target_deg:g} deg")
    metrics = drive_metrics(res, from_deg, target_deg)
    metrics["peak_voltage_v"] = float(np.max(np.abs(res["motor_voltage_v"][res.time_s >= 0.0])))
    return StepRun(from_deg, target_deg, friction, res, metrics)


def pump_held_at(params, angle_deg: float, speed_rpm: float | None, pressure_mpa: float | None):
    """The per-chamber pump model with its swash input held at ``angle_deg`` (the coupled system drives it), at
    ``speed_rpm`` and ``pressure_mpa`` (None: from [circuit])."""
    from ..systems.models.pump import SwashInput, pump_model

    return pump_model(
        params,
        swash=SwashInput.constant(math.radians(angle_deg)),
        speed_rad_s=None if speed_rpm is None else speed_rpm * math.pi / 30.0,
        delivery_pressure_pa=None if pressure_mpa is None else pressure_mpa * 1e6,
    )


def drive_metrics(res: SimulationResult, from_deg: float, target_deg: float) -> dict:
    """The step metrics of the trace after t = 0 (:func:`~swashplate.analysis.step_metrics.step_metrics`) plus
    peak motor speed, excess variation and peak nut deflection: what every mechanism step reports."""
    after = res.time_s >= 0.0
    metrics = step_metrics(res.time_s[after], res["swash_angle_deg"][after], from_deg, target_deg,
                           res["motor_current_a"][after])
    metrics["peak_speed_rad_s"] = float(np.max(np.abs(res["motor_speed_rad_s"][after])))
    metrics["excess_variation_deg"] = excess_variation(res["swash_angle_deg"][after])
    metrics["peak_nut_deflection_m"] = float(np.max(np.abs(res["nut_deflection_m"][after])))
    return metrics


def fit_lumped_pump(params, pump: PumpLoad, angle_deg: float):
    """LumpedMoment fitted to a 0.2 s per-chamber run at ``angle_deg`` (whole revolutions after start-up)."""
    from ..systems.models.pump import lumped_moment_from_result
    from .pump import run_pump

    ci = params.circuit
    rpm = pump.speed_rpm if pump.speed_rpm is not None else ci.shaft_speed_rad_s * 30.0 / math.pi
    mpa = pump.pressure_mpa if pump.pressure_mpa is not None else ci.delivery_pressure_pa / 1e6
    run = run_pump(params, speed_rpm=rpm, pressure_mpa=mpa, angle_deg=angle_deg, duration_s=max(0.2, 6 * 60 / rpm),
                   options=SolverOptions(progress=False))
    lm = lumped_moment_from_result(run.result, run.model.z, mpa * 1e6, ci.charge_pressure_pa, settle_revs=2)
    return lm, rpm * math.pi / 30.0


def excess_variation(y) -> float:
    """Total variation beyond the net change, sum|dy| - |y_end - y_0|: 0 for a monotone response.

    An oscillation measure independent of its frequency (each full oscillation of amplitude a adds 4a).
    """
    y = np.asarray(y, dtype=float)
    return float(np.sum(np.abs(np.diff(y))) - abs(y[-1] - y[0]))


def friction_comparison(params, *, target_deg=18.0, from_deg=0.0, duration_s=0.2, options=None) -> dict[str, StepRun]:
    """The paper's Fig. 11: the same step with the LuGre nut friction on and off."""
    return {
        "with_friction": run_step(
            params, target_deg=target_deg, from_deg=from_deg, duration_s=duration_s, friction=True, options=options
        ),
        "without_friction": run_step(
            params, target_deg=target_deg, from_deg=from_deg, duration_s=duration_s, friction=False, options=options
        ),
    }
