"""Run every registered experiment of the paper (in parallel where it can) and collect the summary."""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

from .paper import ExperimentOutput, run_paper_experiment
from .registry import PAPER, ReproSettings

__all__ = ["run_reproduction", "SUMMARY_KEYS", "differences", "default_workers"]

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
            "not reproduced: the swash angle is measured and the cascade controller (current and speed loops, as "
            "servo drives have) damps the move; the paper's 31.8 % most likely reflects its controller"),
        "switching_overshoot_compensated_pct": (
            "stiffness cannot make the difference: the nut's contact deflection is "
            f"{off.get('peak_nut_deflection_m', float('nan')) * 1e6:.0f} um without and "
            f"{on.get('peak_nut_deflection_m', float('nan')) * 1e6:.0f} um with compensation (0.01 deg at the plate)"),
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


def default_workers() -> int:
    return max(1, min(2, os.cpu_count() or 1))


def run_reproduction(params, settings: ReproSettings, workers: int | None = None, progress=None,
                     only: tuple[str, ...] | None = None) -> tuple[list[ExperimentOutput], dict, float]:
    """Run the experiments; return their outputs (in the registry's order), the summary dict and the wall time."""
    names = list(PAPER)  # the registry's order: longest first, so the pool finishes early
    if only:
        names = [n for n in names if n in only]
    workers = default_workers() if workers is None else workers
    t0 = time.perf_counter()
    results: dict[str, ExperimentOutput] = {}
    if workers <= 1:
        for n in names:
            results[n] = run_paper_experiment(n, params, settings)
            if progress:
                progress(n)
    else:
        ctx = mp.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=ignore_sigint) as pool:
            futs = {pool.submit(run_paper_experiment, n, params, settings): n for n in names}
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
