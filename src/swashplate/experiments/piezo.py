"""The paper's piezo scenarios (§4, model-spec §2) as plain functions returning data.

* :func:`simulate_experiment`: the identification test of §4.3 as the rig records it (1 Hz sine, 30 V
  amplitude, 30 V offset; force from the Table 2 model through a charge amplifier with white noise);
* :func:`identify`: PSO identification (standard or improved) plus the certified reference fit;
* :func:`pso_compare`: both PSO variants over many seeds with the same budget and bounds (Fig. 5);
* :func:`control_comparison`: open loop / feedforward / PID / feedforward + PID on a sine and a step force
  reference, with the plant equal to the model and perturbed (Fig. 6).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..control.piezo_control import MODES, simulate_tracking
from ..identify import pso
from ..identify.bouc_wen_fit import BoucWenProblem
from ..identify.data import Measurement, validate_measurement
from ..identify.reference_fit import ReferenceFit, reference_fit
from ..params.piezo import bouc_wen_theta
from ..physics.piezo import PARAM_NAMES, bouc_wen_force

__all__ = ["simulate_experiment", "identify", "summary_line", "pso_compare", "control_comparison", "iterations_to_threshold"]


def simulate_experiment(params, noise_n: float | None = None, seed: int = 0) -> dict[str, np.ndarray]:
    """The §4.3 test: u = offset + amplitude·sin(2π f t), t = 0, 1/fs, ..., force y from Eq 17 (h = 0 at t = 0)
    plus white Gaussian noise of RMS ``noise_n`` (default: ``piezo_experiment.noise_n``).

    Returns columns ``time_s, voltage_v, force_n`` (measured) and ``force_true_n`` (noise-free)."""
    ex = params.piezo_experiment
    sigma = ex.noise_n if noise_n is None else float(noise_n)
    n = int(round(ex.periods * ex.sample_rate_hz / ex.frequency_hz))
    t = np.arange(n) / ex.sample_rate_hz
    u = ex.offset_v + ex.amplitude_v * np.sin(2 * np.pi * ex.frequency_hz * t)
    y, _ = bouc_wen_force(u, bouc_wen_theta(params.piezo))
    rng = np.random.default_rng(seed)
    return {"time_s": t, "voltage_v": u, "force_n": y + sigma * rng.standard_normal(n), "force_true_n": y}


def _problem(meas: Measurement, measure: str) -> BoucWenProblem:
    return BoucWenProblem(meas.voltage_v, meas.force_n, measure)


def _reference(meas: Measurement, params, measure: str) -> ReferenceFit:
    ps = params.pso
    return reference_fit(
        meas.voltage_v, meas.force_n, (ps.lower_bounds[4], ps.upper_bounds[4]), (ps.lower_bounds[5], ps.upper_bounds[5]),
        measure=measure,
    )


def identify(
    meas: Measurement,
    params,
    algorithm: str = "improved",
    seed: int = 0,
    measure: str | None = None,
    n_particles: int | None = None,
    n_iterations: int | None = None,
    reference: ReferenceFit | None = None,
    progress: Callable[[], None] | None = None,
) -> dict:
    """Identify Eq 17 from a record with PSO and certify it against the reference fit.

    ``progress`` is called once per PSO iteration (a progress bar's ``update``).

    The result (top-level ``params``, ``fitness``, ``rmse_n``; ``result_from`` says which) is the better of the
    two: the certified reference fit when its fitness is lower than the PSO's, else the PSO's. ``pso`` holds the
    PSO's own answer with ``converged``: its fitness within ``pso.threshold_factor`` x the reference fitness
    (the threshold of ``pso-compare``). ``summary_line`` says both in one line for a terminal.

    Returns the dictionary written as ``identified.json`` plus arrays for the figures (``history``,
    ``model_force_n`` of the PSO, ``reference_force_n``)."""
    measure = measure or params.pso.measure
    prob = _problem(meas, measure)
    settings = pso.PsoSettings.from_params(params.pso, algorithm, n_particles=n_particles, n_iterations=n_iterations)
    res = pso.minimize(prob.cost, params.pso.lower_bounds, params.pso.upper_bounds, settings, seed=seed,
                       callback=None if progress is None else (lambda i, f: progress()))
    ref = reference or _reference(meas, params, measure)
    threshold = params.pso.threshold_factor * ref.fitness
    converged = bool(res.fitness <= threshold)
    pso_part = {
        "params": prob.as_dict(res.x),
        "fitness": res.fitness,
        "rmse_n": prob.rmse(res.x),
        "converged": converged,
        "threshold": threshold,
        "threshold_definition": f"pso.threshold_factor {params.pso.threshold_factor:g} x the reference fitness",
    }
    use_ref = bool(ref.certified and ref.fitness < res.fitness)
    chosen = ({"params": dict(ref.params), "fitness": ref.fitness, "rmse_n": ref.rmse_n} if use_ref else
              {k: pso_part[k] for k in ("params", "fitness", "rmse_n")})
    out = {
        "algorithm": algorithm,
        "result_from": "reference_fit" if use_ref else "pso",
        **chosen,
        "fitness_definition": prob.definition,
        "measure": measure,
        "pso": pso_part,
        "iterations": res.iterations,
        "evaluations": res.evaluations,
        "n_particles": settings.n_particles,
        "seed": seed,
        "wall_time_s": res.wall_time_s,
        "bounds": {k: [lo, hi] for k, lo, hi in zip(PARAM_NAMES, params.pso.lower_bounds, params.pso.upper_bounds, strict=True)},
        "reference_fit": {
            "params": ref.params,
            "fitness": ref.fitness,
            "rmse_n": ref.rmse_n,
            "certified": ref.certified,
            "method": f"(beta, lambda) grid {ref.grid_points} points + Nelder-Mead, linear least squares in (k1, k2, dp, alpha >= 0)",
        },
        "gap_to_reference": res.fitness - ref.fitness,
        "samples": int(meas.voltage_v.size),
        "source": meas.source,
        "_arrays": {
            "history": res.history,
            "model_force_n": prob.model_force(res.x),
            "reference_force_n": prob.model_force(ref.theta),
        },
    }
    out["summary_line"] = summary_line(out)
    return out


def summary_line(res: dict) -> str:
    """One terminal line: which answer is the result, and whether the PSO converged."""
    p, ref = res["pso"], res["reference_fit"]
    ratio = p["fitness"] / ref["fitness"] if ref["fitness"] > 0 else float("inf")
    state = "converged" if p["converged"] else "NOT converged"
    head = ("result: the certified reference fit" if res["result_from"] == "reference_fit"
            else "result: the PSO's fit")
    return (f"{head} (fitness {res['fitness']:.4g}); {res['algorithm']} PSO {state} (fitness {p['fitness']:.4g}, "
            f"{ratio:.3g}x the reference {ref['fitness']:.4g}; threshold {p['threshold']:.4g})"
            + ("" if ref["certified"] else "; the reference fit is not certified for this measure"))


def iterations_to_threshold(history: np.ndarray, threshold: float) -> int | None:
    """First iteration whose best fitness is ≤ threshold (None if never reached)."""
    hit = np.flatnonzero(np.asarray(history) <= threshold)
    return int(hit[0]) if hit.size else None


def _stats(x: np.ndarray) -> dict:
    x = np.asarray(x, dtype=float)
    return {
        "mean": float(np.mean(x)),
        "median": float(np.median(x)),
        "std": float(np.std(x, ddof=1)) if x.size > 1 else 0.0,
        "min": float(np.min(x)),
        "max": float(np.max(x)),
        "q25": float(np.quantile(x, 0.25)),
        "q75": float(np.quantile(x, 0.75)),
    }


def pso_compare(
    meas: Measurement,
    params,
    seeds: int = 30,
    measure: str | None = None,
    n_particles: int | None = None,
    n_iterations: int | None = None,
    progress: Callable[[], None] | None = None,
) -> dict:
    """Both PSO variants, seeds 0..seeds−1, same budget and bounds, on one record (Fig. 5).

    Returns a summary (per variant: final fitness statistics, iterations to reach the threshold
    ``threshold_factor × reference fitness``, success count) and the convergence curves."""
    measure = measure or params.pso.measure
    prob = _problem(meas, measure)
    ref = _reference(meas, params, measure)
    threshold = params.pso.threshold_factor * ref.fitness
    out: dict = {"fitness_definition": prob.definition, "measure": measure, "seeds": seeds,
                 "reference_fitness": ref.fitness, "reference_params": ref.params,
                 "threshold": threshold, "threshold_definition": f"{params.pso.threshold_factor} x reference-fit fitness",
                 "variants": {}, "_curves": {}}
    for variant in pso.VARIANTS:
        s = pso.PsoSettings.from_params(params.pso, variant, n_particles=n_particles, n_iterations=n_iterations)
        finals, iters, curves = [], [], []
        for seed in range(seeds):
            r = pso.minimize(prob.cost, params.pso.lower_bounds, params.pso.upper_bounds, s, seed=seed)
            finals.append(r.fitness)
            iters.append(iterations_to_threshold(r.history, threshold))
            curves.append(r.history)
            if progress is not None:
                progress()
        reached = [i for i in iters if i is not None]
        out["variants"][variant] = {
            "n_particles": s.n_particles,
            "n_iterations": s.n_iterations,
            "final_fitness": _stats(finals),
            "final_fitness_per_seed": finals,
            "gap_to_reference": _stats(np.array(finals) - ref.fitness),
            "reached_threshold": len(reached),
            "iterations_to_threshold": _stats(reached) if reached else None,
            "iterations_to_threshold_per_seed": iters,
        }
        out["_curves"][variant] = np.array(curves)
    imp, std = (out["variants"][v]["final_fitness"]["median"] for v in ("improved", "standard"))
    out["verdict"] = (
        f"median final fitness: improved {imp:.4g}, standard {std:.4g}: "
        + ("the improved PSO is better on this record" if imp < std else "the improved PSO is NOT better on this record")
    )
    return out


def _references(pc, fs: float) -> dict[str, np.ndarray]:
    n = int(round(pc.duration_s * fs))
    t = np.arange(n) / fs
    sine = pc.sine_mean_n + pc.sine_amplitude_n * np.sin(2 * np.pi * pc.sine_frequency_hz * t)
    step = np.where(t >= 0.25 * pc.duration_s, pc.step_to_n, pc.step_from_n)
    return {"time_s": t, "sine": sine, "step": step}


def control_comparison(params, seed: int = 0) -> dict:
    """Fig. 6 comparison: four control modes × two references × (plant = model, plant perturbed).

    Metrics per run: RMS and peak |y_ref − y| over the whole run (including the start from rest, u = 0, and the
    step itself) and over its second half (after the step and the start-up transients). Returns ``metrics`` (nested dict) and ``traces`` for the plot."""
    pc, pz = params.piezo_control, params.piezo
    fs = pc.sample_rate_hz
    refs = _references(pc, fs)
    model = np.array(bouc_wen_theta(pz))
    plants = {"nominal": model, "mismatch": model * np.asarray(pc.mismatch)}
    metrics: dict = {}
    traces: dict = {"time_s": refs["time_s"]}
    for pname, plant in plants.items():
        for rname in ("sine", "step"):
            yref = refs[rname]
            for mode in MODES:
                r = simulate_tracking(yref, 1.0 / fs, model, plant, pc, pz, mode=mode, seed=seed)
                e = yref - r["force_n"]
                late = e[e.size // 2 :]
                metrics.setdefault(pname, {}).setdefault(rname, {})[mode] = {
                    "rms_error_n": float(np.sqrt(np.mean(e**2))),
                    "peak_error_n": float(np.max(np.abs(e))),
                    "rms_error_second_half_n": float(np.sqrt(np.mean(late**2))),
                    "peak_error_second_half_n": float(np.max(np.abs(late))),
                    "saturated_fraction": float(np.mean(r["saturated"])),
                }
                traces[f"{pname}/{rname}/{mode}/force_n"] = r["force_n"]
                traces[f"{pname}/{rname}/{mode}/voltage_v"] = r["voltage_v"]
            traces[f"{rname}/reference_n"] = yref
    return {
        "metrics": metrics,
        "plant_mismatch_ratios": dict(zip(PARAM_NAMES, pc.mismatch, strict=True)),
        "sample_rate_hz": fs,
        "gains": {"kp_v_per_n": pc.kp_v_per_n, "ki_v_per_n_s": pc.ki_v_per_n_s, "kd_v_s_per_n": pc.kd_v_s_per_n},
        "voltage_range_v": [pz.min_voltage_v, pz.max_voltage_v],
        "feedback": "measured force of the previous sample (one-sample computation delay)",
        "traces": traces,
    }


def measurement_from_columns(cols: dict, source: str = "<simulated>") -> Measurement:
    """Validate simulated columns as a :class:`Measurement` (the same checks as a file)."""
    return validate_measurement(cols["time_s"], cols["voltage_v"], cols["force_n"], source=source)
