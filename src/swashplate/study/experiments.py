"""The experiments a study can run: their options, the metrics they give, and one call per case.

Each entry of :data:`EXPERIMENTS` wraps an experiment of :mod:`swashplate.experiments` as
``run(params, options, solver) -> metrics`` (a flat dict of numbers and booleans), with a table of the options a
study spec may set under ``[experiment]`` (or sweep as ``experiment.<option>``) and the names of the metrics it
records. The runners are plain functions of picklable arguments, so Dask workers can call them.

* ``step``: :func:`swashplate.experiments.step.run_step` (optionally against the pump);
* ``switching``: :func:`swashplate.experiments.switching.run_switching` (``compensation = true/false``);
* ``frequency``: the cheap variant of the frequency response: the mechanism linearised at rest at
  ``offset_deg`` (closed-loop -3 dB cutoff on a dense grid, loop margins), plus optional sine tests of the
  nonlinear model at ``sine_frequencies_hz`` (gain and phase of the fundamental at ``amplitude_deg``);
* ``pump``: :func:`swashplate.experiments.pump.run_pump`, the numeric entries of its summary.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..errors import ConfigError

__all__ = ["Option", "ExperimentDef", "EXPERIMENTS", "metric_names", "check_options", "run_experiment"]


@dataclass(frozen=True)
class Option:
    """One option of an experiment: type (float, bool, str or list of float), default (None: from the parameter
    file), allowed range or choices, and a one-line description."""

    kind: type
    default: Any
    doc: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    choices: tuple[str, ...] | None = None
    angle: bool = False  # a swash angle in deg: checked against swash_plate.max_angle_rad


@dataclass(frozen=True)
class ExperimentDef:
    name: str
    doc: str
    options: dict[str, Option]
    metrics: tuple[str, ...]
    run: Callable[[Any, dict, Any], dict]
    extra_metrics: Callable[[dict], tuple[str, ...]] | None = None


_STEP_METRICS = (
    "rise_time_s",
    "settling_time_s",
    "overshoot_pct",
    "steady_state_error_deg",
    "peak_time_s",
    "peak_current_a",
    "settled_within_trace",
    "peak_speed_rad_s",
    "peak_voltage_v",
    "excess_variation_deg",
    "peak_nut_deflection_m",
)

_SWITCHING_METRICS = (
    "rise_time_s",
    "settling_time_s",
    "overshoot_pct",
    "steady_state_error_deg",
    "peak_time_s",
    "peak_current_a",
    "settled_within_trace",
    "peak_speed_rad_s",
    "excess_variation_deg",
    "peak_nut_deflection_m",
    "peak_chain_deflection_m",
    "min_stiffness_n_per_m",
    "peak_piezo_force_n",
    "peak_delivered_piezo_force_n",
    "peak_piezo_voltage_v",
    "min_piezo_voltage_v",
    "max_piezo_voltage_v",
    "peak_piezo_current_a",
    "time_with_one_nut_half_unloaded_s",
)

_FREQUENCY_METRICS = ("cutoff_hz", "phase_margin_deg", "gain_margin_db", "crossover_hz", "phase_crossover_hz")

_PUMP_METRICS = (
    "displacement_at_angle_cm3_per_rev",
    "shaft_speed_rpm",
    "mean_flow_l_min",
    "theoretical_flow_l_min",
    "flow_ripple_pct",
    "flow_ripple_peak_to_peak_l_min",
    "flow_ripple_fundamental_hz",
    "mean_delivery_pressure_mpa",
    "pressure_ripple_mpa",
    "mean_swash_moment_nm",
    "swash_moment_ripple_nm",
    "swash_moment_min_nm",
    "swash_moment_max_nm",
    "mean_shaft_torque_nm",
    "shaft_torque_ripple_nm",
    "volumetric_efficiency",
)


def _num(v) -> float | bool:
    if isinstance(v, bool):
        return v
    if v is None:
        return math.nan
    return float(v)


def _pick(metrics: dict, names) -> dict:
    return {n: _num(metrics.get(n)) for n in names}


def _pump_opts(params, o: dict) -> tuple[float | None, float | None]:
    return o.get("speed_rpm"), o.get("pressure_mpa")


def _run_step(params, o: dict, solver) -> dict:
    from ..experiments.step import PumpLoad, run_step

    if not o["pump"] and (o.get("speed_rpm") is not None or o.get("pressure_mpa") is not None):
        raise ConfigError("experiment.speed_rpm / pressure_mpa apply to the pump: set experiment.pump = true")
    pump = PumpLoad(o.get("speed_rpm"), o.get("pressure_mpa"), o["pre_roll_s"]) if o["pump"] else None
    run = run_step(params, target_deg=o["target_deg"], from_deg=o["from_deg"], duration_s=o["duration_s"],
                   friction=o["friction"], options=solver, pump=pump)
    return _pick(run.metrics, _STEP_METRICS)


def _run_switching(params, o: dict, solver) -> dict:
    from ..experiments.switching import run_switching

    run = run_switching(params, compensation=o["compensation"], from_deg=o["from_deg"], target_deg=o["target_deg"],
                        duration_s=o["duration_s"], speed_rpm=o.get("speed_rpm"), pressure_mpa=o.get("pressure_mpa"),
                        pre_roll_s=o["pre_roll_s"], options=solver)
    return _pick(run.metrics, _SWITCHING_METRICS)


def _sine_tag(f_hz: float) -> str:
    return f"{f_hz:g}".replace(".", "p").replace("-", "m") + "hz"


def _frequency_extra(o: dict) -> tuple[str, ...]:
    out = []
    for f in o.get("sine_frequencies_hz") or ():
        out += [f"sine_gain_db_{_sine_tag(f)}", f"sine_phase_deg_{_sine_tag(f)}"]
    return tuple(out)


def _run_frequency(params, o: dict, solver) -> dict:
    import numpy as np

    from ..analysis import frequency as fq

    off = math.radians(o["offset_deg"])
    lin = fq.linear_loop(params, o["mechanism"], off)
    dense = np.logspace(-1.0, 2.7, 400)
    resp = fq.closed_loop_response(lin, dense)
    margins = fq.loop_margins(lin)
    m = {"cutoff_hz": _num(fq.cutoff_frequency(dense, resp["gain_db"]))}
    m.update(_pick(margins, _FREQUENCY_METRICS[1:]))
    for f in o.get("sine_frequencies_hz") or ():
        pt = fq.sine_test(params, o["mechanism"], off, math.radians(o["amplitude_deg"]), float(f), solver)
        m[f"sine_gain_db_{_sine_tag(f)}"] = 20.0 * math.log10(pt.gain) if pt.gain > 0 else -math.inf
        m[f"sine_phase_deg_{_sine_tag(f)}"] = float(pt.phase_deg)
    return m


def _run_pump(params, o: dict, solver) -> dict:
    from ..experiments.pump import run_pump

    speed = o.get("speed_rpm")
    if speed is None:
        speed = params.circuit.shaft_speed_rad_s * 30.0 / math.pi
    pressure = o.get("pressure_mpa")
    if pressure is None:
        pressure = params.circuit.delivery_pressure_pa / 1e6
    run = run_pump(params, speed_rpm=speed, pressure_mpa=pressure, angle_deg=o["angle_deg"],
                   duration_s=o["duration_s"], options=solver)
    return _pick(run.summary, _PUMP_METRICS)


_PUMP_SPEED = Option(float, None, "pump shaft speed, rpm (default: circuit.shaft_speed_rad_s)", lo=0, lo_open=True)
_PUMP_PRESSURE = Option(float, None, "working pressure, MPa (default: circuit.delivery_pressure_pa)", lo=0,
                        lo_open=True)
_PRE_ROLL = Option(float, 0.04, "time the pump runs before the step (s)", lo=0, hi=10)

EXPERIMENTS: dict[str, ExperimentDef] = {
    "step": ExperimentDef(
        "step",
        "swash-angle step of the electromechanical mechanism (paper Fig. 9)",
        {
            "target_deg": Option(float, 18.0, "target swash angle (deg)", angle=True),
            "from_deg": Option(float, 0.0, "initial swash angle, at rest (deg)", angle=True),
            "duration_s": Option(float, 0.2, "simulated time after the step (s)", lo=0, hi=100, lo_open=True),
            "friction": Option(bool, True, "LuGre nut friction on"),
            "pump": Option(bool, False, "drive the per-chamber pump (its moment is the load)"),
            "speed_rpm": _PUMP_SPEED,
            "pressure_mpa": _PUMP_PRESSURE,
            "pre_roll_s": _PRE_ROLL,
        },
        _STEP_METRICS,
        _run_step,
    ),
    "switching": ExperimentDef(
        "switching",
        "full-displacement switching against the pump, with or without stiffness compensation (Figs 12-13)",
        {
            "compensation": Option(bool, True, "piezo stiffness compensation on"),
            "from_deg": Option(float, 18.0, "initial swash angle (deg)", angle=True),
            "target_deg": Option(float, -18.0, "target swash angle (deg)", angle=True),
            "duration_s": Option(float, 0.15, "simulated time after the switch (s)", lo=0, hi=100, lo_open=True),
            "speed_rpm": _PUMP_SPEED,
            "pressure_mpa": _PUMP_PRESSURE,
            "pre_roll_s": _PRE_ROLL,
        },
        _SWITCHING_METRICS,
        _run_switching,
    ),
    "frequency": ExperimentDef(
        "frequency",
        "linearised cutoff and loop margins, optionally a few sine tests of the nonlinear model (Fig. 10)",
        {
            "mechanism": Option(str, "electromechanical", "mechanism", choices=("electromechanical", "valve")),
            "offset_deg": Option(float, 9.0, "operating swash angle (deg)", angle=True),
            "sine_frequencies_hz": Option(list, [], "frequencies of the sine tests (Hz; empty: linear only)",
                                          lo=0, hi=1000, lo_open=True),
            "amplitude_deg": Option(float, 1.0, "sine-test amplitude (deg)", lo=0, hi=40, lo_open=True),
        },
        _FREQUENCY_METRICS,
        _run_frequency,
        _frequency_extra,
    ),
    "pump": ExperimentDef(
        "pump",
        "the per-chamber pump at a fixed swash angle, speed and pressure (summary over whole revolutions)",
        {
            "speed_rpm": _PUMP_SPEED,
            "pressure_mpa": _PUMP_PRESSURE,
            "angle_deg": Option(float, 18.0, "swash angle (deg)", angle=True),
            "duration_s": Option(float, 0.2, "simulated time (s)", lo=0, hi=100, lo_open=True),
        },
        _PUMP_METRICS,
        _run_pump,
    ),
}


def metric_names(experiment: str, options: dict) -> tuple[str, ...]:
    """Every metric the experiment records with these options."""
    e = EXPERIMENTS[experiment]
    return e.metrics + (e.extra_metrics(options) if e.extra_metrics else ())


def check_option(experiment: str, name: str, value, where: str, max_angle_deg: float | None = None):
    """Validate one option value; returns it normalised (float for numbers). Raises a one-line ConfigError."""
    e = EXPERIMENTS[experiment]
    if name not in e.options:
        raise ConfigError(f"{where}: unknown option of experiment {experiment!r}; allowed: {', '.join(e.options)}")
    opt = e.options[name]
    if opt.kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} = {value!r}: must be true or false ({opt.doc})")
        return value
    if opt.kind is str:
        if not isinstance(value, str) or (opt.choices and value not in opt.choices):
            raise ConfigError(f"{where} = {value!r}: allowed {', '.join(map(repr, opt.choices or ()))}")
        return value
    if opt.kind is list:
        if not isinstance(value, list):
            raise ConfigError(f"{where} = {value!r}: must be a list of numbers ({opt.doc})")
        return [_check_number(f"{where}[{i}]", v, opt, max_angle_deg) for i, v in enumerate(value)]
    return _check_number(where, value, opt, max_angle_deg)


def _check_number(where: str, value, opt: Option, max_angle_deg: float | None) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{where} = {value!r}: must be a finite number ({opt.doc})")
    value = float(value)
    if opt.lo is not None and (value < opt.lo or (opt.lo_open and value == opt.lo)):
        raise ConfigError(f"{where} = {value!r}: must be {'>' if opt.lo_open else '>='} {opt.lo:g} ({opt.doc})")
    if opt.hi is not None and value > opt.hi:
        raise ConfigError(f"{where} = {value!r}: must be <= {opt.hi:g} ({opt.doc})")
    if opt.angle and max_angle_deg is not None and abs(value) > max_angle_deg + 1e-9:
        raise ConfigError(f"{where} = {value!r}: must be within +-{max_angle_deg:.4g} deg (swash_plate.max_angle_rad)")
    return value


def check_options(experiment: str, table: dict, max_angle_deg: float | None = None) -> dict:
    """The complete option dict of ``experiment``: defaults overridden by ``table`` (each value validated)."""
    if experiment not in EXPERIMENTS:
        raise ConfigError(f"study.experiment = {experiment!r}: allowed {', '.join(map(repr, EXPERIMENTS))}")
    out = {k: (list(o.default) if isinstance(o.default, list) else o.default)
           for k, o in EXPERIMENTS[experiment].options.items()}
    for k, v in table.items():
        out[k] = check_option(experiment, k, v, f"experiment.{k}", max_angle_deg)
    return out


def run_experiment(experiment: str, params, options: dict, solver) -> dict:
    """Run one case of ``experiment`` and return its metrics (numbers, NaN where undefined, booleans)."""
    return EXPERIMENTS[experiment].run(params, options, solver)
