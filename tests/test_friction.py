"""LuGre (Eqs 14-16): steady Stribeck curve and the bristle bound, with a tight implicit reference."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from swashplate.physics.friction import lugre_force, lugre_state_rate, lugre_steady_force, stribeck

S0, S1, S2, FC, FS, VS = 1e7, 3000.0, 20.0, 40.0, 60.0, 0.002


def _simulate_constant_speed(v, t_end=0.05):
    sol = solve_ivp(
        lambda t, z: [lugre_state_rate(v, z[0], S0, FC, FS, VS)],
        (0, t_end),
        [0.0],
        method="Radau",
        rtol=1e-10,
        atol=1e-14,
    )
    z = sol.y[0, -1]
    dz = lugre_state_rate(v, z, S0, FC, FS, VS)
    return lugre_force(v, z, dz, S0, S1, S2), sol.y[0]


@pytest.mark.parametrize("v", [-0.5, -0.01, -0.002, -1e-4, 1e-4, 0.001, 0.002, 0.005, 0.05, 0.8])
def test_steady_sliding_force_is_stribeck_curve(v):
    f, _ = _simulate_constant_speed(v, t_end=max(0.05, 50 * FS / S0 / abs(v)))
    assert f == pytest.approx(float(lugre_steady_force(v, FC, FS, VS, S2)), rel=1e-6)


def test_stribeck_limits():
    assert stribeck(0.0, FC, FS, VS) == pytest.approx(FS)
    assert stribeck(1.0, FC, FS, VS) == pytest.approx(FC)
    assert stribeck(VS, FC, FS, VS) == pytest.approx(FC + (FS - FC) / np.e)


def test_bristle_deflection_bounded_by_fs_over_sigma0():
    rng = np.random.default_rng(1)
    # a random velocity history: sines of random frequencies, stick and slip phases
    freqs = rng.uniform(1, 50, 5)
    amps = rng.uniform(0.001, 0.05, 5)

    def v_of(t):
        return float(np.sum(amps * np.sin(2 * np.pi * freqs * t)))

    sol = solve_ivp(
        lambda t, z: [lugre_state_rate(v_of(t), z[0], S0, FC, FS, VS)],
        (0, 1.0),
        [0.0],
        method="Radau",
        rtol=1e-8,
        atol=1e-14,
        max_step=1e-3,
    )
    assert np.max(np.abs(sol.y[0])) <= FS / S0 * (1 + 1e-6)
    assert np.max(np.abs(sol.y[0])) > 0.5 * FC / S0  # it did slide


def test_gaussian_is_math_exp_to_the_last_bit_on_both_sides_of_the_underflow():
    """gaussian(r) skips libm's underflow path where exp(-r^2) is 0.0 anyway: the same numbers everywhere."""
    import math

    from swashplate.physics.friction import EXP_ZERO_BEYOND, gaussian

    rs = np.concatenate([np.linspace(-40.0, 40.0, 20001), [math.sqrt(EXP_ZERO_BEYOND) * (1 + d) for d in (-1e-9, 0.0, 1e-9)],
                         [27.2, 27.3, 27.29, 1e3, 1e200, 0.0, -0.0]])
    for r in map(float, rs):  # Python floats: r * r = inf for 1e200 without numpy's overflow warning
        assert gaussian(r) == math.exp(-r * r), r
    assert math.exp(-EXP_ZERO_BEYOND) == 0.0 and math.exp(-744.0) > 0.0
    assert math.isnan(gaussian(float("nan")))  # a diverging state still shows as NaN
