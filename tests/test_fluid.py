"""Closed-form checks of the fluid kernels."""

import math

import pytest

from swashplate.physics.fluid import (
    cavitation_factor,
    effective_bulk_modulus,
    laminar_annulus_conductance,
    orifice_flow,
    slipper_conductance,
    smooth_valve_flow,
    softplus,
)


def test_softplus_is_a_smooth_ramp():
    assert softplus(0.0, 1e-3) == pytest.approx(1e-3 * math.log(2))
    assert softplus(1.0, 1e-3) == pytest.approx(1.0, rel=1e-12)
    assert softplus(-1.0, 1e-3) < 1e-300 + 1e-400 or softplus(-1.0, 1e-3) < 1e-100
    assert softplus(1e6, 1e-3) == pytest.approx(1e6)  # no overflow


def test_bulk_modulus_without_air_is_the_liquid_one():
    assert effective_bulk_modulus(35e6, 1.6e9, 0.0, 1e5, 1.4, 2e3) == 1.6e9


def test_bulk_modulus_with_air_closed_form():
    k_l, x0, p0, n = 1.6e9, 0.001, 1e5, 1.0
    # at the reference pressure: K = 1/((1-x0)/K_l + x0/p0) (isothermal), the floor is far below
    expect = 1.0 / ((1 - x0) / k_l + x0 / p0)
    assert effective_bulk_modulus(p0, k_l, x0, p0, n, 1.0) == pytest.approx(expect, rel=1e-6)
    # at high pressure the air is compressed away: K -> K_l
    assert effective_bulk_modulus(35e6, k_l, x0, p0, 1.4, 2e3) == pytest.approx(k_l, rel=0.02)
    # monotone in pressure
    ks = [effective_bulk_modulus(p, k_l, x0, p0, 1.4, 2e3) for p in (1e4, 1e5, 1e6, 1e7)]
    assert all(a < b for a, b in zip(ks, ks[1:], strict=False))


def test_orifice_flow_matches_square_root_law_and_is_linear_near_zero():
    cda, rho, dpt = 0.62 * 1e-4, 870.0, 2e4
    for dp in (1e6, 35e6):
        exact = cda * math.sqrt(2 * dp / rho)
        assert orifice_flow(dp, cda, rho, dpt) == pytest.approx(exact, rel=(dpt / dp) ** 2)
        assert orifice_flow(-dp, cda, rho, dpt) == pytest.approx(-exact, rel=(dpt / dp) ** 2)
    g0 = cda * math.sqrt(2 / rho) / math.sqrt(dpt)
    assert orifice_flow(1.0, cda, rho, dpt) == pytest.approx(g0, rel=1e-6)


def test_laminar_gaps_closed_form():
    d, h, L, mu = 0.0222, 12e-6, 0.03, 0.03
    assert laminar_annulus_conductance(d, h, L, mu, 0.0) == pytest.approx(math.pi * d * h**3 / (12 * mu * L))
    assert laminar_annulus_conductance(d, h, L, mu, 1.0) == pytest.approx(2.5 * math.pi * d * h**3 / (12 * mu * L))
    assert slipper_conductance(1e-5, 0.006, 0.016, mu) == pytest.approx(math.pi * 1e-15 / (6 * mu * math.log(16 / 6)))


def test_valves_and_cavitation_clamp():
    assert smooth_valve_flow(41e6, 42e6, 2e-9, 1e4) < 1e-12
    assert smooth_valve_flow(43e6, 42e6, 2e-9, 1e4) == pytest.approx(2e-9 * (1e6 - 0.5e4), rel=1e-9)  # w/2 behind
    assert cavitation_factor(-1e5, 1e-3, 2e3) == 1.0  # filling is never blocked
    assert cavitation_factor(35e6, -1e-3, 2e3) == pytest.approx(1.0, abs=1e-4)
    assert cavitation_factor(-1e4, -1e-3, 2e3) < 0.01  # emptying stops near zero absolute pressure


def test_closed_check_and_relief_valves_pass_exactly_zero_flow():
    """A closed valve passes nothing: the default check valve at Δp = 0 and reverse-biased, the relief valve at its
    cracking pressure (a softplus law would pass litres per minute through each)."""
    from swashplate.params import default_parameters

    ci = default_parameters().circuit
    w = ci.valve_smoothing_pa
    for dp in (0.0, -1.0, -1e5, -30e6):  # check valve (cracking 0): closed at zero and reverse bias
        assert smooth_valve_flow(dp, 0.0, ci.check_valve_gain_m3_s_per_pa, w) == 0.0
    relief = ci.relief_pressure_pa - ci.charge_pressure_pa
    assert smooth_valve_flow(relief, relief, ci.relief_gain_m3_s_per_pa, w) == 0.0
    assert smooth_valve_flow(relief - 1.0, relief, ci.relief_gain_m3_s_per_pa, w) == 0.0
    # smooth opening over the stated band w: quadratic inside, gradient G beyond (offset w/2), C1 at both ends
    g = ci.check_valve_gain_m3_s_per_pa
    assert smooth_valve_flow(0.5 * w, 0.0, g, w) == pytest.approx(g * 0.125 * w)
    assert smooth_valve_flow(3 * w, 0.0, g, w) == pytest.approx(g * 2.5 * w)
    h = 1e-3 * w
    slope = (smooth_valve_flow(w + h, 0.0, g, w) - smooth_valve_flow(w - h, 0.0, g, w)) / (2 * h)
    assert slope == pytest.approx(g, rel=1e-3)
    assert smooth_valve_flow(h, 0.0, g, w) / h < 1e-2 * g
