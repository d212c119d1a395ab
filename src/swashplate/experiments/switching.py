"""Positive <-> negative full-displacement switching with and without stiffness compensation (Figs 12-13)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from ..solve import SolverOptions, simulate
from ..systems.models.compensated import build_compensated
from ..systems.models.electromechanical import MechanismInputs, load_moment_signal
from ..systems.signals import Signal
from .step import StepRun, check_angle, drive_metrics, pump_held_at

__all__ = ["run_switching", "switching_comparison", "paper_like_controller", "stop_metrics", "vibration_metrics"]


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
    if target_deg == from_deg:
        raise ConfigError(f"--target-deg = {target_deg}: equals --from-deg; a switching needs two different angles")
    cmd = Signal.steps([-pre_roll_s, 0.0], [math.radians(from_deg), math.radians(target_deg)])
    inputs = MechanismInputs(cmd, load_moment_signal(params), Signal.constant(0.0))
    model = pump_held_at(params, from_deg, speed_rpm, pressure_mpa)
    system = build_compensated(params, inputs, model, compensation=compensation,
                               initial_angle_rad=math.radians(from_deg), t0=-pre_roll_s, model_scale=model_scale)
    label = "with" if compensation else "without"
    res = simulate(system, duration_s + pre_roll_s, options, t_start_s=-pre_roll_s,
                   description=f"switching {from_deg:g} -> {target_deg:g} deg, {label} compensation")
    after = res.time_s >= 0.0
    m = drive_metrics(res, from_deg, target_deg)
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
    m.update(stop_metrics(params, res["swash_angle_deg"][after], target_deg, from_deg))
    m.update(vibration_metrics(res.time_s[after], res["swash_angle_deg"][after], res["nut_deflection_m"][after]))
    m["compensation"] = compensation
    return StepRun(from_deg, target_deg, True, res, m)


#: The window, at the end of a run, over which the steady ripple vibration is measured (s): 11 periods of the
#: 225 Hz piston ripple at 1500 rpm, after the switch.
VIBRATION_WINDOW_S = 0.05
#: High-pass corner separating the ripple-driven vibration (225 Hz and the drive's ~450 Hz mode) from the
#: position loop's own settling (crossover 15 Hz, residual motion at tens of Hz), Hz.
VIBRATION_HIGHPASS_HZ = 100.0


def stop_metrics(params, angle_deg, target_deg: float, from_deg: float) -> dict:
    """Overshoot against the commanded angle (deg beyond it, in the direction of the move), the largest |angle|,
    and whether the plate reached its cradle stop (``stop_hit`` 1/0; ``swash_plate.stop_angle_rad``)."""
    a = np.asarray(angle_deg, dtype=float)
    direction = 1.0 if target_deg >= from_deg else -1.0
    beyond = float(max(np.max(direction * (a - target_deg)), 0.0))
    stop_deg = math.degrees(params.swash_plate.stop_angle_rad)
    return {
        "overshoot_beyond_command_deg": beyond,
        "peak_abs_angle_deg": float(np.max(np.abs(a))),
        "stop_hit": float(params.swash_plate.end_stops and np.max(np.abs(a)) > stop_deg),
    }


def vibration_metrics(time_s, angle_deg, nut_deflection_m, window_s: float = VIBRATION_WINDOW_S,
                      highpass_hz: float = VIBRATION_HIGHPASS_HZ) -> dict:
    """Steady ripple vibration over the last ``window_s``: rms of the plate angle (mdeg) and of the double nut's
    contact deflection (um) above ``highpass_hz`` (4th-order Butterworth, zero phase, on the whole trace after
    the switch), and the dominant frequency of each (FFT of the window)."""
    from scipy.signal import butter, sosfiltfilt

    from ..analysis.ripple import fundamental, spectrum

    t = np.asarray(time_s, dtype=float)
    fs = 1.0 / float(np.mean(np.diff(t)))
    sos = butter(4, highpass_hz, btype="highpass", fs=fs, output="sos")
    sel = t >= t[-1] - window_s - 1e-12
    out = {"vibration_window_s": float(window_s)}
    for key, x, scale in (("plate_vibration_mdeg", angle_deg, 1e3), ("nut_vibration_um", nut_deflection_m, 1e6)):
        ac = sosfiltfilt(sos, np.asarray(x, dtype=float) * scale)[sel]
        out[key] = float(np.sqrt(np.mean(ac * ac)))
        f, amp = spectrum(t[sel], ac)
        out[key.rsplit("_", 1)[0] + "_hz"] = fundamental(f, amp, f_min_hz=1.0 / window_s)
    return out


def paper_like_controller(params):
    """The paper's model as its overshoot suggests it was built: one swash-angle PID driving the current command
    (torque mode), designed for the same crossover, clamped at the peak current, no anti-windup, no end stops."""
    return params.replaced(**{"controller.architecture": "pid_current", "controller.anti_windup": False,
                              "swash_plate.end_stops": False})


def options_rate(options: SolverOptions | None) -> float:
    return (options or SolverOptions()).sample_rate_hz


def switching_comparison(params, **kwargs) -> dict[str, StepRun]:
    """The same switching without (Fig. 12) and with (Fig. 13) stiffness compensation."""
    return {
        "without_compensation": run_switching(params, compensation=False, **kwargs),
        "with_compensation": run_switching(params, compensation=True, **kwargs),
    }
