"""The clamped stack's delivered force solved against the nonlinear Hertz loop (physics/preload_loop.py)."""

import numpy as np
import pytest
from scipy.optimize import brentq

from swashplate.physics import preload_loop as pl
from swashplate.physics.ball_screw import catalogue_nut_stiffness, double_nut_stiffness, hertz_constant

K, C = 420e6, 11300.0
HERTZ = hertz_constant(K, C)
K_P = 100e6  # Table 1's stack


def _reference(y, f0, g):
    """brentq on the force balance as written: (y - F)/k_p - g - d(F), with d from the contact law directly."""
    d0 = (f0 / HERTZ) ** (2 / 3)

    def r(f):
        return (y - f) / K_P - g - 2.0 * (((f0 + f) / HERTZ) ** (2 / 3) - d0)

    return 0.0 if r(0.0) <= 0 else brentq(r, 0.0, y, xtol=1e-12, rtol=1e-14)


@pytest.mark.parametrize("f0", [1.0, 113.0, 565.0, 2000.0])
@pytest.mark.parametrize("y", [0.5, 50.0, 900.0, 1744.0, 3800.0])
@pytest.mark.parametrize("g", [0.0, 5e-6, 15e-6])
def test_delivered_force_matches_a_brentq_reference(f0, y, g):
    assert pl.delivered_force(y, K_P, f0, HERTZ, g) == pytest.approx(_reference(y, f0, g), rel=1e-10, abs=1e-9)


def test_loop_stiffness_is_the_two_contacts_in_series():
    for f in (0.0, 300.0, 2000.0):
        # each half 1.5 c delta^0.5 = k_N / 2 at its load; two in series: k_N / 4
        assert pl.loop_stiffness(f, 565.0, HERTZ) == pytest.approx(catalogue_nut_stiffness(K, C, 565.0 + f) / 4, rel=1e-12)
        assert pl.loop_stiffness(f, 565.0, HERTZ) == pytest.approx(double_nut_stiffness(0.0, 565.0 + f, HERTZ) / 4,
                                                                   rel=1e-12)
        # and it is the derivative of the loop's deflection
        h = 1e-3
        slope = (pl.loop_deflection(f + h, 565.0, HERTZ) - pl.loop_deflection(max(f - h, 0.0), 565.0, HERTZ)) / (
            h + min(f, h))
        assert 1.0 / slope == pytest.approx(pl.loop_stiffness(f, 565.0, HERTZ), rel=1e-5)


@pytest.mark.parametrize("f0", [1.0, 565.0])
def test_small_forces_reduce_to_the_linear_share(f0):
    share = pl.linear_share(K_P, f0, HERTZ)
    k_loop = catalogue_nut_stiffness(K, C, f0) / 4
    assert share == pytest.approx(k_loop / (k_loop + K_P), rel=1e-12)
    y = 1e-6 * f0  # d(F) is linear to O(F / F_0)
    assert pl.delivered_force(y, K_P, f0, HERTZ, 0.0) / y == pytest.approx(share, rel=1e-5)


def test_the_linear_share_underestimates_at_a_small_base_preload():
    # 0.074 at 1 N base preload; the stiffening loop delivers far more of a large stack force
    share = pl.linear_share(K_P, 1.0, HERTZ)
    assert share == pytest.approx(0.0746, abs=5e-4)
    y = 1744.0
    assert pl.delivered_force(y, K_P, 1.0, HERTZ, 0.0) > 3.0 * share * y
    # above the linear share at any force (d concave): F(y) > share y
    for f0 in (1.0, 113.0, 565.0):
        s = pl.linear_share(K_P, f0, HERTZ)
        for yy in (100.0, 1000.0, 3000.0):
            assert pl.delivered_force(yy, K_P, f0, HERTZ, 0.0) > s * yy


def test_delivered_force_is_monotone_and_inverts_exactly():
    ys = np.linspace(0.0, 3800.0, 381)
    for g in (0.0, 15e-6):
        f = np.array([pl.delivered_force(y, K_P, 565.0, HERTZ, g) for y in ys])
        assert np.all(np.diff(f) >= 0) and np.all(np.diff(f[f > 0]) > 0)
        assert np.all(f <= np.maximum(ys - K_P * g, 0.0) + 1e-9)  # never more than the stack's own force
        for fi in f[f > 0][::20]:
            assert pl.delivered_force(pl.stack_force_for(fi, K_P, 565.0, HERTZ, g), K_P, 565.0, HERTZ, g) == (
                pytest.approx(fi, rel=1e-12))


def test_clearance_delivers_nothing_until_the_stroke_closes_it():
    g = 15e-6
    closing = K_P * g  # the free stroke y / k_p equals the clearance at y = 1500 N
    assert closing == pytest.approx(1500.0)
    for y in (0.0, 100.0, 1499.0, closing):
        assert pl.delivered_force(y, K_P, 565.0, HERTZ, g) == 0.0
    assert pl.delivered_force(closing + 10.0, K_P, 565.0, HERTZ, g) > 0.0
    # past it the clearance only shifts the stack force: F(y; g) = F(y - k_p g; 0)
    for y in (1600.0, 3000.0):
        assert pl.delivered_force(y, K_P, 565.0, HERTZ, g) == pytest.approx(
            pl.delivered_force(y - closing, K_P, 565.0, HERTZ, 0.0), rel=1e-12)
    # the inverse at F = 0 is the stack just touching its seat
    assert pl.stack_force_for(0.0, K_P, 565.0, HERTZ, g) == pytest.approx(closing)
