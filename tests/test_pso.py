"""The PSO optimiser (Eqs 18-21): schedules, bounds, determinism, and it solves easy problems."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swashplate.errors import ConfigError
from swashplate.identify import pso


def sphere(x):
    return np.sum((x - 0.3) ** 2, axis=1)


def test_schedule_improved_eqs_20_21():
    s = pso.PsoSettings.paper(variant="improved", n_iterations=100)
    w, c1, c2 = pso.schedule(s, 50)
    assert w == pytest.approx(0.9 - 0.5 * math.tanh(3 * 0.5))
    assert c1 == pytest.approx(2.5 - 2.0 * 0.5) and c2 == pytest.approx(0.5 + 2.0 * 0.5)
    w_end, c1_end, c2_end = pso.schedule(s, 100)
    assert w_end == pytest.approx(0.4, abs=0.003) and c1_end == pytest.approx(0.5) and c2_end == pytest.approx(2.5)
    assert pso.schedule(pso.PsoSettings.paper(variant="standard"), 7) == (0.7298, 1.49618, 1.49618)


@pytest.mark.parametrize("variant", pso.VARIANTS)
def test_sphere_and_bounds(variant):
    lo, hi = -np.ones(4), np.ones(4)
    seen = []

    def cost(x):
        seen.append(x.copy())
        return sphere(x)

    s = pso.PsoSettings.paper(variant=variant, n_particles=20, n_iterations=150)
    r = pso.minimize(cost, lo, hi, s, seed=3)
    assert r.fitness < 1e-8
    np.testing.assert_allclose(r.x, 0.3, atol=1e-4)
    allx = np.concatenate(seen)
    assert np.all(allx >= lo) and np.all(allx <= hi)
    assert r.evaluations == 20 * 151 and r.history.size == 151
    assert np.all(np.diff(r.history) <= 0)  # best-so-far never worsens


def test_optimum_on_the_bound_and_nonfinite_costs():
    def cost(x):
        f = np.sum((x - 2.0) ** 2, axis=1)  # optimum outside the box: best is the corner (1, 1)
        f[x[:, 0] < -0.5] = np.nan  # a region where the model blows up
        return f

    r = pso.minimize(cost, [-1, -1], [1, 1], pso.PsoSettings.paper(n_particles=15, n_iterations=60), seed=0)
    np.testing.assert_allclose(r.x, [1, 1])
    assert np.isfinite(r.fitness)


def test_seed_determinism():
    s = pso.PsoSettings.paper(n_particles=10, n_iterations=30)
    a = pso.minimize(sphere, -np.ones(3), np.ones(3), s, seed=5)
    b = pso.minimize(sphere, -np.ones(3), np.ones(3), s, seed=5)
    c = pso.minimize(sphere, -np.ones(3), np.ones(3), s, seed=6)
    np.testing.assert_array_equal(a.history, b.history)
    assert not np.array_equal(a.history, c.history)


def test_bad_inputs():
    with pytest.raises(ConfigError):
        pso.PsoSettings.paper(variant="fancy")
    with pytest.raises(ConfigError):
        pso.minimize(sphere, [0, 0], [1, -1])
