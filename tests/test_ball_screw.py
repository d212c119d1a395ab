"""Stiffness chain (Eqs 6-8) and the preloaded double nut against hand calculations."""

import math

import numpy as np
import pytest

from swashplate.physics import ball_screw as bs


def test_torsional_and_axial_stiffness_closed_form():
    # d = 20 mm, B = 0.1 m, G = 79.3 GPa: K_theta = G pi d^4 / (32 B)
    k_theta = bs.torsional_stiffness(79.3e9, 0.020, 0.10)
    assert k_theta == pytest.approx(79.3e9 * math.pi * 0.02**4 / 3.2, rel=1e-12)
    assert k_theta == pytest.approx(12456.6, rel=1e-4)
    k_s = bs.axial_shaft_stiffness(206e9, 0.017324, 0.10)
    assert k_s == pytest.approx(math.pi * 0.017324**2 * 206e9 / 0.4, rel=1e-12)
    assert k_s == pytest.approx(4.856e8, rel=1e-3)
    # stiffness falls as 1/B: the nut farther from the fixed bearing is softer
    assert bs.axial_shaft_stiffness(206e9, 0.017324, 0.2) == pytest.approx(k_s / 2, rel=1e-12)


def test_series_chain_matches_eq6():
    k1 = 0.010 / (2 * math.pi)
    k_theta, k_s, k_n = 12456.6, 4.856e8, 3.36e8
    k_t = bs.series_stiffness(k1, k_theta, k_s, k_n)
    assert 1 / k_t == pytest.approx(k1**2 / k_theta + 1 / k_s + 1 / k_n, rel=1e-12)
    assert k_t < min(k_s, k_n, k_theta / k1**2)


def test_catalogue_law_and_hertz_constant_agree_at_zero_load():
    K, C = 420e6, 11300.0
    c = bs.hertz_constant(K, C)
    for pre in (100.0, 565.0, 1130.0, 3000.0):
        k0 = bs.double_nut_stiffness(0.0, pre, c)
        assert k0 == pytest.approx(bs.catalogue_nut_stiffness(K, C, pre), rel=1e-10)
    # at preload 0.1 C the catalogue law gives 0.8 K
    assert bs.catalogue_nut_stiffness(K, C, 0.1 * C) == pytest.approx(0.8 * K, rel=1e-12)


def test_double_nut_unloads_at_two_to_the_three_halves_preload():
    c = bs.hertz_constant(420e6, 11300.0)
    pre = 565.0
    d0 = (pre / c) ** (2 / 3)
    # at s = delta0 the second half carries exactly zero load and the first 2^1.5 F_pre
    assert bs.double_nut_force(d0, pre, c) == pytest.approx(2**1.5 * pre, rel=1e-10)
    assert bs.disengagement_load(pre) == pytest.approx(2.828427 * pre, rel=1e-6)
    # beyond it only one half is loaded: the stiffness is one half's 1.5 c sqrt(delta0 + s)
    s = 1.5 * d0
    assert bs.double_nut_stiffness(s, pre, c) == pytest.approx(1.5 * c * math.sqrt(d0 + s), rel=1e-12)
    # at the disengagement point only the loaded half contributes: k(d0) = 1.5 c sqrt(2 d0) = k(0) / sqrt(2)
    assert bs.double_nut_stiffness(d0, pre, c) == pytest.approx(bs.double_nut_stiffness(0, pre, c) / math.sqrt(2), rel=1e-9)


def test_double_nut_force_is_odd_and_monotone():
    c = bs.hertz_constant(420e6, 11300.0)
    s = np.linspace(-3e-5, 3e-5, 401)
    f = np.array([bs.double_nut_force(x, 565.0, c) for x in s])
    assert np.all(np.diff(f) > 0)
    np.testing.assert_allclose(f, -f[::-1], rtol=1e-12, atol=1e-9)


def test_more_preload_is_stiffer():
    c = bs.hertz_constant(420e6, 11300.0)
    assert bs.double_nut_stiffness(0, 2000.0, c) > bs.double_nut_stiffness(0, 565.0, c)
    assert bs.double_nut_stiffness(0, 2000.0, c) / bs.double_nut_stiffness(0, 565.0, c) == pytest.approx(
        (2000 / 565) ** (1 / 3), rel=1e-10
    )


@pytest.mark.parametrize("u", [-4e-5, -1e-6, 1e-9, 3e-6, 2e-5, 8e-5])
def test_chain_force_solves_series_equation(u):
    c = bs.hertz_constant(420e6, 11300.0)
    k_lin = 4.0e8
    f, s, k_t = bs.chain_force(u, k_lin, 565.0, c)
    # linear spring and nut carry the same force
    assert f == pytest.approx(k_lin * (u - s), rel=1e-9)
    assert f == pytest.approx(bs.double_nut_force(s, 565.0, c), rel=1e-9, abs=1e-9)
    # tangent stiffness of the series pair
    k_n = bs.double_nut_stiffness(s, 565.0, c)
    assert k_t == pytest.approx(k_lin * k_n / (k_lin + k_n), rel=1e-12)
    # and a finite-difference check of dF/du
    h = 1e-10
    fd = (bs.chain_force(u + h, k_lin, 565.0, c)[0] - bs.chain_force(u - h, k_lin, 565.0, c)[0]) / (2 * h)
    assert fd == pytest.approx(k_t, rel=1e-4)


@pytest.mark.parametrize("preload", [0.0, 50.0, 565.0, 5000.0])
def test_chain_force_is_the_series_law_root_over_a_sweep_of_deflections_and_preloads(preload):
    """The Newton iteration lands on the root of K (u - s) = F_nut(s) that a bracketing solver finds, through both
    nut halves loaded and one unloaded, and without preload."""
    from scipy.optimize import brentq

    c = bs.hertz_constant(420e6, 11300.0)
    k_lin = 4.0e8
    for u in np.concatenate([-np.geomspace(1e-9, 1e-4, 40), np.geomspace(1e-9, 1e-4, 40)]):
        f, s, _ = bs.chain_force(u, k_lin, preload, c)
        root = brentq(lambda x, u=u: k_lin * (u - x) - bs.double_nut_force(x, preload, c), min(0.0, u), max(0.0, u),
                      xtol=1e-22, rtol=1e-15)
        assert s == pytest.approx(root, rel=1e-9, abs=2e-15), u
        assert f == pytest.approx(k_lin * (u - root), rel=1e-6, abs=1e-6), u
