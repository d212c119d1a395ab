"""The Bouc–Wen identification problem: fitness definitions and the swarm-vectorised, compiled cost.

The paper reports fitness values (0.0454 standard, 0.0215 improved PSO) without defining them. Here the
fitness is an error measure between the measured force y_m and the model force ŷ (Eq 17, h = 0 at the first
sample) over the N samples, selectable:

* ``nrmse_range`` (default): sqrt(mean((y_m − ŷ)²)) / (max y_m − min y_m)
* ``nrmse_std``:             sqrt(mean((y_m − ŷ)²)) / std(y_m)
* ``rmse``:                  sqrt(mean((y_m − ŷ)²))  in N
* ``nmae_range``:            mean|y_m − ŷ| / (max y_m − min y_m)

The three RMS-based measures are monotone in the sum of squares, so the least-squares reference fit
(:mod:`.reference_fit`) certifies their optimum; ``nmae_range`` is not certified by it.

The cost kernel evaluates the whole swarm in one call, fusing the forward model (the exact operator update
of :func:`swashplate.physics.piezo.hysteresis_step`) with the error accumulation: no (n, N) array is made.
Two compiled variants: serial (the default) and ``prange`` over particles (numba ``parallel=True``). Thread
start-up dominates loops as short as a swarm's, so the serial one is the default; ``benchmarks/bench_pso.py``
prints both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import prange

from ..compile import njit
from ..errors import ConfigError
from ..physics.piezo import PARAM_NAMES, hysteresis_step, swarm_forward

__all__ = ["MEASURES", "fitness_definition", "BoucWenProblem", "swarm_cost"]

#: measure name -> (kernel code, definition printed with every result)
MEASURES: dict[str, tuple[int, str]] = {
    "nrmse_range": (0, "fitness = sqrt(mean((F_meas - F_model)^2)) / (max(F_meas) - min(F_meas))"),
    "nrmse_std": (0, "fitness = sqrt(mean((F_meas - F_model)^2)) / std(F_meas)"),
    "rmse": (0, "fitness = sqrt(mean((F_meas - F_model)^2)) [N]"),
    "nmae_range": (1, "fitness = mean(|F_meas - F_model|) / (max(F_meas) - min(F_meas))"),
}


def fitness_definition(measure: str) -> str:
    """The one-line definition of a fitness measure (model force from Eq 17 with h = 0 at the first sample)."""
    if measure not in MEASURES:
        raise ConfigError(f"fitness measure {measure!r}: allowed {', '.join(MEASURES)}")
    return MEASURES[measure][1] + "; F_model from Eq 17 with h = 0 at the first sample"


@njit(cache=True, inline="always")
def _one_cost(theta, p, u, y, code):
    k1, k2, dp, a, b, lam = theta[p, 0], theta[p, 1], theta[p, 2], theta[p, 3], theta[p, 4], theta[p, 5]
    h = 0.0
    acc = 0.0
    m = u.shape[0]
    for i in range(m):
        if i > 0:
            h = hysteresis_step(h, u[i] - u[i - 1], a, b, lam)
        ui = u[i]
        e = y[i] - (((k1 * ui + k2) * ui + dp) * ui - h)
        if code == 0:
            acc += e * e
        else:
            acc += abs(e)
    acc /= m
    return np.sqrt(acc) if code == 0 else acc


@njit(cache=True)
def _cost_serial(theta, u, y, code, scale, out):
    for p in range(theta.shape[0]):
        out[p] = _one_cost(theta, p, u, y, code) / scale


@njit(cache=True, parallel=True)
def _cost_parallel(theta, u, y, code, scale, out):
    for p in prange(theta.shape[0]):
        out[p] = _one_cost(theta, p, u, y, code) / scale


def swarm_cost(theta, u, y, measure: str = "nrmse_range", parallel: bool = False) -> np.ndarray:
    """Fitness of every parameter set in ``theta`` (n, 6) on the data (u, y): one compiled call."""
    code, _ = MEASURES[measure]
    theta = np.ascontiguousarray(np.atleast_2d(theta), dtype=float)
    u = np.ascontiguousarray(u, dtype=float)
    y = np.ascontiguousarray(y, dtype=float)
    out = np.empty(theta.shape[0])
    (_cost_parallel if parallel else _cost_serial)(theta, u, y, code, _scale(y, measure), out)
    return out


def _scale(y: np.ndarray, measure: str) -> float:
    if measure in ("nrmse_range", "nmae_range"):
        s = float(np.max(y) - np.min(y))
    elif measure == "nrmse_std":
        s = float(np.std(y))
    else:
        s = 1.0
    return s if s > 0 else 1.0


@dataclass(frozen=True)
class BoucWenProblem:
    """Fit Eq 17 to a measured (voltage, force) record with a chosen error measure."""

    voltage_v: np.ndarray
    force_n: np.ndarray
    measure: str = "nrmse_range"
    parallel: bool = False

    def __post_init__(self):
        fitness_definition(self.measure)  # validates the name

    @property
    def definition(self) -> str:
        return fitness_definition(self.measure)

    def cost(self, theta: np.ndarray) -> np.ndarray:
        """Vectorised fitness: (n, 6) → (n,)."""
        return swarm_cost(theta, self.voltage_v, self.force_n, self.measure, self.parallel)

    def fitness(self, theta) -> float:
        return float(self.cost(np.asarray(theta, dtype=float)[None, :])[0])

    def model_force(self, theta) -> np.ndarray:
        return swarm_forward(np.asarray(theta, dtype=float)[None, :], self.voltage_v)[0]

    def rmse(self, theta) -> float:
        return float(np.sqrt(np.mean((self.force_n - self.model_force(theta)) ** 2)))

    @staticmethod
    def as_dict(theta) -> dict[str, float]:
        return {k: float(v) for k, v in zip(PARAM_NAMES, theta, strict=True)}
