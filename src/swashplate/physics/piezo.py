"""Piezo stack: the asymmetric Bouc–Wen model (paper Eq 17), its hysteresis operator and its exact inverse.

Model (Zhang, Ma & Lin 2025, Eq 17; model-spec §2.1)::

    y = k1 u³ + k2 u² + d_p u − h                          (force output, N; u = drive voltage, V)
    ḣ = α u̇ − β |u̇| h − λ u̇ |h|                           (hysteresis operator)

The operator is rate independent: dividing by u̇ gives an ODE in u alone. On a monotone piece of input with
direction s = sign(u̇) and travelled distance Δ = |Δu|, the state in the direction of motion g = s·h obeys
(derivation: substitute h = s g, du = s dΔ)::

    dg/dΔ = α − β g − λ |g|  =  α − c₁ g  (g ≥ 0, c₁ = β + λ),   α − c₂ g  (g < 0, c₂ = β − λ)

a piecewise-*linear* ODE whose solution on each piece is the exponential::

    g(Δ) = g₀ e^{−cΔ} + α Δ φ(cΔ),   φ(x) = (1 − e^{−x}) / x   (→ g∞ + (g₀ − g∞) e^{−cΔ}, g∞ = α/c)

with the switch from the c₂ piece to the c₁ piece at the zero crossing Δ* = ln(1 − c₂ g₀/α)/c₂.

**Integration scheme.** The input between samples is taken as piecewise linear (linear interpolation of the
samples). On each sample interval u is then monotone and the closed form above is the *exact* solution, so
:func:`hysteresis_step` has no truncation error at all for piecewise-linear input (any step size, any
amplitude). For a smooth input the only error is the interpolation of u inside the intervals where u turns
around (the operator depends only on the path of u, not on time): the error is O(Δt²) and is shown by
``tests/test_piezo_model.py::test_convergence_smooth_input``. Assumes α ≥ 0 (h/α then obeys an α-free ODE,
which :mod:`swashplate.identify.reference_fit` uses). For β + λ > 0 the state stays within
|h| ≤ α/(β + λ) once it starts there (model-spec §2.1).

The same operator drives the Noël–Schoukens hysteretic oscillator (:func:`hysteretic_oscillator`), with
u → the oscillator displacement, there integrated in time by RK4 through :func:`hysteresis_rate`.

All kernels are numba ``@njit(cache=True)``; parameter vectors are ordered as :data:`PARAM_NAMES`.
"""

from __future__ import annotations

import math

import numpy as np

from ..compile import compiled_only, njit

__all__ = [
    "PARAM_NAMES",
    "TABLE2",
    "hysteresis_rate",
    "hysteresis_slopes",
    "polynomial_slope",
    "hysteresis_step",
    "hysteresis",
    "polynomial",
    "bouc_wen_force",
    "swarm_forward",
    "inverse_step",
    "inverse_bouc_wen",
    "hysteretic_oscillator",
    "saturation_bound",
]

#: Order of the parameter vector θ used by every vectorised kernel (units: N/V³, N/V², N/V, N/V, 1/V, 1/V).
PARAM_NAMES: tuple[str, ...] = ("k1", "k2", "dp", "alpha", "beta", "lambda")


def _table2() -> dict[str, float]:
    from ..params import default_parameters
    from ..params.piezo import bouc_wen_theta

    return dict(zip(PARAM_NAMES, bouc_wen_theta(default_parameters().piezo), strict=True))


#: The paper's identified values (Table 2, four decimals each), by name: read from ``params/paper.toml``'s
#: ``[piezo]`` section, where they live (with their source).
TABLE2: dict[str, float] = _table2()


def saturation_bound(alpha: float, beta: float, lam: float) -> float:
    """α/(β + λ): the magnitude h approaches on a long monotone branch (requires β + λ > 0)."""
    return alpha / (beta + lam)


@compiled_only
def _phi(x):
    """φ(x) = (1 − e^{−x})/x, accurate at x → 0 (φ(0) = 1) and for negative x."""
    if abs(x) < 1e-8:
        return 1.0 - 0.5 * x
    return -math.expm1(-x) / x


@compiled_only
def _log1p_ratio(x):
    """ln(1 + x)/x, with the limit 1 at x → 0."""
    if abs(x) < 1e-8:
        return 1.0 - 0.5 * x
    return math.log1p(x) / x


@njit(cache=True, inline="always")
def _linear_piece(g, d, alpha, c):
    """g e^{−cd} + α d φ(cd): one transcendental call (expm1), accurate for cd → 0 and cd < 0."""
    x = c * d
    em = math.expm1(-x)  # e^{−x} − 1
    if abs(x) < 1e-8:
        return g * (1.0 + em) + alpha * d * (1.0 - 0.5 * x)
    return g * (1.0 + em) - alpha * d * em / x


@compiled_only
def _advance(g, d, alpha, c1, c2):
    """Exact solution of dg/dΔ = α − c₁g (g ≥ 0), α − c₂g (g < 0) after travelling Δ = d ≥ 0."""
    if g < 0.0:
        ge = _linear_piece(g, d, alpha, c2)
        if ge <= 0.0:
            return ge
        # zero crossing at Δ* = ln(1 − c₂ g/α)/c₂ = (−g/α)·ln(1 + x)/x with x = −c₂ g/α (α > 0 here)
        x = -c2 * g / alpha
        ds = (-g / alpha) * _log1p_ratio(x)
        if ds > d:
            ds = d
        d = d - ds
        g = 0.0
    return _linear_piece(g, d, alpha, c1)


@compiled_only
def hysteresis_step(h, du, alpha, beta, lam):
    """Exact update of ḣ = α u̇ − β|u̇|h − λu̇|h| (Eq 17) over one step on which u changes linearly by ``du``."""
    if du >= 0.0:
        return _advance(h, du, alpha, beta + lam, beta - lam)
    return -_advance(-h, -du, alpha, beta + lam, beta - lam)


@compiled_only
def hysteresis_rate(h, udot, alpha, beta, lam):
    """ḣ = α u̇ − β |u̇| h − λ u̇ |h| (Eq 17): the operator as a time derivative, for ODE integrators."""
    return alpha * udot - beta * abs(udot) * h - lam * udot * abs(h)


@compiled_only
def hysteresis_slopes(h, udot, alpha, beta, lam):
    """``(dh'/dh, dh'/du')`` of :func:`hysteresis_rate`:
    ``-beta |u'| - lambda u' sgn(h)`` and ``alpha - beta sgn(u') h - lambda |h|``."""
    sh = 1.0 if h > 0.0 else (-1.0 if h < 0.0 else 0.0)
    su = 1.0 if udot > 0.0 else (-1.0 if udot < 0.0 else 0.0)
    return -beta * abs(udot) - lam * udot * sh, alpha - beta * su * h - lam * abs(h)


@compiled_only
def _hysteresis_path(u, alpha, beta, lam, h0, out):
    h = h0
    out[0] = h
    for i in range(1, u.shape[0]):
        h = hysteresis_step(h, u[i] - u[i - 1], alpha, beta, lam)
        out[i] = h


def hysteresis(u, alpha: float, beta: float, lam: float, h0: float = 0.0) -> np.ndarray:
    """h along a sampled input ``u`` (any signal: voltage, displacement, ...), exact for piecewise-linear u.

    ``h0`` is the state at the first sample (0: the virgin, depolarised-history state)."""
    u = np.ascontiguousarray(u, dtype=float)
    out = np.empty_like(u)
    if u.size:
        _hysteresis_path(u, float(alpha), float(beta), float(lam), float(h0), out)
    return out


@compiled_only
def polynomial(u, k1, k2, dp):
    """The anhysteretic part k1 u³ + k2 u² + d_p u of Eq 17 (Horner form)."""
    return ((k1 * u + k2) * u + dp) * u


@compiled_only
def polynomial_slope(u, k1, k2, dp):
    """``d/du`` of :func:`polynomial`: ``3 k1 u^2 + 2 k2 u + d_p``."""
    return (3.0 * k1 * u + 2.0 * k2) * u + dp


def bouc_wen_force(u, theta, h0: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Force y = k1u³ + k2u² + d_p u − h (Eq 17) and h along the sampled voltage ``u``.

    ``theta``: (k1, k2, dp, alpha, beta, lambda), a sequence or a mapping with those keys."""
    th = _theta(theta)
    u = np.ascontiguousarray(u, dtype=float)
    h = hysteresis(u, th[3], th[4], th[5], h0)
    return polynomial(u, th[0], th[1], th[2]) - h, h


def _theta(theta) -> np.ndarray:
    if isinstance(theta, dict):
        return np.array([float(theta[k]) for k in PARAM_NAMES])
    th = np.asarray(theta, dtype=float).ravel()
    if th.size != 6:
        raise ValueError(f"theta needs 6 values {PARAM_NAMES}, got {th.size}")
    return th


@compiled_only
def _swarm_forward(theta, u, out):
    n = theta.shape[0]
    m = u.shape[0]
    for p in range(n):
        k1, k2, dp, a, b, lam = theta[p, 0], theta[p, 1], theta[p, 2], theta[p, 3], theta[p, 4], theta[p, 5]
        h = 0.0
        for i in range(m):
            if i > 0:
                h = hysteresis_step(h, u[i] - u[i - 1], a, b, lam)
            ui = u[i]
            out[p, i] = ((k1 * ui + k2) * ui + dp) * ui - h


def swarm_forward(theta, u) -> np.ndarray:
    """Eq 17 for a whole swarm at once: ``theta`` (n, 6) → forces (n, len(u)), h = 0 at the first sample."""
    theta = np.ascontiguousarray(np.atleast_2d(theta), dtype=float)
    u = np.ascontiguousarray(u, dtype=float)
    out = np.empty((theta.shape[0], u.shape[0]))
    _swarm_forward(theta, u, out)
    return out


# --------------------------------------------------------------------------------------------- inverse model
@compiled_only
def _branch_force(u, s, h_prev, u_prev, k1, k2, dp, alpha, beta, lam):
    """Force and dY/du at voltage u reached from (u_prev, h_prev) by a linear move in direction s."""
    h = hysteresis_step(h_prev, u - u_prev, alpha, beta, lam)
    # dh/du at the end of the move: the operator itself, dh/du = α − βs h − λ|h|
    dh = alpha - beta * s * h - lam * abs(h)
    y = ((k1 * u + k2) * u + dp) * u - h
    dy = (3.0 * k1 * u + 2.0 * k2) * u + dp - dh
    return y, dy, h


@compiled_only
def inverse_step(y_d, h_prev, u_prev, k1, k2, dp, alpha, beta, lam, u_min, u_max):
    """The voltage u that makes Eq 17 produce force ``y_d`` at the next sample, and the state h it leaves.

    Within a sample step the voltage moves linearly from ``u_prev`` (the hysteresis state is ``h_prev``), so h
    depends on the sign of Δu. Both branches meet at u_prev with force Y₀ = P(u_prev) − h_prev, so
    y_d ≥ Y₀ selects the rising branch (s = +1, u ≥ u_prev) and y_d < Y₀ the falling one. On that branch
    k1u³ + k2u² + d_p u = y_d + ĥ(u) is solved with ĥ(u) from the same exact update as the forward model
    (:func:`hysteresis_step`) by a bracketed Newton iteration (bisection whenever Newton leaves the bracket),
    started from the cubic solved with ĥ frozen at h_prev. Exact (to 1e-12 N) when plant = model. If y_d is
    out of reach within [u_min, u_max] the voltage saturates at the limit. Returns (u, h).
    """
    if u_prev > u_max:
        u_prev = u_max
    if u_prev < u_min:
        u_prev = u_min
    y0 = ((k1 * u_prev + k2) * u_prev + dp) * u_prev - h_prev
    tol = 1e-12 * (1.0 + abs(y_d))
    if abs(y_d - y0) <= tol:
        return u_prev, h_prev
    if y_d > y0:
        s = 1.0
        lo, hi = u_prev, u_max  # f(lo) < 0
        yb, _, hb = _branch_force(u_max, s, h_prev, u_prev, k1, k2, dp, alpha, beta, lam)
        if yb <= y_d:
            return u_max, hb
    else:
        s = -1.0
        lo, hi = u_min, u_prev  # f(hi) > 0
        ya, _, ha = _branch_force(u_min, s, h_prev, u_prev, k1, k2, dp, alpha, beta, lam)
        if ya >= y_d:
            return u_min, ha
    # invariants: f(lo) < 0 < f(hi), f(u) = Y(u) − y_d
    # initial guess: one Newton step of the cubic with ĥ frozen at h_prev, from u_prev
    dp0 = (3.0 * k1 * u_prev + 2.0 * k2) * u_prev + dp
    u = u_prev + (y_d - y0) / dp0 if dp0 > 1e-12 else 0.5 * (lo + hi)
    h = h_prev
    for _ in range(100):
        if not (lo < u < hi):
            u = 0.5 * (lo + hi)
        y, dy, h = _branch_force(u, s, h_prev, u_prev, k1, k2, dp, alpha, beta, lam)
        f = y - y_d
        if abs(f) <= tol:
            break
        if f < 0.0:
            lo = u
        else:
            hi = u
        if hi - lo <= 1e-14 * (1.0 + abs(u)):
            break
        if dy > 0.0:
            u = u - f / dy
        else:
            u = 0.5 * (lo + hi)
    return u, h


def inverse_bouc_wen(y_d, theta, u_min: float, u_max: float, u0: float = 0.0, h0: float = 0.0):
    """Voltage sequence that makes Eq 17 (state h0 at voltage u0 before the first sample) produce ``y_d``.

    Returns (u, h) arrays; exact when the plant equals the model and y_d is reachable."""
    th = _theta(theta)
    y_d = np.asarray(y_d, dtype=float)
    u = np.empty_like(y_d)
    h = np.empty_like(y_d)
    up, hp = float(u0), float(h0)
    for i in range(y_d.size):
        up, hp = inverse_step(y_d[i], hp, up, *th, u_min, u_max)
        u[i], h[i] = up, hp
    return u, h


# ------------------------------------------------------------------------------ hysteretic oscillator (NS)
@compiled_only
def _osc_rhs(y, v, z, u, m, c, k, alpha, beta, lam):
    return v, (u - c * v - k * y - z) / m, hysteresis_rate(z, v, alpha, beta, lam)


@compiled_only
def _oscillator_rk4(u_half, dt, m, c, k, alpha, beta, lam, y0, v0, z0, out_y):
    """Classical RK4 with the input given at every half step: u_half[2i] at t_i, u_half[2i+1] at t_i + dt/2."""
    y, v, z = y0, v0, z0
    n = out_y.shape[0]
    out_y[0] = y
    for i in range(n - 1):
        ua, um, ub = u_half[2 * i], u_half[2 * i + 1], u_half[2 * i + 2]
        k1y, k1v, k1z = _osc_rhs(y, v, z, ua, m, c, k, alpha, beta, lam)
        k2y, k2v, k2z = _osc_rhs(y + 0.5 * dt * k1y, v + 0.5 * dt * k1v, z + 0.5 * dt * k1z, um, m, c, k, alpha, beta, lam)
        k3y, k3v, k3z = _osc_rhs(y + 0.5 * dt * k2y, v + 0.5 * dt * k2v, z + 0.5 * dt * k2z, um, m, c, k, alpha, beta, lam)
        k4y, k4v, k4z = _osc_rhs(y + dt * k3y, v + dt * k3v, z + dt * k3z, ub, m, c, k, alpha, beta, lam)
        y += dt / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y)
        v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        z += dt / 6.0 * (k1z + 2.0 * k2z + 2.0 * k3z + k4z)
        out_y[i + 1] = y
    return y, v, z


def _resample(u: np.ndarray, factor: int, mode: str, periodic: bool) -> np.ndarray:
    """The input at ``factor`` points per sample interval: 'zoh', 'linear', or band-limited 'fft'."""
    n = u.size
    if mode == "zoh":
        return np.repeat(u, factor)
    if mode == "linear":
        t = np.arange(n * factor) / factor
        up = np.append(u, u[0] if periodic else u[-1])
        return np.interp(t, np.arange(n + 1), up)
    if mode == "fft":
        from scipy.signal import resample

        if periodic:
            return resample(u, n * factor)
        # non-periodic: mirror-extend to make it periodic without a jump, then keep the first half
        ext = np.concatenate([u, u[::-1]])
        return resample(ext, 2 * n * factor)[: n * factor]
    raise ValueError(f"unknown input interpolation {mode!r}: use 'zoh', 'linear' or 'fft'")


def hysteretic_oscillator(
    u,
    fs_hz: float,
    *,
    mass_kg: float,
    damping_n_s_per_m: float,
    stiffness_n_per_m: float,
    alpha: float,
    beta: float,
    lam: float,
    upsample: int = 20,
    interpolation: str = "fft",
    periods: int = 1,
    state0: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> np.ndarray:
    """m ÿ + c ẏ + k y + z = u with ż = α ẏ − β|ẏ|z − λẏ|z| (this module's operator, driven by ẏ).

    The oscillator of the Noël–Schoukens hysteretic benchmark (Noël & Schoukens 2016, doi:10.4121/12967592):
    there ż = αẏ − β(γ|ẏ||z|^{ν−1}z + δẏ|z|^ν), which for ν = 1 is this operator with β → βγ, λ → βδ.
    RK4 at ``upsample`` × ``fs_hz``, the input reconstructed between samples by ``interpolation``.
    ``periods`` > 1 repeats a periodic input and returns the last period (steady state). Returns y at the
    input samples.
    """
    u = np.asarray(u, dtype=float).ravel()
    n = u.size
    periodic = periods > 1
    fine = _resample(u, 2 * upsample, interpolation, periodic)  # half-step grid
    if periodic:
        fine = np.tile(fine, periods)
    fine = np.append(fine, fine[0] if periodic else fine[-1])
    dt = 1.0 / (fs_hz * upsample)
    n_fine = (fine.size - 1) // 2 + 1
    out = np.empty(n_fine)
    _oscillator_rk4(
        np.ascontiguousarray(fine), dt, mass_kg, damping_n_s_per_m, stiffness_n_per_m, alpha, beta, lam,
        float(state0[0]), float(state0[1]), float(state0[2]), out,
    )
    y = out[::upsample]
    return y[-n - 1 : -1] if periodic else y[:n]
