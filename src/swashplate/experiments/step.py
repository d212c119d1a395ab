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
from ..systems.electromechanical import MechanismInputs, build_electromechanical, load_moment_signal
from ..systems.signals import Signal

__all__ = ["StepRun", "run_step", "friction_comparison", "excess_variation", "TRACE_COLUMNS"]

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


def _check_angle(name: str, value_deg: float, params) -> None:
    gmax = math.degrees(params.swash_plate.max_angle_rad)
    if not math.isfinite(value_deg) or abs(value_deg) > gmax + 1e-9:
        raise ConfigError(f"{name} = {value_deg}: must be within +-{gmax:.4g} deg (swash_plate.max_angle_rad)")


def run_step(
    params,
    *,
    target_deg: float,
    from_deg: float = 0.0,
    duration_s: float = 0.2,
    friction: bool = True,
    options: SolverOptions | None = None,
) -> StepRun:
    """Simulate a swash-angle step from rest at ``from_deg`` to ``target_deg`` applied at t = 0."""
    _check_angle("--target-deg", target_deg, params)
    _check_angle("--from-deg", from_deg, params)
    if target_deg == from_deg:
        raise ConfigError(f"--target-deg = {target_deg}: equals --from-deg; a step needs two different angles")
    if not (0 < duration_s <= 100):
        raise ConfigError(f"--duration-s = {duration_s}: must be in (0, 100] s")
    inputs = MechanismInputs(
        command_rad=Signal.constant(math.radians(target_deg)),
        load_moment_nm=load_moment_signal(params),
        piezo_force_n=Signal.constant(params.piezo_preload.force_n),
    )
    system = build_electromechanical(params, inputs, initial_angle_rad=math.radians(from_deg), friction=friction)
    res = simulate(system, duration_s, options, description=f"step {from_deg:g} -> {target_deg:g} deg")
    metrics = step_metrics(res.time_s, res["swash_angle_deg"], from_deg, target_deg, res["motor_current_a"])
    metrics["peak_speed_rad_s"] = float(np.max(np.abs(res["motor_speed_rad_s"])))
    metrics["peak_voltage_v"] = float(np.max(np.abs(res["motor_voltage_v"])))
    metrics["excess_variation_deg"] = excess_variation(res["swash_angle_deg"])
    return StepRun(from_deg, target_deg, friction, res, metrics)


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
