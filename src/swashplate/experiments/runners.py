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
    pump = PumpLoad(o.get("speed_rpm"), o.get("pressure_mpa"), o["pre_roll_s"], o.get("pump_model", "chambers")
                    ) if o["pump"] else None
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


FRICTION_CASES = {"with_friction": True, "without_friction": False}


def run_friction_case(params, o: dict, solver) -> dict:
    """The step with and without friction (:data:`FRICTION_CASES`): ``{case: StepRun}``."""
    return {case: run_step_case(params, {"pump": False, "pre_roll_s": 0.0, **o, "friction": on}, solver)
            for case, on in FRICTION_CASES.items()}


def friction_metric_names(o: dict) -> tuple[str, ...]:
    """``<case>_<name>`` for each metric of the step experiment's groups and each case."""
    from .registry import EXPERIMENTS

    return tuple(f"{c}_{m.name}" for c in FRICTION_CASES for m in EXPERIMENTS["step"].metrics)


def friction_metrics(runs: dict) -> dict:
    return {f"{c}_{k}": v for c, run in runs.items() for k, v in run.metrics.items()}


def run_valve_case(params, o: dict, solver):
    from .valve import run_valve_step

    return run_valve_step(params, target_deg=o["target_deg"], from_deg=o["from_deg"], duration_s=o["duration_s"],
                          options=solver)


def bode_mechanisms(o: dict) -> tuple[str, ...]:
    return ("electromechanical", "valve") if o["mechanism"] == "both" else (o["mechanism"],)


def run_bode_case(params, o: dict, solver):
    from .frequency import default_grid, run_bode

    return run_bode(params, mechanisms=bode_mechanisms(o), amplitudes_deg=sorted(set(o["amplitude_deg"])),
                    offset_deg=o["offset_deg"], freqs_hz=default_grid(o["f_min_hz"], o["f_max_hz"], o["points"]),
                    options=solver, workers=o["workers"], progress=solver is None or solver.progress is not False)


def _group_names(group: str) -> tuple[str, ...]:
    from .registry import METRIC_GROUPS

    return tuple(m.name for m in METRIC_GROUPS[group])


def bode_metric_names(o: dict) -> tuple[str, ...]:
    """``<mechanism>_<name>`` for each linearised metric (group ``frequency``) of each mechanism run."""
    return tuple(f"{m}_{n}" for m in bode_mechanisms(o or {"mechanism": "both"}) for n in _group_names("frequency"))


def bode_flat_metrics(run) -> dict:
    from .frequency import bode_metrics

    return {f"{m}_{k}": v for m, e in bode_metrics(run)["mechanisms"].items() for k, v in e["linear"].items()}


def measurement(params, o: dict):
    """The record ``o["data"]`` names (a CSV path), or, if empty, the paper's test simulated from Table 2."""
    from ..identify.data import read_measurement
    from .piezo import measurement_from_columns, simulate_experiment

    if o.get("data"):
        return read_measurement(o["data"])
    return measurement_from_columns(simulate_experiment(params, seed=o.get("seed", 0)))


def run_piezo_record(params, o: dict, solver=None) -> dict:
    from .piezo import simulate_experiment

    sigma = params.piezo_experiment.noise_n if o["noise_n"] is None else o["noise_n"]
    return {"columns": simulate_experiment(params, noise_n=o["noise_n"], seed=o["seed"]), "noise_n": sigma}


def piezo_record_metrics(data: dict) -> dict:
    return {"samples": int(data["columns"]["time_s"].size), "noise_rms_n": float(data["noise_n"])}


def run_identify_case(params, o: dict, solver=None, progress=None, meas=None) -> dict:
    """``meas``: the record, if already read (else :func:`measurement`)."""
    from .piezo import identify

    meas = meas or measurement(params, o)
    res = identify(meas, params, o["algorithm"], o["seed"], o["measure"], o["particles"], o["iterations"],
                   progress=progress)
    return {"result": res, "measurement": meas, "algorithm": o["algorithm"], "seed": o["seed"]}


def identify_metrics(data: dict) -> dict:
    r = data["result"]
    return {"fitness": r["fitness"], "rmse_n": r["rmse_n"], "pso_fitness": r["pso"]["fitness"],
            "reference_fitness": r["reference_fit"]["fitness"], "gap_to_reference": r["gap_to_reference"],
            "pso_converged": r["pso"]["converged"], "iterations": r["iterations"], "evaluations": r["evaluations"]}


def run_pso_compare_case(params, o: dict, solver=None, progress=None, meas=None) -> dict:
    from .piezo import pso_compare

    meas = meas or measurement(params, o)
    res = pso_compare(meas, params, o["seeds"], o["measure"], o["particles"], o["iterations"], progress=progress)
    return {"result": res, "measurement": meas}


def pso_compare_metrics(data: dict) -> dict:
    r = data["result"]
    out = {"reference_fitness": r["reference_fitness"], "threshold": r["threshold"]}
    for name, v in r["variants"].items():
        out[f"{name}_median_fitness"] = v["final_fitness"]["median"]
        out[f"{name}_reached_threshold"] = v["reached_threshold"]
    return out


def run_piezo_control_case(params, o: dict, solver=None) -> dict:
    from .piezo import control_comparison

    return control_comparison(params, seed=o["seed"])


def _control_key(plant: str, ref: str, mode: str, name: str) -> str:
    return f"{plant}_{ref}_{mode.replace('+', '_')}_{name}"


def piezo_control_metric_names(o: dict) -> tuple[str, ...]:
    """``<plant>_<reference>_<mode>_<name>`` for each metric of group ``piezo_control``."""
    from ..control.piezo_control import MODES

    return tuple(_control_key(p, r, m, n) for p in ("nominal", "mismatch") for r in ("sine", "step") for m in MODES
                 for n in _group_names("piezo_control"))


def piezo_control_metrics(res: dict) -> dict:
    return {_control_key(p, r, m, n): v for p, refs in res["metrics"].items() for r, modes in refs.items()
            for m, vals in modes.items() for n, v in vals.items()}
