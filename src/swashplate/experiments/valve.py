"""Step experiment of the valve-controlled baseline (paper Fig. 9), a plain function returning data."""

from __future__ import annotations

import math

import numpy as np

from ..analysis.step_metrics import step_metrics
from ..errors import ConfigError
from ..params import check_valve_baseline
from ..solve import SolverOptions, simulate
from ..systems.models.electromechanical import load_moment_signal
from ..systems.models.valve_controlled import ValveInputs, build_valve_controlled
from ..systems.signals import Signal
from .step import PumpLoad, StepRun, check_step_request, fit_lumped_pump

__all__ = ["run_valve_step", "VALVE_TRACE_COLUMNS"]

#: Columns written first to trace.csv (then every other signal).
VALVE_TRACE_COLUMNS = [
    "command_deg",
    "swash_angle_deg",
    "piston_position_m",
    "spool_command",
    "spool_position",
    "pressure_a_pa",
    "pressure_b_pa",
    "flow_a_m3_s",
    "hydraulic_force_n",
    "spring_force_n",
]


def run_valve_step(
    params,
    target_deg: float = 18.0,
    from_deg: float = 0.0,
    duration_s: float = 0.5,
    options: SolverOptions | None = None,
    pump: PumpLoad | None = None,
) -> StepRun:
    """Simulate a swash-angle step of the valve-controlled mechanism from rest at ``from_deg`` (step at t = 0).

    ``pump``: the pump's moment as its lumped model (``PumpLoad.model`` must be "lumped": mean + ripple fitted to a
    per-chamber run at the target angle, sign over centre), in addition to the [load] input.

    Metrics as :func:`swashplate.experiments.step.run_step` (rise 10-90 %, settling 2 %, overshoot % of the step)
    plus peak spool opening, peak chamber pressure and peak plate rate. ``StepRun.friction`` is True (the cradle
    friction of [swash_plate] is always on).
    """
    check_step_request(params, target_deg, from_deg, duration_s)
    check_valve_baseline(params)
    inputs = ValveInputs(Signal.constant(math.radians(target_deg)), load_moment_signal(params))
    lumped, omega = (None, 0.0)
    if pump is not None:
        if pump.model != "lumped":
            raise ConfigError("the valve-controlled mechanism carries the pump as its lumped moment: use model='lumped'")
        lumped, omega = fit_lumped_pump(params, pump, target_deg if target_deg != 0 else from_deg)
    system = build_valve_controlled(params, inputs, initial_angle_rad=math.radians(from_deg), lumped_pump=lumped,
                                    pump_speed_rad_s=omega)
    res = simulate(system, duration_s, options, description=f"valve step {from_deg:g} -> {target_deg:g} deg")
    metrics = step_metrics(res.time_s, res["swash_angle_deg"], from_deg, target_deg)
    rate = np.gradient(res["swash_angle_deg"], res.time_s)
    metrics["peak_spool_opening"] = float(np.max(np.abs(res["spool_position"])))
    metrics["peak_pressure_pa"] = float(max(np.max(res["pressure_a_pa"]), np.max(res["pressure_b_pa"])))
    metrics["min_pressure_pa"] = float(min(np.min(res["pressure_a_pa"]), np.min(res["pressure_b_pa"])))
    metrics["peak_rate_deg_s"] = float(np.max(np.abs(rate)))
    return StepRun(from_deg, target_deg, True, res, metrics)
