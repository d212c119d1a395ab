"""Particle swarm optimisation, standard and improved (paper Eqs 18–21), over a vectorised cost.

One optimiser, two schedules. Each iteration i = 1..N updates every particle (Eqs 18–19)::

    v ← w v + c1 r1 ∘ (pbest − x) + c2 r2 ∘ (gbest − x),   x ← x + v      (r1, r2 ~ U(0,1) per component)

* **standard**: constant w, c1, c2 (defaults: Clerc & Kennedy 2002, w = 0.7298, c1 = c2 = 1.49618);
* **improved** (the paper's): tanh inertia weight (Eq 20) and linearly varying learning factors (Eq 21)::

      w(i)  = w_max − (w_max − w_min) · tanh(a · i/N)
      c1(i) = c1,max − (c1,max − c1,min) · i/N,     c2(i) = c2,min + (c2,max − c2,min) · i/N

  The paper writes tanh(a i) with the raw iteration count; here i is normalised by N so that ``a`` is
  dimensionless and the schedule does not depend on the budget (a = 3: w reaches w_min + 0.5 % of the span
  at i = N). With a' = a/N the two forms are identical.

Handling, identical for both variants (so a comparison isolates the schedules): positions start uniform in
the box, velocities uniform in ±v_max; |v| ≤ v_max = ``velocity_fraction`` × (upper − lower) per component;
a particle leaving the box is put back on the violated bound and that velocity component is zeroed
(absorbing wall). Non-finite costs count as +inf. The cost takes an (n, d) array and returns (n,): the whole
swarm is evaluated in one call. Random numbers come from ``numpy.random.default_rng(seed)``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError

__all__ = ["PsoSettings", "PsoResult", "schedule", "minimize", "VARIANTS"]

VARIANTS = ("improved", "standard")


@dataclass(frozen=True)
class PsoSettings:
    """Budget and schedule constants of one PSO run (see the module docstring for the equations). Their values
    (and their sources) live only in the ``[pso]`` section of the parameter file: :meth:`from_params`, or
    :meth:`paper` for ``params/paper.toml``'s."""

    variant: str
    n_particles: int
    n_iterations: int
    w_max: float
    w_min: float
    tanh_a: float
    c1_max: float
    c1_min: float
    c2_min: float
    c2_max: float
    standard_w: float
    standard_c1: float
    standard_c2: float
    velocity_fraction: float

    def __post_init__(self):
        if self.variant not in VARIANTS:
            raise ConfigError(f"PSO variant {self.variant!r}: allowed {', '.join(VARIANTS)}")

    @classmethod
    def from_params(cls, pso, variant: str = "improved", **overrides) -> PsoSettings:
        """Settings from a :class:`swashplate.params.piezo.PsoParams` section."""
        names = {f.name for f in dataclasses.fields(cls)} - {"variant"}
        kw = {n: getattr(pso, n) for n in names}
        kw.update({k: v for k, v in overrides.items() if v is not None})
        return cls(variant=variant, **kw)

    @classmethod
    def paper(cls, variant: str = "improved", **overrides) -> PsoSettings:
        """Settings from the ``[pso]`` section of ``params/paper.toml``."""
        from ..params import default_parameters

        return cls.from_params(default_parameters().pso, variant, **overrides)


@dataclass
class PsoResult:
    """Outcome of :func:`minimize`. ``history[i]`` is the best cost after iteration i (0 = initial swarm)."""

    x: np.ndarray
    fitness: float
    history: np.ndarray
    iterations: int
    evaluations: int
    seed: int | None
    variant: str
    wall_time_s: float
    schedule: dict = field(default_factory=dict)


def schedule(s: PsoSettings, i: int) -> tuple[float, float, float]:
    """(w, c1, c2) at iteration i (1..N): constants for 'standard', Eqs 20–21 for 'improved'."""
    if s.variant == "standard":
        return s.standard_w, s.standard_c1, s.standard_c2
    r = i / s.n_iterations
    w = s.w_max - (s.w_max - s.w_min) * math.tanh(s.tanh_a * r)
    c1 = s.c1_max - (s.c1_max - s.c1_min) * r
    c2 = s.c2_min + (s.c2_max - s.c2_min) * r
    return w, c1, c2


def _safe(f: np.ndarray) -> np.ndarray:
    f = np.asarray(f, dtype=float)
    return np.where(np.isfinite(f), f, np.inf)


def minimize(
    cost: Callable[[np.ndarray], np.ndarray],
    lower,
    upper,
    settings: PsoSettings | None = None,
    seed: int | None = 0,
    callback: Callable[[int, float], None] | None = None,
) -> PsoResult:
    """Minimise ``cost`` (swarm (n, d) → (n,)) over the box [lower, upper] with PSO (Eqs 18–21)."""
    s = settings or PsoSettings.paper()
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    if lo.shape != hi.shape or lo.ndim != 1 or not np.all(hi > lo):
        raise ConfigError("PSO bounds: lower and upper must be 1-D of equal length with upper > lower everywhere")
    d, n = lo.size, s.n_particles
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    vmax = s.velocity_fraction * (hi - lo)
    x = lo + rng.random((n, d)) * (hi - lo)
    v = (2.0 * rng.random((n, d)) - 1.0) * vmax
    f = _safe(cost(x))
    pbest, pbest_f = x.copy(), f.copy()
    g = int(np.argmin(pbest_f))
    gbest, gbest_f = pbest[g].copy(), float(pbest_f[g])
    history = np.empty(s.n_iterations + 1)
    history[0] = gbest_f
    ws, c1s, c2s = np.empty(s.n_iterations), np.empty(s.n_iterations), np.empty(s.n_iterations)
    for i in range(1, s.n_iterations + 1):
        w, c1, c2 = schedule(s, i)
        ws[i - 1], c1s[i - 1], c2s[i - 1] = w, c1, c2
        r1 = rng.random((n, d))
        r2 = rng.random((n, d))
        v = w * v + c1 * r1 * (pbest - x) + c2 * r2 * (gbest - x)  # Eq 18
        np.clip(v, -vmax, vmax, out=v)
        x = x + v  # Eq 19
        out_lo, out_hi = x < lo, x > hi
        if out_lo.any() or out_hi.any():
            x = np.where(out_lo, lo, np.where(out_hi, hi, x))
            v[out_lo | out_hi] = 0.0
        f = _safe(cost(x))
        better = f < pbest_f
        pbest[better] = x[better]
        pbest_f[better] = f[better]
        g = int(np.argmin(pbest_f))
        if pbest_f[g] < gbest_f:
            gbest, gbest_f = pbest[g].copy(), float(pbest_f[g])
        history[i] = gbest_f
        if callback is not None:
            callback(i, gbest_f)
    return PsoResult(
        x=gbest,
        fitness=gbest_f,
        history=history,
        iterations=s.n_iterations,
        evaluations=n * (s.n_iterations + 1),
        seed=seed,
        variant=s.variant,
        wall_time_s=time.perf_counter() - t0,
        schedule={"w": ws, "c1": c1s, "c2": c2s},
    )
