"""Closed forms of the pump kinematics, valve plate and moment kernels."""

import math

import numpy as np
import pytest

from swashplate.params import default_parameters
from swashplate.physics.pump import (
    geometric_displacement,
    kinematic_flow,
    kinematic_ripple,
    kinematic_ripple_order,
    piston_area,
    piston_kinematics,
    port_areas_geometric,
    port_areas_table,
)
from swashplate.systems.block import block_output
from swashplate.systems.models.pump import pump_model

R, D = 0.04925, 0.0222


def test_displacement_from_table_3():
    p = default_parameters()
    disp = geometric_displacement(p.pump.piston_count, p.pump.piston_diameter_m, p.pump.pitch_radius_m, p.swash_plate.max_angle_rad)
    assert disp * 1e6 == pytest.approx(111.5, abs=0.05)


def test_kinematics_derivatives_by_finite_differences():
    omega, alpha = 157.0, 30.0
    g = lambda t: 0.2 + 0.1 * math.sin(20 * t)  # noqa: E731
    gd = lambda t: 2.0 * math.cos(20 * t)  # noqa: E731
    gdd = lambda t: -40.0 * math.sin(20 * t)  # noqa: E731
    phi = lambda t: 0.3 + omega * t + 0.5 * alpha * t * t  # noqa: E731
    w = lambda t: omega + alpha * t  # noqa: E731
    t0, h = 0.01, 1e-6
    x = lambda t: piston_kinematics(phi(t), w(t), alpha, g(t), gd(t), gdd(t), R)  # noqa: E731
    x0, v0, a0 = x(t0)
    assert x0 == pytest.approx(R * math.tan(g(t0)) * math.cos(phi(t0)))
    assert v0 == pytest.approx((x(t0 + h)[0] - x(t0 - h)[0]) / (2 * h), rel=1e-6)
    assert a0 == pytest.approx((x(t0 + h)[1] - x(t0 - h)[1]) / (2 * h), rel=1e-5)


@pytest.mark.parametrize("z", [5, 7, 8, 9, 10])
def test_kinematic_ripple_closed_form_matches_the_piston_sum(z):
    phi = np.linspace(0, 2 * math.pi, 400_001)
    q = kinematic_flow(phi, z, piston_area(D), R, math.radians(18), 157.0)
    mean = z * piston_area(D) * R * 157.0 * math.tan(math.radians(18)) / math.pi
    assert q.mean() == pytest.approx(mean, rel=1e-4)
    assert (q.max() - q.min()) / mean == pytest.approx(kinematic_ripple(z), rel=1e-4)
    amp = np.abs(np.fft.rfft(q[:-1] - q[:-1].mean()))
    assert int(np.argmax(amp)) == kinematic_ripple_order(z) == (2 * z if z % 2 else z)


def test_kinematic_ripple_values():
    assert kinematic_ripple(9) == pytest.approx(math.pi / 18 * math.tan(math.pi / 36))
    assert kinematic_ripple(9) * 100 == pytest.approx(1.527, abs=1e-3)
    assert kinematic_ripple(8) * 100 == pytest.approx(7.81, abs=1e-2)


def test_valve_plate_areas():
    vp = default_parameters().valve_plate
    args = (vp.port_angle_rad, vp.window_angle_rad, vp.window_area_m2, vp.groove_angle_rad, vp.groove_area_m2, vp.smoothing_rad)
    t = vp.timing_offset_rad
    a_mid, b_mid = port_areas_geometric(math.pi / 2 + t, t, *args)
    assert a_mid == pytest.approx(vp.window_area_m2, rel=1e-9) and b_mid < 1e-12
    a2, b2 = port_areas_geometric(3 * math.pi / 2 + t, t, *args)
    assert b2 == pytest.approx(vp.window_area_m2, rel=1e-9) and a2 < 1e-12
    for dc in (0.0, math.pi):  # dead-centre bridges: closed to both ports but for the groove tip (8 deg groove
        a, b = port_areas_geometric(dc + t, t, *args)  # reaches 0.5 deg past the dead centre with these values)
        assert a < 5e-4 * vp.window_area_m2 and b < 5e-4 * vp.window_area_m2
    no_groove = args[:4] + (0.0, args[5])
    for dc in (0.0, math.pi):
        a, b = port_areas_geometric(dc + t, t, *no_groove)
        assert a < 1e-6 * vp.window_area_m2 and b < 1e-6 * vp.window_area_m2  # exp(-7.5 deg / 0.5 deg) tails
    # the relief groove opens port A before its kidney edge: area grows ~ quadratically
    a_edge = math.pi / 2 - vp.port_angle_rad / 2 - vp.window_angle_rad / 2 + t
    g1 = port_areas_geometric(a_edge - vp.groove_angle_rad / 2, t, *args)[0]
    g2 = port_areas_geometric(a_edge - 0.05 * vp.groove_angle_rad, t, *args)[0]
    assert 0.15 * vp.groove_area_m2 < g1 < 0.35 * vp.groove_area_m2
    assert g2 > 0.8 * vp.groove_area_m2
    # periodic
    assert port_areas_geometric(1.0, t, *args)[0] == pytest.approx(port_areas_geometric(1.0 + 2 * math.pi, t, *args)[0])


def test_valve_plate_table_is_periodic_linear():
    ang = np.deg2rad([0.0, 90.0, 180.0, 270.0])
    aa = np.array([0.0, 1.0, 0.0, 0.0])
    ab = np.array([0.0, 0.0, 0.0, 1.0])
    assert port_areas_table(math.radians(45), ang, aa, ab) == pytest.approx((0.5, 0.0))
    assert port_areas_table(math.radians(315 + 360), ang, aa, ab) == pytest.approx((0.0, 0.5))


def _chambers(model, phi, gamma, pch, p_a=35e6, p_b=2e6, acceleration=0.0):
    """The chamber block's outputs at shaft angle phi, 157 rad/s, swash angle gamma (at rest, or accelerating)."""
    inputs = {"angle": gamma, "speed": 157.0, "acceleration": acceleration, "line_a": p_a, "line_b": p_b}
    return block_output(model.chambers, 0.0, inputs, x=np.concatenate([[phi], pch]))


def _moment(model, phi, gamma, pch):
    return _chambers(model, phi, gamma, pch)["moment_pressure"]


def test_moment_sign_and_size_against_hand_calculation():
    p = default_parameters().replaced(**{"pump.piston_mass_kg": 0.0, "pump.slipper_friction_coefficient": 0.0})
    m = pump_model(p)
    z, A, pc = m.z, piston_area(D), m.chambers.param("case_pressure")
    g = math.radians(18)
    p_hi = 35e6
    # pistons on (a, a + pi) pressurised, with a carry-over a past the dead centres: hand calculation
    for phi0 in (0.05, 0.2):
        phis = phi0 + 2 * math.pi * np.arange(z) / z
        carry = math.radians(5)
        hi = ((phis - carry) % (2 * math.pi)) < math.pi
        pch = np.where(hi, p_hi, pc)
        hand = sum((p_hi - pc) * A * R * math.cos(f) / math.cos(g) ** 2 for f, h in zip(phis, hi, strict=True) if h)
        mp = _moment(m, phi0, g, pch)
        assert mp == pytest.approx(hand, rel=1e-12)
    # time average over a pitch with carry-over a: -z dp A R sin(a) / (pi cos^2 g)  (destroking, negative)
    acc = []
    for phi0 in np.linspace(0, 2 * math.pi / z, 400, endpoint=False):
        phis = phi0 + 2 * math.pi * np.arange(z) / z
        pch = np.where(((phis - carry) % (2 * math.pi)) < math.pi, p_hi, pc)
        acc.append(_moment(m, phi0, g, pch))
    mean = float(np.mean(acc))
    expect = -z * (p_hi - pc) * A * R * math.sin(carry) / (math.pi * math.cos(g) ** 2)
    assert mean < 0
    assert mean == pytest.approx(expect, rel=0.02)


def test_moment_jump_when_a_piston_crosses_the_dead_centre():
    p = default_parameters().replaced(**{"pump.piston_mass_kg": 0.0, "pump.slipper_friction_coefficient": 0.0})
    m = pump_model(p)
    g = math.radians(18)
    pc = m.chambers.param("case_pressure")
    pch = np.full(m.z, pc)
    before = _moment(m, 0.0, g, pch)
    pch[0] = 35e6  # piston 1 at the outer dead centre becomes pressurised
    after = _moment(m, 0.0, g, pch)
    jump = (35e6 - pc) * piston_area(D) * R / math.cos(g) ** 2
    assert after - before == pytest.approx(jump, rel=1e-12)
    assert 700 < jump < 780  # parameters.md: about 740 N*m at 35 MPa
    # at the inner dead centre the same pressure change gives the opposite jump
    pch = np.full(m.z, pc)
    pch0 = pch.copy()
    pch[0] = 35e6
    d_idc = _moment(m, math.pi, g, pch) - _moment(m, math.pi, g, pch0)
    assert d_idc == pytest.approx(-jump, rel=1e-12)


def test_piston_inertia_reflected_to_the_pivot():
    m = pump_model(default_parameters())
    g = math.radians(10)
    pch = np.full(m.z, 2e6)
    base = _chambers(m, 0.3, g, pch, 2e6, 2e6)
    acc = _chambers(m, 0.3, g, pch, 2e6, 2e6, acceleration=100.0)
    jadd = base["reflected_inertia"]
    assert acc["moment_inertia"] - base["moment_inertia"] == pytest.approx(-jadd * 100.0, rel=1e-9)
    # sum m R^2 cos^2 / cos^4 = z m R^2 / (2 cos^4 g) for z >= 3
    assert jadd == pytest.approx(m.z * 0.2 * R**2 / (2 * math.cos(g) ** 4), rel=1e-9)


def test_chamber_block_rigid_oil_flow_is_the_kinematic_flow():
    """With no port flow (chamber and line pressures equal), no leakage and no air, each chamber's pressure rate
    is K/V_i times its displacement flow: summed over the delivering half it is the closed-form kinematic flow
    A R omega tan(gamma) sum max(sin phi_i, 0), and V_i = V_0 + A R tan(gamma) cos(phi_i)."""
    p = default_parameters().replaced(**{"fluid.air_fraction": 0.0, "pump.leakage_model": "off"})
    m = pump_model(p)
    K = p.fluid.bulk_modulus_pa
    A, Rp, v0, z = m.piston_area_m2, m.pitch_radius_m, m.chambers.param("v0"), m.z
    g, omega, p0 = math.radians(15), 157.0, 30e6
    for phi in (0.0, 0.3, 1.1):
        out = block_output(m.chambers, 0.0, {"angle": g, "speed": omega, "line_a": p0, "line_b": p0},
                           x=np.concatenate([[phi], np.full(z, p0)]))
        phis = phi + 2 * math.pi * np.arange(z) / z
        vols = v0 + A * Rp * math.tan(g) * np.cos(phis)
        q = np.array([vols[i] / K * out[f"pressure_rate_{i + 1}"] for i in range(z)])  # = -dV_i/dt
        assert q == pytest.approx(A * Rp * omega * math.tan(g) * np.sin(phis), rel=1e-4, abs=1e-12)
        assert out["port_a_flow"] == 0.0 and out["port_b_flow"] == 0.0
        delivered = q[np.sin(phis) > 0].sum()
        assert delivered == pytest.approx(kinematic_flow(np.array([phi]), z, A, Rp, g, omega)[0], rel=1e-4)
        assert out["displacement_flow"] == pytest.approx(q.sum(), abs=1e-4 * np.abs(q).sum())


def test_valve_plate_line_to_line_timing_is_closed_at_the_dead_centres():
    """With L_p + w = π (line-to-line) and no grooves the chamber touches both ports' edges at the dead centres; the
    overlap there must be exactly zero (edges open to both would short A to B)."""
    vp = default_parameters().valve_plate
    w = vp.window_angle_rad
    args = (math.pi - w, w, vp.window_area_m2, 0.0, 0.0, vp.smoothing_rad)
    t = vp.timing_offset_rad
    for dc in (0.0, math.pi):
        a, b = port_areas_geometric(dc + t, t, *args)
        assert a == 0.0 and b == 0.0
    # just past the dead centre the next port opens (smooth), the previous one stays shut; full area mid-port
    a, b = port_areas_geometric(t + 2 * vp.smoothing_rad, t, *args)
    assert b == 0.0 and 0.0 < a < 0.1 * vp.window_area_m2
    assert port_areas_geometric(math.pi / 2 + t, t, *args)[0] == pytest.approx(vp.window_area_m2, rel=1e-12)


def test_slipper_friction_counts_only_a_compressive_piston_force():
    """f = μ N⁺ + c_s|ω|R; a tensile force (N < 0) gives no Coulomb friction."""
    from swashplate.physics.pump import slipper_friction

    mu, width = 0.05, 1.0
    assert slipper_friction(-2000.0, 100.0, 0.04, mu, 0.0, width) == pytest.approx(0.0, abs=1e-12)
    assert slipper_friction(2000.0, 100.0, 0.04, mu, 0.0, width) == pytest.approx(mu * 2000.0, rel=1e-9)
    assert slipper_friction(0.0, 100.0, 0.04, mu, 0.0, width) == pytest.approx(mu * width * math.log(2.0))
    assert slipper_friction(-2000.0, 100.0, 0.04, mu, 3.0, width) == pytest.approx(3.0 * 100.0 * 0.04)
