"""Run every registered experiment of the paper (in parallel where it can) and collect the summary."""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

from ..systems.specialise import many_shapes
from ..workers import ctrl_c_blocked
from .paper import ExperimentOutput, run_paper_experiment
from .registry import PAPER, ReproSettings

__all__ = ["run_reproduction", "SUMMARY_KEYS", "differences", "default_workers"]

#: Keys every summary.json has, each computed in the run.
SUMMARY_KEYS = (
    "em_response_time_s",
    "valve_response_time_s",
    "em_cutoff_hz",
    "valve_cutoff_hz",
    "em_phase_margin_deg",
    "valve_phase_margin_deg",
    "switching_overshoot_pct",
    "switching_overshoot_compensated_pct",
    "switching_settling_time_s",
    "switching_settling_time_compensated_s",
    "pso_fitness_standard",
    "pso_fitness_improved",
    "switching_overshoot_paper_controller_pct",
    "switching_overshoot_paper_controller_compensated_pct",
    "switching_unloaded_time_s",
    "switching_unloaded_time_compensated_s",
    "switching_ripple_vibration_mdeg",
    "switching_ripple_vibration_compensated_mdeg",
)
#: The experiments rerun on the calibrated parameter set (the others do not depend on the calibrated values).
CALIBRATED_EXPERIMENTS = ("step_comparison", "bode_large", "bode_small", "switching")

def differences(summary: dict) -> dict[str, str]:
    """Where and why our results differ from the paper's, with this run's numbers in the text."""
    def f(key, fmt="{:.3g}"):
        v = summary.get(key)
        return fmt.format(v) if isinstance(v, int | float) else "n/a"

    d = summary.get("details", {})
    sw = d.get("switching_metrics", {})
    off, on = sw.get("without_compensation", {}), sw.get("with_compensation", {})
    out = {
        "em_response_time_s": (f"ours {f('em_response_time_s')} s rise, {f('em_settling_time_s')} s to settle (2 %): "
                               "set by the motor's peak torque and speed limit"),
        "valve_response_time_s": "our valve (assumed design) is flow-limited; the paper gives no valve data",
        "em_cutoff_hz": ("rate-limited: a +-18 deg swing; at small signal both loops reach ~17 Hz, so the cutoff "
                         "depends on the test amplitude, which the paper does not state"),
        "valve_cutoff_hz": "rate-limited by the valve's flow at this amplitude (see the small-signal section)",
        "switching_overshoot_pct": (
            "not reproduced with our cascade (speed clamp + back-calculation anti-windup): 0 %. The paper-like single "
            f"PID in torque mode without anti-windup and without stops gives {f('switching_overshoot_paper_controller_pct')} %: "
            "the overshoot comes from current saturation and integrator windup"),
        "switching_overshoot_compensated_pct": (
            "stiffness cannot make the difference: the paper-like controller overshoots "
            f"{f('switching_overshoot_paper_controller_compensated_pct')} % with compensation; the nut's contact "
            f"deflection is {off.get('peak_nut_deflection_m', float('nan')) * 1e6:.0f} um without and "
            f"{on.get('peak_nut_deflection_m', float('nan')) * 1e6:.0f} um with compensation (0.01 deg at the plate)"),
        "switching_unloaded_time_compensated_s": (
            f"what the piezo does: a nut half unloaded {f('switching_unloaded_time_s')} s without, "
            f"{f('switching_unloaded_time_compensated_s')} s with compensation; plate ripple vibration "
            f"{f('switching_ripple_vibration_mdeg')} -> {f('switching_ripple_vibration_compensated_mdeg')} mdeg"),
        "switching_settling_time_compensated_s": (
            f"{f('switching_settling_time_s')} s without, {f('switching_settling_time_compensated_s')} s with: "
            "practically unchanged, for the same reason"),
        "pso_fitness_standard": "the paper does not define its fitness; ours is the RMS error over the measured range",
        "pso_fitness_improved": (
            "lower than standard, as in the paper" if (summary.get("pso_fitness_improved") or 1) <
            (summary.get("pso_fitness_standard") or 0) else "NOT lower than standard on this record"),
    }
    return out


def ignore_sigint() -> None:
    """Pool workers ignore SIGINT (a terminal's Ctrl-C reaches the whole process group): the parent stops them."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _collect(outputs) -> tuple[dict, dict]:
    summary: dict = {k: None for k in SUMMARY_KEYS}
    details: dict = {}
    for out in outputs:
        for k, v in out.numbers.items():
            if k in SUMMARY_KEYS or isinstance(v, int | float | str):
                summary[k] = v
            else:
                details[k] = v
    return summary, details


def _attach_calibrated(out: ExperimentOutput, cal: ExperimentOutput) -> None:
    """Put the calibrated run's value of each comparison row beside ours (matched by the row's quantity)."""
    import dataclasses

    by_q = {r.quantity: r.ours for r in cal.rows}
    out.rows[:] = [dataclasses.replace(r, calibrated=by_q.get(r.quantity)) for r in out.rows]


def default_workers() -> int:
    return max(1, min(2, os.cpu_count() or 1))


def _run_jobs(jobs, sets, settings, workers, progress, results) -> None:
    """Run ``jobs`` ((experiment, parameter set) pairs) into ``results``, in this process or on a pool."""
    if workers <= 1:
        for job in jobs:
            results[job] = run_paper_experiment(job[0], sets[job[1]], settings, job[1] == "assumed")
            if progress:
                progress(job[0])
    else:
        ctx = mp.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=ignore_sigint) as pool:
            with ctrl_c_blocked():  # the workers (started by submit) ignore a terminal's Ctrl-C from the start
                # the calibrated runs give rows and numbers only: their figures would be drawn and dropped
                futs = {pool.submit(run_paper_experiment, n, sets[which], settings, which == "assumed"): (n, which)
                        for n, which in jobs}
            for f in as_completed(futs):
                job = futs[f]
                results[job] = f.result()
                if progress:
                    progress(job[0])


def run_reproduction(params, settings: ReproSettings, workers: int | None = None, progress=None,
                     only: tuple[str, ...] | None = None,
                     calibrated=None) -> tuple[list[ExperimentOutput], dict, float]:
    """Run the experiments; return their outputs (in the registry's order), the summary dict and the wall time.

    ``calibrated``: a second parameter set (``params.calibrated_parameters()``) on which
    :data:`CALIBRATED_EXPERIMENTS` run again; its numbers go to ``summary["calibrated"]`` (same keys) and beside
    ours in the report's rows. None: not run."""
    names = list(PAPER)  # the registry's order: longest first, so the pool finishes early
    if only:
        names = [n for n in names if n in only]
    jobs = [(n, "assumed") for n in names]
    if calibrated is not None:
        jobs += [(n, "calibrated") for n in names if n in CALIBRATED_EXPERIMENTS]
    jobs.sort(key=lambda job: -PAPER[job[0]].cost_s)  # longest first (stable: ours before the calibrated run)
    sets = {"assumed": params, "calibrated": calibrated}
    workers = default_workers() if workers is None else workers
    t0 = time.perf_counter()
    results: dict[tuple[str, str], ExperimentOutput] = {}
    with many_shapes():  # shapes not compiled yet on the run-time composition (compiled once), workers included
        _run_jobs(jobs, sets, settings, workers, progress, results)
    wall = time.perf_counter() - t0
    outputs = [results[(n, "assumed")] for n in names]
    summary, details = _collect(outputs)
    if calibrated is not None:
        cal_outputs = {n: results[(n, "calibrated")] for n in names if (n, "calibrated") in results}
        cal_summary, _ = _collect(list(cal_outputs.values()))
        summary["calibrated"] = {k: (cal_summary.get(k) if k in cal_summary and cal_summary.get(k) is not None
                                     else summary.get(k)) for k in SUMMARY_KEYS}
        summary["calibrated"]["config"] = calibrated.source + " + paper_calibrated.toml"
        for n, out in cal_outputs.items():
            _attach_calibrated(results[(n, "assumed")], out)
    summary["seed"] = settings.seed
    summary["pso_seeds"] = settings.pso_seeds
    summary["config"] = params.source
    summary["details"] = details
    summary["experiment_wall_times_s"] = {o.name: round(o.wall_time_s, 2) for o in outputs}
    return outputs, summary, wall
