"""Run functions of the registered experiments (:mod:`swashplate.experiments.registry`): each
``(params, options, solver) -> data`` over the library's experiment functions, and the metric dict of that data.

Plain functions of picklable arguments, so Dask workers can call them.
"""

from __future__ import annotations

import math

from ..errors import ConfigError


def run_metrics(run) -> dict:
    """The metric dict of a step or switching run (:class:`~swashplate.experiments.step.StepRun`)."""
    return run.metrics


def dict_metrics(data: dict) -> dict:
    return data


def pump_metrics(run) -> dict:
    return run.summary


def run_step_case(params, o: dict, solver):
    from .step import PumpLoad, run_step

    if not o["pump"] and (o.get("speed_rpm") is not None or o.get("pressure_mpa") is not None):
        raise ConfigError("experiment.speed_rpm / pressure_mpa apply to the pump: set experiment.pump = true")
    pump = PumpLoad(o.get("speed_rpm"), o.get("pressure_mpa"), o["pre_roll_s"]) if o["pump"] else None
    return run_step(params, target_deg=o["target_deg"], from_deg=o["from_deg"], duration_s=o["duration_s"],
                    friction=o["friction"], options=solver, pump=pump)


def run_switching_case(params, o: dict, solver):
    from .switching import run_switching

    return run_switching(params, compensation=o["compensation"], from_deg=o["from_deg"], target_deg=o["target_deg"],
                         duration_s=o["duration_s"], speed_rpm=o.get("speed_rpm"),
                         pressure_mpa=o.get("pressure_mpa"), pre_roll_s=o["pre_roll_s"], options=solver)


def sine_tag(f_hz: float) -> str:
    return f"{f_hz:g}".replace(".", "p").replace("-", "m") + "hz"


def frequency_extra(o: dict) -> tuple[str, ...]:
    out = []
    for f in o.get("sine_frequencies_hz") or ():
        out += [f"sine_gain_db_{sine_tag(f)}", f"sine_phase_deg_{sine_tag(f)}"]
    return tuple(out)


def run_frequency_case(params, o: dict, solver) -> dict:
    import numpy as np

    from ..analysis import frequency as fq

    off = math.radians(o["offset_deg"])
    lin = fq.linear_loop(params, o["mechanism"], off)
    dense = np.logspace(-1.0, 2.7, 400)
    resp = fq.closed_loop_response(lin, dense)
    m = {"cutoff_hz": fq.cutoff_frequency(dense, resp["gain_db"])}
    m.update(fq.loop_margins(lin))
    for f in o.get("sine_frequencies_hz") or ():
        pt = fq.sine_test(params, o["mechanism"], off, math.radians(o["amplitude_deg"]), float(f), solver)
        m[f"sine_gain_db_{sine_tag(f)}"] = 20.0 * math.log10(pt.gain) if pt.gain > 0 else -math.inf
        m[f"sine_phase_deg_{sine_tag(f)}"] = float(pt.phase_deg)
    return m


def run_pump_case(params, o: dict, solver):
    from .pump import run_pump

    # None: from [circuit] (its speed table too), as the CLI's pump
    return run_pump(params, speed_rpm=o.get("speed_rpm"), pressure_mpa=o.get("pressure_mpa"), angle_deg=o["angle_deg"],
                    duration_s=o["duration_s"], options=solver)
