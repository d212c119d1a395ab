"""Identification of Eq 17: fitness definitions, the certified reference fit, PSO vs the reference, and the
recovery of known parameters from simulated data (noise-free and noisy)."""

from __future__ import annotations

import numpy as np
import pytest

from swashplate.experiments.piezo import identify, measurement_from_columns, simulate_experiment
from swashplate.identify.bouc_wen_fit import BoucWenProblem, fitness_definition, swarm_cost
from swashplate.identify.reference_fit import profile_sse, reference_fit
from swashplate.params import load_parameters
from swashplate.physics import piezo as pz

THETA = np.array([pz.TABLE2[k] for k in pz.PARAM_NAMES])


@pytest.fixture(scope="module")
def params():
    return load_parameters(None)


@pytest.fixture(scope="module")
def clean(params):
    return simulate_experiment(params, noise_n=0.0)


@pytest.fixture(scope="module")
def noisy(params):
    return simulate_experiment(params, noise_n=2.0, seed=1)


def test_fitness_measures_by_hand(clean):
    u, y = clean["voltage_v"], clean["force_n"]
    th = THETA * np.array([1, 1, 1.01, 1, 1, 1])
    e = y - pz.bouc_wen_force(u, th)[0]
    rng = y.max() - y.min()
    want = {
        "nrmse_range": np.sqrt(np.mean(e**2)) / rng,
        "nrmse_std": np.sqrt(np.mean(e**2)) / np.std(y),
        "rmse": np.sqrt(np.mean(e**2)),
        "nmae_range": np.mean(np.abs(e)) / rng,
    }
    for m, v in want.items():
        for par in (False, True):
            assert swarm_cost(th[None], u, y, m, parallel=par)[0] == pytest.approx(v, rel=1e-12)
        assert "fitness" in fitness_definition(m)
    assert swarm_cost(THETA[None], u, y)[0] == pytest.approx(0.0, abs=1e-12)


def test_alpha_linearity(clean):
    """h/α obeys an α-free ODE (the basis of the reference fit)."""
    u = clean["voltage_v"]
    np.testing.assert_allclose(pz.hysteresis(u, 6.0, 0.1, 0.05), 6.0 * pz.hysteresis(u, 1.0, 0.1, 0.05), rtol=1e-12)


def test_reference_recovers_noise_free(params, clean):
    ps = params.pso
    ref = reference_fit(clean["voltage_v"], clean["force_n"], (ps.lower_bounds[4], ps.upper_bounds[4]),
                        (ps.lower_bounds[5], ps.upper_bounds[5]), grid=41)
    np.testing.assert_allclose(ref.theta, THETA, rtol=1e-4)
    assert ref.fitness < 1e-7 and ref.certified


def test_reference_recovers_noisy_and_is_a_lower_bound(params, noisy):
    ps = params.pso
    u, y = noisy["voltage_v"], noisy["force_n"]
    ref = reference_fit(u, y, (ps.lower_bounds[4], ps.upper_bounds[4]), (ps.lower_bounds[5], ps.upper_bounds[5]), grid=41)
    np.testing.assert_allclose(ref.theta[2:], THETA[2:], rtol=0.08)  # dp, alpha, beta, lambda within 8 %
    prob = BoucWenProblem(u, y)
    assert ref.fitness <= prob.fitness(THETA)  # the truth is one feasible point
    assert ref.rmse_n == pytest.approx(2.0, rel=0.06)  # residual = the noise
    # random points in the box never beat it
    rng = np.random.default_rng(0)
    lo, hi = np.array(ps.lower_bounds), np.array(ps.upper_bounds)
    cand = THETA * rng.uniform(0.95, 1.05, (300, 6))
    cand = np.clip(cand, lo, hi)
    assert np.min(prob.cost(cand)) >= ref.fitness
    # the profile at the refined (beta, lambda) is a local minimum
    b, lam = ref.theta[4], ref.theta[5]
    s0 = profile_sse(u, y, b, lam)
    for db, dl in ((1e-3, 0), (-1e-3, 0), (0, 1e-3), (0, -1e-3)):
        assert profile_sse(u, y, b + db, lam + dl) >= s0 * (1 - 1e-9)


@pytest.mark.parametrize("algorithm", ["improved", "standard"])
def test_pso_never_beats_reference_and_gets_close(params, noisy, algorithm):
    meas = measurement_from_columns(noisy)
    narrow = params.replaced(**{
        "pso.lower_bounds": [0.0, 0.0, 6.0, 4.0, 0.05, 0.0],
        "pso.upper_bounds": [3e-4, 0.1, 11.0, 9.0, 0.3, 0.2],
    })
    res = identify(meas, narrow, algorithm, seed=0, n_particles=30, n_iterations=200)
    assert res["gap_to_reference"] >= -1e-12
    assert res["fitness"] >= res["reference_fit"]["fitness"]
    assert res["fitness"] < 3 * res["reference_fit"]["fitness"]
    assert res["params"]["dp"] == pytest.approx(THETA[2], rel=0.1)
    for k in ("algorithm", "params", "fitness", "fitness_definition", "rmse_n", "iterations", "evaluations", "seed", "reference_fit"):
        assert k in res


@pytest.mark.slow
def test_pso_recovers_noise_free(params, clean):
    """With a box around the truth and a larger budget the improved PSO recovers the parameters."""
    meas = measurement_from_columns(clean)
    narrow = params.replaced(**{
        "pso.lower_bounds": [5e-5, 0.02, 6.0, 4.0, 0.05, 0.0],
        "pso.upper_bounds": [1.5e-4, 0.06, 11.0, 9.0, 0.3, 0.2],
    })
    best = min((identify(meas, narrow, "improved", seed=s, n_particles=40, n_iterations=600) for s in range(2)),
               key=lambda r: r["fitness"])
    assert best["fitness"] < 2e-4
    got = np.array([best["params"][k] for k in pz.PARAM_NAMES])
    np.testing.assert_allclose(got[2:], THETA[2:], rtol=0.1)
