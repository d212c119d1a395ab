"""Exact reference fit of Eq 17: a (β, λ) search with linear least squares inside (variable projection).

Why it certifies the optimum: with h(0) = 0 and α ≥ 0, q = h/α obeys dq/du = 1 − β s q − λ|q| (s = sign u̇),
an ODE free of α. So for fixed (β, λ) the model force::

    ŷ = k1 u³ + k2 u² + d_p u − α q(u; β, λ)

is *linear* in (k1, k2, d_p, α), and the best of those four for given (β, λ) is one linear least-squares
solve (with α ≥ 0 enforced: if the unconstrained α is negative the best feasible α is 0). What remains is
the profile SSE(β, λ) over two variables, searched exhaustively on a grid over the same (β, λ) box the PSO
searches, then refined by Nelder–Mead from the best grid minima. k1, k2, d_p, α are not boxed here, so the
result is a lower bound on the least-squares error of any PSO result in the box: PSO can equal it, never
beat it (up to the grid-refinement tolerance). The certificate holds for the RMS-based measures
(``nrmse_range``, ``nrmse_std``, ``rmse``), all monotone in the SSE; not for ``nmae_range``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize as sp_minimize

from ..compile import njit
from ..physics.piezo import PARAM_NAMES, hysteresis_step
from .bouc_wen_fit import BoucWenProblem

__all__ = ["ReferenceFit", "reference_fit", "profile_sse"]


@njit(cache=True)
def _unit_hysteresis_grid(u, betas, lams, out):
    for g in range(betas.shape[0]):
        b, lam = betas[g], lams[g]
        q = 0.0
        out[g, 0] = 0.0
        for i in range(1, u.shape[0]):
            q = hysteresis_step(q, u[i] - u[i - 1], 1.0, b, lam)
            out[g, i] = q


def _unit_q(u: np.ndarray, betas: np.ndarray, lams: np.ndarray) -> np.ndarray:
    out = np.empty((betas.size, u.size))
    _unit_hysteresis_grid(np.ascontiguousarray(u, float), np.ascontiguousarray(betas, float),
                          np.ascontiguousarray(lams, float), out)
    return out


class _Projector:
    """Least squares in (k1, k2, dp) ⊕ α via an orthonormal basis of the polynomial columns."""

    def __init__(self, u: np.ndarray, y: np.ndarray):
        self.P = np.column_stack([u**3, u**2, u])
        self.scale = np.max(np.abs(self.P), axis=0)
        self.scale[self.scale == 0] = 1.0
        self.Qp, _ = np.linalg.qr(self.P / self.scale)
        self.y = y
        self.y_t = y - self.Qp @ (self.Qp.T @ y)  # residual of y after the polynomial fit (α = 0)
        self.sse0 = float(self.y_t @ self.y_t)

    def sse(self, Q: np.ndarray) -> np.ndarray:
        """SSE of the best fit with α ≥ 0 for each row q of Q (regressor −q)."""
        Qt = Q - (Q @ self.Qp) @ self.Qp.T
        qq = np.einsum("ij,ij->i", Qt, Qt)
        qy = Qt @ self.y_t
        alpha = np.where(qq > 0, -qy / np.where(qq > 0, qq, 1.0), 0.0)
        gain = np.where(alpha > 0, qy**2 / np.where(qq > 0, qq, 1.0), 0.0)
        return np.maximum(self.sse0 - gain, 0.0)

    def solve(self, q: np.ndarray) -> np.ndarray:
        """(k1, k2, dp, alpha) for one q, α ≥ 0."""
        X = np.column_stack([self.P / self.scale, -q])
        c, *_ = np.linalg.lstsq(X, self.y, rcond=None)
        if c[3] < 0:
            c3, *_ = np.linalg.lstsq(self.P / self.scale, self.y, rcond=None)
            c = np.append(c3, 0.0)
        return np.append(c[:3] / self.scale, c[3])


def profile_sse(u, y, beta, lam) -> float:
    """SSE of the best (k1, k2, dp, α ≥ 0) for the given (β, λ)."""
    proj = _Projector(np.asarray(u, float), np.asarray(y, float))
    return float(proj.sse(_unit_q(np.asarray(u, float), np.array([beta]), np.array([lam])))[0])


@dataclass(frozen=True)
class ReferenceFit:
    theta: np.ndarray
    sse: float
    rmse_n: float
    fitness: float
    measure: str
    grid_points: int
    certified: bool

    @property
    def params(self) -> dict[str, float]:
        return {k: float(v) for k, v in zip(PARAM_NAMES, self.theta, strict=True)}


def reference_fit(
    u,
    y,
    beta_bounds: tuple[float, float],
    lambda_bounds: tuple[float, float],
    measure: str = "nrmse_range",
    grid: int = 61,
    n_refine: int = 5,
) -> ReferenceFit:
    """Global least-squares fit of Eq 17: ``grid`` × ``grid`` (β, λ) points, then Nelder–Mead refinement."""
    u = np.ascontiguousarray(u, dtype=float)
    y = np.ascontiguousarray(y, dtype=float)
    proj = _Projector(u, y)
    bl, bh = map(float, beta_bounds)
    ll, lh = map(float, lambda_bounds)
    B, L = np.meshgrid(np.linspace(bl, bh, grid), np.linspace(ll, lh, grid), indexing="ij")
    sse = np.empty(B.size)
    chunk = max(1, int(4e6 // max(u.size, 1)))
    bf, lf = B.ravel(), L.ravel()
    for s in range(0, B.size, chunk):
        sse[s : s + chunk] = proj.sse(_unit_q(u, bf[s : s + chunk], lf[s : s + chunk]))
    S = sse.reshape(B.shape)
    # local minima of the grid (8-neighbourhood), best first
    pad = np.pad(S, 1, constant_values=np.inf)
    neigh = np.min(
        [pad[1 + di : 1 + di + grid, 1 + dj : 1 + dj + grid] for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj],
        axis=0,
    )
    cand = np.argwhere(S <= neigh)
    cand = cand[np.argsort(S[cand[:, 0], cand[:, 1]])][:n_refine]
    span = np.array([bh - bl, lh - ll])
    lo_b, hi_b = np.array([bl, ll]), np.array([bh, lh])

    def f(z):
        bz = np.clip(lo_b + z * span, lo_b, hi_b)
        return float(proj.sse(_unit_q(u, bz[:1], bz[1:]))[0])

    best_z, best_f = None, np.inf
    for i, j in cand:
        z0 = (np.array([B[i, j], L[i, j]]) - lo_b) / span
        r = sp_minimize(f, z0, method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-14 * (1 + S[i, j]),
                                                              "maxiter": 2000, "initial_simplex": None})
        if r.fun < best_f:
            best_z, best_f = r.x, float(r.fun)
    bz = np.clip(lo_b + best_z * span, lo_b, hi_b)
    lin = proj.solve(_unit_q(u, bz[:1], bz[1:])[0])
    theta = np.array([lin[0], lin[1], lin[2], lin[3], bz[0], bz[1]])
    prob = BoucWenProblem(u, y, measure)
    fit = prob.fitness(theta)
    rmse = prob.rmse(theta)
    return ReferenceFit(
        theta=theta,
        sse=rmse**2 * u.size,
        rmse_n=rmse,
        fitness=fit,
        measure=measure,
        grid_points=grid * grid,
        certified=measure != "nmae_range",
    )
