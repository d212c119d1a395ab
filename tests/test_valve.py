"""Valve-controlled baseline: valve and cylinder physics against closed forms, params, linearised model."""

import math

import numpy as np
import pytest

from swashplate.analysis.linearize import linearize_valve_controlled
from swashplate.errors import ConfigError
from swashplate.physics.fluid import orifice_flow
from swashplate.physics.valve import (
    centering_spring_force,
    chamber_volumes,
    flow_coefficient,
    four_way_valve_flows,
    hydraulic_natural_frequency,
    metering_edge_flow,
    no_load_flow,
)
from swashplate.systems.models.valve_controlled import (
    ValveInputs,
    build_valve_controlled,
    piston_area,
    valve_composition,
    valve_gains,
)
from swashplate.systems.signals import Signal


def test_rated_flow_closed_form():
    kv = flow_coefficient(20 / 60000, 7e6)
    # full opening, 3.5 MPa across each edge -> the rated 20 L/min
    assert metering_edge_flow(1.0, 3.5e6, kv, 2e4) == pytest.approx(20 / 60000, rel=1e-4)
    # Q = K_v x sqrt(dp): half opening at 1 MPa
    assert metering_edge_flow(0.5, 1e6, kv, 2e4) == pytest.approx(0.5 * kv * 1e3, rel=1e-4)
    # regularised like fluid.orifice_flow, and odd in dp
    assert metering_edge_flow(0.3, 5e3, kv, 2e4) == pytest.approx(orifice_flow(5e3, 0.3 * kv, 2.0, 2e4), rel=1e-12)
    assert metering_edge_flow(0.3, -1e6, kv, 2e4) == pytest.approx(-metering_edge_flow(0.3, 1e6, kv, 2e4))
    # no-load flow at 5 MPa supply: 20 L/min * sqrt(4.9/7)
    assert no_load_flow(kv, 5e6, 1e5) == pytest.approx(20 / 60000 * math.sqrt(4.9 / 7.0), rel=1e-12)


def test_four_way_valve_directions_and_null():
    kv, ps, pt = 1.78e-7, 5e6, 1e5
    qa, qb = four_way_valve_flows(0.5, 2e6, 2e6, ps, pt, kv, 0.0, 2e4)
    assert qa == pytest.approx(0.5 * kv * math.sqrt(3e6), rel=1e-4)  # P -> A
    assert qb == pytest.approx(-0.5 * kv * math.sqrt(1.9e6), rel=1e-4)  # B -> T
    qa, qb = four_way_valve_flows(-0.5, 2e6, 2e6, ps, pt, kv, 0.0, 2e4)
    assert qa < 0 < qb
    # at null with laminar leakage only: chambers at (ps + pt)/2 draw no flow
    qa, qb = four_way_valve_flows(0.0, 0.5 * (ps + pt), 0.5 * (ps + pt), ps, pt, kv, 1e-12, 2e4)
    assert abs(qa) < 1e-18 and abs(qb) < 1e-18


def test_spring_volumes_and_natural_frequency():
    assert centering_spring_force(0.01, 4e4, 800.0, 2e-4) == pytest.approx(400 + 800, rel=1e-9)
    assert centering_spring_force(-0.01, 4e4, 800.0, 2e-4) == pytest.approx(-1200, rel=1e-9)
    va, vb = chamber_volumes(0.01, 1e-3, 0.03, 5e-5)
    assert (va, vb) == (pytest.approx(9e-5), pytest.approx(7e-5))
    # at centre sqrt(beta A^2 (2/V0)/m) = sqrt(4 beta A^2 / (V_t m))
    w = hydraulic_natural_frequency(1e9, 1e-3, 1e-4, 1e-4, 2.0)
    assert w == pytest.approx(math.sqrt(4 * 1e9 * 1e-6 / (2e-4 * 2.0)))


def test_params_loaded_and_validated(paper_params):
    p = paper_params
    assert piston_area(p) == pytest.approx(math.pi * 0.02**2)
    assert p.valve.natural_frequency_hz == 60.0 and p.valve_cylinder.spring_preload_n == 800.0
    from swashplate.params import check_valve_baseline

    short = p.replaced(valve_cylinder__half_stroke_m=0.02)  # valid for the electromechanical experiments
    with pytest.raises(ConfigError, match="half_stroke_m.*valve-controlled baseline"):
        check_valve_baseline(short)
    with pytest.raises(ConfigError, match="supply_pressure_pa"):
        p.replaced(valve__supply_pressure_pa=5e4)
    with pytest.raises(ConfigError, match="crossover_hz"):
        p.replaced(valve_controller__crossover_hz=0.0)


@pytest.mark.parametrize("moment_nm", [0.0, -300.0, 200.0])
def test_static_equilibrium_against_spring_and_moment(paper_params, moment_nm):
    """At rest A (p_A - p_B) = k x + F0 tanh(x/w) - gamma'(x) M (closed form), and the RHS vanishes."""
    p = paper_params.replaced(load__moment_nm=moment_nm)
    gamma = math.radians(9.0)
    sysm = build_valve_controlled(p, ValveInputs(Signal.constant(gamma), Signal.constant(moment_nm)), initial_angle_rad=gamma)
    y = dict(zip(sysm.state_names, sysm.y0, strict=True))
    cy, l = p.valve_cylinder, p.swash_plate.lever_m
    x = y["plate.nut_position"]
    g1 = l / (l * l + x * x)
    f_expected = cy.spring_stiffness_n_per_m * x + cy.spring_preload_n * math.tanh(x / cy.spring_smoothing_m) - g1 * moment_nm
    assert piston_area(p) * (y["cylinder.pressure_a"] - y["cylinder.pressure_b"]) == pytest.approx(f_expected, rel=1e-9)
    dy = dict(zip(sysm.state_names, sysm.rhs(0.0, sysm.y0), strict=True))
    for n in ("plate.nut_position", "plate.nut_velocity", "valve.spool_position", "valve.spool_velocity"):
        assert abs(dy[n]) < 1e-6
    assert abs(dy["cylinder.pressure_a"]) < 1.0 and abs(dy["cylinder.pressure_b"]) < 1.0  # Pa/s
    # P only: angle short of the command by the leakage make-up opening / K_p (tiny)
    err = gamma - math.atan(x / l)
    assert err == pytest.approx(y["valve.spool_position"] / valve_gains(p).kp_per_rad, rel=1e-6)
    assert abs(math.degrees(err)) < 0.05


def test_hydraulic_natural_frequency_in_linearised_poles(paper_params):
    p = paper_params
    gamma = math.radians(9.0)
    sys_ol, x0 = linearize_valve_controlled(p, gamma, open_loop=True)
    cy, sw = p.valve_cylinder, p.swash_plate
    x = x0[0]
    g1 = sw.lever_m / (sw.lever_m**2 + x * x)
    m_eq = cy.piston_mass_kg + sw.inertia_kg_m2 * g1 * g1
    va, vb = chamber_volumes(x, piston_area(p), cy.half_stroke_m, cy.dead_volume_m3)
    w_h = math.sqrt(p.valve_cylinder.bulk_modulus_pa * piston_area(p) ** 2 * (1 / va + 1 / vb) / m_eq)
    # at centre the textbook sqrt(4 beta A^2 / (V_t m)); hundreds of Hz as parameters.md says
    assert 300 < w_h / (2 * math.pi) < 1000
    poles = np.linalg.eigvals(sys_ol.A)
    osc = poles[np.abs(poles.imag) > 100]
    wn = np.abs(osc)
    assert np.min(np.abs(wn - w_h)) / w_h < 0.03


def test_loop_gain_design(paper_params):
    g = valve_gains(paper_params)
    assert g.kp_per_rad == pytest.approx(
        2 * math.pi * paper_params.valve_controller.crossover_hz * piston_area(paper_params)
        * paper_params.swash_plate.lever_m / g.no_load_flow_m3_s
    )
    system = valve_composition(paper_params, ValveInputs(Signal.constant(0.0), Signal.constant(0.0)))
    assert system.block("position").param("kp") == pytest.approx(g.kp_per_rad)
