"""Positive <-> negative full-displacement switching with and without stiffness compensation (Figs 12-13)."""

from __future__ import annotations

import math

import numpy as np

from ..analysis.step_metrics import step_metrics
from ..solve import SolverOptions, simulate
from ..systems.compensated import build_compensated
from ..systems.electromechanical import MechanismInputs, load_moment_signal
from ..systems.pump import SwashInput, pump_model
from ..systems.signals import Signal
from .step import StepRun, check_angle, excess_variation

__all__ = ["run_switching", "switching_comparison"]


def run_switching(
    params,
    *,
    compensation: bool,
    from_deg: float = 18.0,
    target_deg: float = -18.0,
    duration_s: float = 0.15,
    speed_rpm: float | None = None,
    pressure_mpa: float | None = None,
    pre_roll_s: float = 0.04,
    options: SolverOptions | None = None,
    model_scale=None,
) -> StepRun:
    """Switch the swash angle from ``from_deg`` to ``target_deg`` at t = 0 while the pump runs (it runs
    ``pre_roll_s`` before at ``from_deg``), with the piezo stiffness compensation on or off."""
    check_angle("--from-deg", from_deg, params)
    check_angle("--target-deg", target_deg, params)
    cmd = Signal.steps([-pre_roll_s, 0.0], [math.radians(from_deg), math.radians(target_deg)])
    inputs = MechanismInputs(cmd, load_moment_signal(params), Signal.constant(0.0))
    model = pump_model(
        params,
        swash=SwashInput.constant(math.radians(from_deg)),
        speed_rad_s=None if speed_rpm is None else speed_rpm * math.pi / 30.0,
        delivery_pressure_pa=None if pressure_mpa is None else pressure_mpa * 1e6,
    )
    system = build_compensated(params, inputs, model, compensation=compensation,
                               initial_angle_rad=math.radians(from_deg), t0=-pre_roll_s, model_scale=model_scale)
    label = "with" if compensation else "without"
    res = simulate(system, duration_s + pre_roll_s, options, t_start_s=-pre_roll_s,
                   description=f"switching {from_deg:g} -> {target_deg:g} deg, {label} compensation")
    after = res.time_s >= 0.0
    m = step_metrics(res.time_s[after], res["swash_angle_deg"][after], from_deg, target_deg,
                     res["motor_current_a"][after])
    m["peak_speed_rad_s"] = float(np.max(np.abs(res["motor_speed_rad_s"][after])))
    m["excess_variation_deg"] = excess_variation(res["swash_angle_deg"][after])
    m["peak_nut_deflection_m"] = float(np.max(np.abs(res["nut_deflection_m"][after])))
    m["peak_chain_deflection_m"] = float(np.max(np.abs(res["chain_deflection_m"][after])))
    m["min_stiffness_n_per_m"] = float(np.min(res["stiffness_n_per_m"][after]))
    m["peak_piezo_force_n"] = float(np.max(res["piezo_stack_force_n"][after]))
    m["peak_delivered_piezo_force_n"] = float(np.max(res["piezo_force_n"][after]))
    m["peak_piezo_voltage_v"] = float(np.max(np.abs(res["piezo_voltage_v"][after])))
    m["min_piezo_voltage_v"] = float(np.min(res["piezo_voltage_v"][after]))
    m["max_piezo_voltage_v"] = float(np.max(res["piezo_voltage_v"][after]))
    m["peak_piezo_current_a"] = float(np.max(np.abs(res["piezo_current_a"][after])))
    disengage = 2.0**1.5 * res["preload_n"][after]
    m["time_with_one_nut_half_unloaded_s"] = float(np.sum(np.abs(res["drive_force_n"][after]) > disengage)
                                                   / options_rate(options))
    m["compensation"] = compensation
    return StepRun(from_deg, target_deg, True, res, m)


def options_rate(options: SolverOptions | None) -> float:
    return (options or SolverOptions()).sample_rate_hz


def switching_comparison(params, **kwargs) -> dict[str, StepRun]:
    """The same switching without (Fig. 12) and with (Fig. 13) stiffness compensation."""
    return {
        "without_compensation": run_switching(params, compensation=False, **kwargs),
        "with_compensation": run_switching(params, compensation=True, **kwargs),
    }
