"""Controller tuning: the project's improved PSO (paper Eqs 18-21) over controller and compensation gains.

Each swarm evaluation is one batch of cases run through the study runner's Dask path
(:func:`swashplate.study.runner.evaluate`), so the particles of an iteration are simulated in parallel on the
local or a remote cluster, and every evaluation is appended to ``DIR/evaluations.jsonl`` as it completes.

Experiments (the full nonlinear model in both):

* ``step``: the electromechanical mechanism, 0 -> 18 deg, 0.2 s, LuGre friction on, the [load] moment (fast);
* ``switching``: +18 -> -18 deg against the per-chamber pump with the piezo stiffness compensation on, 0.15 s.

Objective, smaller is better (seconds)::

    J = t_s + 0.002 s/% * overshoot + 0.001 s/deg * excess variation        (settled within the trace)
    J = 1 s + trace length + the same terms                                 (not settled)
    J = inf                                                                 (the simulation failed)

with t_s the 2 % settling time, the overshoot in % of the step and the excess variation (total variation beyond
the net change: chatter and ringing) in deg. The limits of the drive (current, voltage, speed) are enforced by
the model's clamps; a gain set that drives them into oscillation pays through t_s and the excess variation.
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError

__all__ = ["TuneSettings", "DEFAULT_GAINS", "objective", "parse_gain", "tune", "tuned_text"]

#: Tuned parameters and their PSO bounds per experiment (section.field -> (low, high)).
DEFAULT_GAINS: dict[str, dict[str, tuple[float, float]]] = {
    "step": {
        "controller.position_bandwidth_hz": (5.0, 40.0),
        "controller.speed_bandwidth_hz": (30.0, 200.0),
        "controller.speed_integral_time_s": (0.005, 0.1),
    },
    "switching": {
        "controller.position_bandwidth_hz": (5.0, 40.0),
        "controller.speed_bandwidth_hz": (30.0, 200.0),
        "controller.speed_integral_time_s": (0.005, 0.1),
        "stiffness_compensation.engagement_margin": (1.0, 3.0),
        "stiffness_compensation.move_force_fraction": (0.2, 1.0),
    },
}

OVERSHOOT_WEIGHT_S_PER_PCT = 0.002
VARIATION_WEIGHT_S_PER_DEG = 0.001
UNSETTLED_PENALTY_S = 1.0


@dataclass(frozen=True)
class TuneSettings:
    experiment: str = "step"
    particles: int = 8
    iterations: int = 6
    seed: int = 0
    duration_s: float | None = None
    gains: dict | None = None  # section.field -> (low, high); None: DEFAULT_GAINS[experiment]
    solver: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.experiment not in DEFAULT_GAINS:
            raise ConfigError(f"--experiment {self.experiment!r}: allowed {', '.join(map(repr, DEFAULT_GAINS))}")
        if not (isinstance(self.particles, int) and 2 <= self.particles <= 1000):
            raise ConfigError(f"--particles {self.particles}: must be an integer in [2, 1000]")
        if not (isinstance(self.iterations, int) and 1 <= self.iterations <= 10000):
            raise ConfigError(f"--iterations {self.iterations}: must be an integer in [1, 10000]")
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise ConfigError(f"--seed {self.seed}: must be a non-negative integer")
        if self.duration_s is not None and not (0 < self.duration_s <= 10):
            raise ConfigError(f"--duration-s {self.duration_s}: must be in (0, 10] s")

    def bounds(self) -> dict[str, tuple[float, float]]:
        return dict(self.gains) if self.gains else dict(DEFAULT_GAINS[self.experiment])

    def options(self) -> dict:
        from .experiments import check_options

        o = {}  # the registry's defaults (experiments/registry.py), the duration as given
        if self.duration_s is not None:
            o["duration_s"] = float(self.duration_s)
        return check_options(self.experiment, o)


def parse_gain(text: str) -> tuple[str, tuple[float, float]]:
    """``section.field=LOW:HIGH`` -> (name, (low, high))."""
    m = re.fullmatch(r"\s*([A-Za-z0-9_]+\.[A-Za-z0-9_]+)\s*=\s*([^:]+):(.+)", text)
    if not m:
        raise ConfigError(f"--gain {text!r}: write section.field=LOW:HIGH, e.g. controller.position_bandwidth_hz=5:40")
    try:
        lo, hi = float(m.group(2)), float(m.group(3))
    except ValueError:
        raise ConfigError(f"--gain {text!r}: LOW and HIGH must be numbers") from None
    return m.group(1), (lo, hi)


def _check_bounds(params, bounds: dict) -> None:
    from ..params import SECTIONS
    from ..params._schema import build_section

    data = params.as_dict()
    for name, (lo, hi) in bounds.items():
        section, _, fld = name.partition(".")
        if section not in data or fld not in data[section]:
            raise ConfigError(f"--gain {name}: no such parameter (use section.field, e.g. controller.position_bandwidth_hz)")
        if isinstance(data[section][fld], bool) or not isinstance(data[section][fld], float):
            raise ConfigError(f"--gain {name}: not a real-valued parameter")
        if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
            raise ConfigError(f"--gain {name}={lo}:{hi}: need finite LOW < HIGH")
        for v in (lo, hi):
            table = dict(data[section])
            table[fld] = v
            try:
                build_section(SECTIONS[section], table, section)
            except ConfigError as exc:
                raise ConfigError(f"--gain {name}={lo:g}:{hi:g}: bound {v:g} is outside the field's range ({exc})") \
                    from None


def objective(row: dict, duration_s: float) -> float:
    """J (s) of one evaluated case (module docstring); inf for a failed case."""
    if row.get("status") != "ok":
        return math.inf
    m = row["metrics"]
    ts = m.get("settling_time_s", math.nan)
    settled = bool(m.get("settled_within_trace")) and ts is not None and math.isfinite(ts)
    j = ts if settled else UNSETTLED_PENALTY_S + duration_s
    os_ = m.get("overshoot_pct", 0.0)
    ev = m.get("excess_variation_deg", 0.0)
    j += OVERSHOOT_WEIGHT_S_PER_PCT * (os_ if math.isfinite(os_) else 100.0)
    j += VARIATION_WEIGHT_S_PER_DEG * (ev if math.isfinite(ev) else 100.0)
    return float(j)


def _round(v: float, digits: int = 5) -> float:
    return float(f"{v:.{digits}g}")


def tuned_text(text: str, values: dict[str, float], note: str) -> str:
    """``text`` (a parameter TOML) with the lines of ``values`` replaced and tagged ``# [T] tuned ...``."""
    from ..params import template_with_values

    header = f"# Tuned by swashplate tune ({note}): the values tagged [T] were found by the improved PSO.\n"
    return header + template_with_values(values, f"tuned by swashplate tune: {note}", text=text, validate=False)


def tune(params, settings: TuneSettings, out_dir, *, config_path=None, client=None, scheduler=None, workers=None,
         progress: bool = True) -> dict:
    """Run the PSO, write ``tuned.toml``, ``tune.json`` and ``evaluations.jsonl`` into ``out_dir``; return tune.json."""
    import contextlib

    from tqdm.auto import tqdm

    from ..identify.pso import PsoSettings, minimize
    from ..io import atomic_write, run_record, write_json
    from ..params import load_parameters, template_text
    from .runner import ResultStore, evaluate, open_client
    from .spec import Case, _hash, case_key

    bounds = settings.bounds()
    _check_bounds(params, bounds)
    names = list(bounds)
    lower = np.array([bounds[n][0] for n in names])
    upper = np.array([bounds[n][1] for n in names])
    options = settings.options()
    duration = options["duration_s"]
    base_text = Path(config_path).read_text(encoding="utf-8") if config_path else template_text()
    base_hash = _hash(params.as_dict())
    out_dir = Path(out_dir)
    store = ResultStore(out_dir, log_name="evaluations.jsonl")
    out_dir.mkdir(parents=True, exist_ok=True)
    counter = [0]
    cache: dict[str, dict] = {}
    pso = PsoSettings.from_params(params.pso, variant="improved", n_particles=settings.particles,
                                  n_iterations=settings.iterations)
    total = settings.particles * (settings.iterations + 1) + 2
    bar = tqdm(total=total, desc="tune", unit="case", disable=not progress, dynamic_ncols=True)
    t0 = time.perf_counter()

    def make_case(values: dict) -> Case:
        inputs = {n: float(v) for n, v in values.items()}
        c = Case(index=counter[0], key=case_key(base_hash, settings.experiment, options, settings.solver, inputs),
                 inputs=inputs, experiment=settings.experiment, options=options, solver=settings.solver, base=params)
        counter[0] += 1
        return c

    def run_batch(cl, batch: list[dict]) -> list[dict]:
        cases = [make_case(v) for v in batch]
        todo = {c.key: c for c in cases if c.key not in cache}
        for row in evaluate(cl, todo.values()):
            store.append(row)
            cache[row["case_key"]] = row
            bar.update(1)
        bar.update(len(cases) - len(todo))
        return [cache[c.key] for c in cases]

    best = [math.inf]
    ctx = contextlib.nullcontext(client) if client is not None else open_client(scheduler, workers)
    try:
        with ctx as cl:
            before_values = {n: getattr(getattr(params, n.split(".")[0]), n.split(".")[1]) for n in names}
            before_row = run_batch(cl, [before_values])[0]
            cost_before = objective(before_row, duration)

            def cost(x: np.ndarray) -> np.ndarray:
                rows = run_batch(cl, [dict(zip(names, xi, strict=True)) for xi in x])
                f = np.array([objective(r, duration) for r in rows])
                best[0] = min(best[0], float(np.min(f)))
                bar.set_postfix_str(f"best J {best[0]:.4g} s (before {cost_before:.4g})")
                return f

            res = minimize(cost, lower, upper, pso, seed=settings.seed)
            tuned = {n: _round(float(v)) for n, v in zip(names, res.x, strict=True)}
            if not (res.fitness < cost_before):  # PSO found nothing better: keep the original values
                tuned = dict(before_values)
            after_row = run_batch(cl, [tuned])[0]
            cost_after = objective(after_row, duration)
    finally:
        bar.close()
        store.close()
    note = (f"{settings.experiment}, J {cost_before:.4g} -> {cost_after:.4g} s, PSO {settings.particles}x"
            f"{settings.iterations} seed {settings.seed}")
    text = tuned_text(base_text, tuned, note)
    tuned_path = out_dir / "tuned.toml"
    with atomic_write(tuned_path, "w") as fh:
        fh.write(text)
    check = load_parameters(tuned_path)  # the written file is a valid, complete parameter file
    for n, v in tuned.items():
        got = getattr(getattr(check, n.split(".")[0]), n.split(".")[1])
        if got != v:  # pragma: no cover - a line-replacement bug
            raise ConfigError(f"{tuned_path}: {n} reads back as {got}, expected {v}")
    result = {
        "experiment": settings.experiment,
        "options": options,
        "config": str(config_path) if config_path else "paper.toml",
        "objective": "J = t_s + 0.002 s/% * overshoot + 0.001 s/deg * excess variation; +1 s + trace if unsettled",
        "gains": {n: {"lower": float(bounds[n][0]), "upper": float(bounds[n][1]), "before": float(before_values[n]),
                      "after": float(tuned[n])} for n in names},
        "cost_before": cost_before,
        "cost_after": cost_after,
        "metrics_before": before_row["metrics"],
        "metrics_after": after_row["metrics"],
        "status_before": before_row["status"],
        "status_after": after_row["status"],
        "pso": {"variant": res.variant, "particles": settings.particles, "iterations": settings.iterations,
                "seed": settings.seed, "best_cost": res.fitness, "history": res.history,
                "evaluations": res.evaluations},
        "evaluations": counter[0],
        "simulations": len(cache),
        "wall_time_s": time.perf_counter() - t0,
        "tuned_file": str(tuned_path),
    }
    write_json(out_dir / "tune.json", result, run_record(params, seed=settings.seed, options=options))
    return result

