"""Run every registered experiment of the paper (in parallel where it can) and collect the summary."""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

from .registry import EXPERIMENTS, ExperimentOutput, ReproSettings, run_experiment

__all__ = ["run_reproduction", "SUMMARY_KEYS", "DIFFERENCES", "default_workers"]

#: Keys every summary.json has (issue 5), each computed in the run.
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
)

#: Where and why our results differ from the paper's (structural reasons; the numbers are in the table).
DIFFERENCES = {
    "em_response_time_s": "close: the step is limited by the motor's peak torque and speed, which set ~0.06 s",
    "switching_overshoot_pct": (
        "we get no such overshoot: our cascade controller (current and speed loops, as servo drives have) damps "
        "the move, and the swash angle is measured directly; the paper's 31.8 % most likely reflects its controller, "
        "not the nut's stiffness"),
    "switching_overshoot_compensated_pct": (
        "the piezo preload changes the nut's deflection by a few um (0.003 deg at the plate): stiffness alone "
        "cannot turn 31.8 % into 1.9 %; what compensation does change is shown in the switching section"),
    "switching_settling_time_compensated_s": "practically unchanged, for the same reason",
    "pso_fitness_standard": "the paper does not define its fitness; ours is the RMS error over the measured range",
    "pso_fitness_improved": "lower than standard, as in the paper; see the seed statistics in the hysteresis section",
}

#: Longest first, so the pool finishes early.
ORDER = ("bode_large", "bode_small", "hysteresis", "switching", "step_comparison", "pump", "friction",
         "piezo_control")


def default_workers() -> int:
    return max(1, min(2, os.cpu_count() or 1))


def run_reproduction(params, settings: ReproSettings, workers: int | None = None, progress=None,
                     only: tuple[str, ...] | None = None) -> tuple[list[ExperimentOutput], dict, float]:
    """Run the experiments; return their outputs (in ORDER), the summary dict and the wall time."""
    names = [n for n in ORDER if n in EXPERIMENTS] + [n for n in EXPERIMENTS if n not in ORDER]
    if only:
        names = [n for n in names if n in only]
    workers = default_workers() if workers is None else workers
    t0 = time.perf_counter()
    results: dict[str, ExperimentOutput] = {}
    if workers <= 1:
        for n in names:
            results[n] = run_experiment(n, params, settings)
            if progress:
                progress(n)
    else:
        ctx = mp.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            futs = {pool.submit(run_experiment, n, params, settings): n for n in names}
            for f in as_completed(futs):
                n = futs[f]
                results[n] = f.result()
                if progress:
                    progress(n)
    wall = time.perf_counter() - t0
    outputs = [results[n] for n in names]
    summary: dict = {k: None for k in SUMMARY_KEYS}
    details: dict = {}
    for out in outputs:
        for k, v in out.numbers.items():
            if k in SUMMARY_KEYS or isinstance(v, int | float | str):
                summary[k] = v
            else:
                details[k] = v
    summary["seed"] = settings.seed
    summary["pso_seeds"] = settings.pso_seeds
    summary["config"] = params.source
    summary["details"] = details
    summary["experiment_wall_times_s"] = {o.name: round(o.wall_time_s, 2) for o in outputs}
    return outputs, summary, wall
