"""Closed-form checks of the asymmetric Bouc–Wen model (Eq 17) and its hysteresis operator."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from swashplate.physics import piezo as pz

T2 = pz.TABLE2
A, B, L = T2["alpha"], T2["beta"], T2["lambda"]
THETA = np.array([T2[k] for k in pz.PARAM_NAMES])


def test_bound_table2():
    """|h| <= alpha/(beta+lambda) along any input, for the Table 2 values (model-spec §2.1)."""
    rng = np.random.default_rng(0)
    u = np.cumsum(rng.normal(0, 5, 20000))  # random walk: long monotone runs and many reversals
    u = np.concatenate([np.linspace(0, 500, 200), u])
    h = pz.hysteresis(u, A, B, L)
    bound = pz.saturation_bound(A, B, L)
    assert np.max(np.abs(h)) <= bound * (1 + 1e-12)
    assert np.max(np.abs(h)) > 0.999 * bound  # and it gets there on the long ramp


def test_monotone_branch_exact_exponential():
    """On a rising branch from h = 0: h(u) = h_inf (1 - exp(-(beta+lambda) Δu)); falling from h_inf:
    g = -h obeys dg/dΔ = α - (β-λ)g until g = 0 then α - (β+λ)g (closed forms)."""
    u = np.linspace(0.0, 40.0, 401)
    h = pz.hysteresis(u, A, B, L)
    hinf = A / (B + L)
    np.testing.assert_allclose(h, hinf * (1 - np.exp(-(B + L) * u)), rtol=1e-12, atol=1e-12)
    # one single big step gives the same end value: exact for piecewise-linear input
    assert pz.hysteresis_step(0.0, 40.0, A, B, L) == pytest.approx(h[-1], rel=1e-13)
    # falling branch from h0 > 0: first the c2 = beta - lambda piece
    h0 = hinf * 0.9
    c2, c1 = B - L, B + L
    d_cross = np.log(1 + c2 * h0 / A) / c2
    d = np.linspace(0, 30, 301)
    g = pz.hysteresis(-d, A, B, L, h0=h0) * -1.0  # g = s h, s = -1
    expect = np.where(
        d <= d_cross,
        -h0 * np.exp(-c2 * d) + A / c2 * (1 - np.exp(-c2 * d)),
        A / c1 * (1 - np.exp(-c1 * (d - d_cross))),
    )
    np.testing.assert_allclose(g, expect, rtol=1e-11, atol=1e-11)


def test_against_ode_solver():
    """The exact update agrees with a tight-tolerance ODE solution of dh/du for a reversal path."""
    path = [0.0, 50.0, 10.0, 35.0, -15.0]
    u = np.concatenate([np.linspace(a, b, 50)[:-1] for a, b in zip(path[:-1], path[1:], strict=True)] + [[path[-1]]])
    h = pz.hysteresis(u, A, B, L)
    h_ode = [0.0]
    for a, b in zip(path[:-1], path[1:], strict=True):
        s = np.sign(b - a)
        sol = solve_ivp(lambda x, y, s=s: [A - B * s * y[0] - L * abs(y[0])], (a, b), [h_ode[-1]], rtol=1e-12, atol=1e-12)
        h_ode.append(sol.y[0, -1])
    idx = [0, 49, 98, 147, 196]
    np.testing.assert_allclose(h[idx], h_ode, rtol=1e-8, atol=1e-8)


@pytest.mark.parametrize("freq", [0.1, 10.0])
def test_rate_independence(freq):
    """The loop in the (u, y) plane is the same at 0.1, 1 and 10 Hz (same samples per period)."""
    n = 2000
    t1 = np.arange(3 * n) / n  # 1 Hz
    u1 = 30 + 30 * np.sin(2 * np.pi * t1)
    y1, _ = pz.bouc_wen_force(u1, THETA)
    tf = t1 / freq
    uf = 30 + 30 * np.sin(2 * np.pi * freq * tf)
    yf, _ = pz.bouc_wen_force(uf, THETA)
    np.testing.assert_allclose(yf, y1, rtol=0, atol=1e-9)
    # the hysteresis operator as a time ODE (RK45 in t) gives the same loop at any frequency
    sol = solve_ivp(
        lambda t, h: [pz.hysteresis_rate(h[0], 60 * np.pi * freq * np.cos(2 * np.pi * freq * t), A, B, L)],
        (0, 3 / freq), [0.0], t_eval=tf[::100], rtol=1e-10, atol=1e-10, max_step=0.01 / freq,
    )
    np.testing.assert_allclose(sol.y[0], pz.hysteresis(u1, A, B, L)[::100], atol=2e-3)


def test_convergence_smooth_input():
    """Smooth input sampled and linearly interpolated: max error over the path converges as O(dt^2).

    The exact update has no error between reversals; inside a sample interval containing a turning point
    the interpolated input misses the overshoot (O(dt^2) in u), which is the whole error."""

    def path(n):
        t = np.linspace(0, 2.3, n + 1)
        u = 30 + 30 * np.sin(2 * np.pi * t) + 5 * np.sin(6 * np.pi * t)
        return pz.hysteresis(u, A, B, L)

    n_ref = 250 * 2**12
    ref = path(n_ref)
    ns = np.array([250 * 2**j for j in range(7)])
    errs = np.array([np.max(np.abs(path(n) - ref[:: n_ref // n])) for n in ns])
    slope = np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert slope < -1.9, (slope, errs)  # second order
    assert np.all(np.diff(errs) < 0)
    assert errs[2] < 1e-2  # ~435 samples per period (1 kHz over 2.3 s): below 10 mN on a 600 N loop


def test_swarm_forward_matches_single():
    u = 30 + 30 * np.sin(2 * np.pi * np.arange(500) / 250)
    rng = np.random.default_rng(1)
    thetas = THETA * rng.uniform(0.7, 1.3, (7, 6))
    Y = pz.swarm_forward(thetas, u)
    for i in range(7):
        np.testing.assert_allclose(Y[i], pz.bouc_wen_force(u, thetas[i])[0], rtol=1e-14, atol=1e-12)


def test_inverse_exact_when_plant_equals_model():
    t = np.arange(4000) / 10000.0
    yd = 300 + 200 * np.sin(2 * np.pi * 10 * t) + 30 * np.sign(np.sin(2 * np.pi * 37 * t))
    u, h = pz.inverse_bouc_wen(yd, THETA, -20.0, 120.0)
    # the forward model driven by the inverse's voltage from the same initial state (u = 0, h = 0)
    y, _ = pz.bouc_wen_force(np.concatenate([[0.0], u]), THETA)
    np.testing.assert_allclose(y[1:], yd, atol=1e-8)
    assert np.all(u <= 120) and np.all(u >= -20)


def test_inverse_saturates():
    u, _ = pz.inverse_bouc_wen(np.array([1e5, -1e5]), THETA, -20.0, 120.0)
    assert u[0] == 120.0 and u[1] == -20.0


def test_table2_matches_paper_toml():
    from swashplate.params import load_parameters
    from swashplate.params.piezo import bouc_wen_theta

    np.testing.assert_array_equal(bouc_wen_theta(load_parameters(None).piezo), THETA)
