"""Whole-system runs of the electromechanical mechanism against closed forms and tight references."""

import math

import control
import numpy as np
import pytest

from swashplate.analysis.linearize import linearize_mechanism
from swashplate.experiments.step import friction_comparison, run_step
from swashplate.physics.ball_screw import chain_force, hertz_constant
from swashplate.solve import SolverOptions

QUIET = SolverOptions(progress=False)


@pytest.fixture(scope="module")
def paper_step(paper_params):
    return run_step(paper_params, target_deg=18.0, from_deg=0.0, duration_s=0.2, options=QUIET)


def test_paper_step_reaches_target_in_about_60_ms_within_limits(paper_params, paper_step):
    m = paper_step.metrics
    # the paper: "response time of about 0.06 s"; ours: settling (2 %) in ~60 ms, rise (10-90 %) ~34 ms
    assert 0.045 < m["settling_time_s"] < 0.075
    assert 0.025 < m["rise_time_s"] < 0.05
    assert m["overshoot_pct"] < 1.0
    assert abs(m["steady_state_error_deg"]) < 0.02
    mo = paper_params.motor
    assert m["peak_current_a"] <= mo.peak_current_a * (1 + 1e-9)
    assert m["peak_voltage_v"] <= mo.max_voltage_v * (1 + 1e-9)
    # the speed loop overshoots its clamped command by a few percent in the transient, not more
    assert m["peak_speed_rad_s"] <= 1.03 * mo.max_speed_rad_s


def test_steady_sliding_friction_in_the_system_is_the_stribeck_value(paper_params, paper_step):
    r = paper_step.result
    fr = paper_params.friction
    v = r["nut_velocity_m_s"]
    sliding = (r.time_s > 0.02) & (r.time_s < 0.03)  # at the speed limit: constant velocity
    assert np.ptp(v[sliding]) < 0.05 * v[sliding].mean()
    expected = fr.coulomb_n + fr.viscous_n_s_per_m * v[sliding]  # g(v) -> F_c for v >> v_s
    np.testing.assert_allclose(r["friction_force_n"][sliding], expected, rtol=0.02)


def test_halving_the_tolerance_changes_the_step_little(paper_params, paper_step):
    tight = run_step(paper_params, target_deg=18.0, duration_s=0.2, options=SolverOptions(progress=False, rtol=1e-8))
    diff = np.max(np.abs(tight.result["swash_angle_deg"] - paper_step.result["swash_angle_deg"]))
    assert diff < 2e-3  # deg, over the whole trajectory
    assert abs(tight.metrics["settling_time_s"] - paper_step.metrics["settling_time_s"]) < 1e-3
    half = run_step(paper_params, target_deg=18.0, duration_s=0.2, options=SolverOptions(progress=False, rtol=5e-7))
    assert np.max(np.abs(half.result["swash_angle_deg"] - tight.result["swash_angle_deg"])) < 2e-3


def test_backends_agree(paper_params, paper_step):
    radau = run_step(paper_params, target_deg=18.0, duration_s=0.1, options=SolverOptions(method="Radau", rtol=1e-7,
                                                                                           progress=False))
    n = radau.result.time_s.size
    diff = np.max(np.abs(radau.result["swash_angle_deg"] - paper_step.result["swash_angle_deg"][:n]))
    assert diff < 5e-3


def test_static_deflection_under_a_constant_moment(paper_params):
    # hold 10 deg against a constant moment: the chain deflects by exactly the closed-form amount and the motor
    # carries the static torque K1 F / K2.
    moment = -150.0  # N*m, toward zero angle
    p = paper_params.replaced(**{"load.moment_nm": moment})
    run = run_step(p, target_deg=10.0, from_deg=9.0, duration_s=0.4, options=QUIET)
    r = run.result
    lever = p.swash_plate.lever_m
    gamma = math.radians(10.0)
    force = -moment * math.cos(gamma) ** 2 / lever  # F_d = -gamma'(x) M, gamma' = cos^2(gamma)/l
    k1 = p.ball_screw.lead_m / (2 * math.pi)
    x = lever * math.tan(gamma)
    b = p.ball_screw.bearing_to_nut_at_centre_m + x
    from swashplate.physics.ball_screw import axial_shaft_stiffness, linear_chain_stiffness, torsional_stiffness

    k_lin = linear_chain_stiffness(k1, torsional_stiffness(p.ball_screw.shear_modulus_pa, p.ball_screw.nominal_diameter_m, b),
                                   axial_shaft_stiffness(p.ball_screw.youngs_modulus_pa, p.ball_screw.root_diameter_m, b))
    c = hertz_constant(p.double_nut.catalogue_rigidity_n_per_m, p.double_nut.dynamic_load_rating_n)
    # solve chain_force(u) = F by bisection
    lo, hi = 0.0, 1e-3
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if chain_force(mid, k_lin, p.double_nut.base_preload_n, c)[0] < force else (lo, mid)
    u_expected = 0.5 * (lo + hi)
    # the cradle's Coulomb friction can hold part of the load at rest: compare the elastic force instead
    f_el = r["drive_force_n"][-1]
    f_fric = r["friction_force_n"][-1]
    assert abs(r["swash_angle_deg"][-1] - 10.0) < 0.05
    # balance on the nut at rest: F_d - F_f + gamma' M - gamma' M_c sgn = 0 -> |F_d - force| <= F_s + M_c/l
    assert abs(f_el - f_fric - force) <= p.swash_plate.coulomb_friction_nm / lever + 1e-6
    u = r["chain_deflection_m"][-1]
    f_u = chain_force(u, k_lin, p.double_nut.base_preload_n, c)[0]
    assert f_u == pytest.approx(f_el, rel=1e-3)  # drive force is the chain's elastic force at rest
    assert u == pytest.approx(u_expected, rel=0.1)
    # static torque on the motor: K2 i = K1 F_d (+ the screw's drag, which is a few percent here)
    i = r["motor_current_a"][-1]
    assert p.motor.torque_constant_nm_per_a * i == pytest.approx(k1 * f_el, rel=0.1)


def _smooth(params):
    """No dry friction anywhere: a smoothed sgn linearises into a huge viscous term at rest."""
    return params.replaced(**{
        "ball_screw.coulomb_torque_nm": 0.0,
        "ball_screw.preload_drag_coefficient": 1e-12,
        "swash_plate.coulomb_friction_nm": 0.0,
    })


def test_linearised_model_matches_small_nonlinear_step(paper_params):
    p = _smooth(paper_params)
    sys_, _ = linearize_mechanism(p, 0.0, friction=False)
    assert sys_.dcgain() == pytest.approx(1.0, rel=1e-6)
    step_deg = 0.05
    run = run_step(p, target_deg=step_deg, duration_s=0.12, friction=False, options=SolverOptions(progress=False,
                                                                                                  rtol=1e-8))
    t = run.result.time_s
    lin = control.forced_response(sys_, t, np.full_like(t, math.radians(step_deg)))
    err = np.max(np.abs(np.degrees(lin.outputs) - run.result["swash_angle_deg"]))
    assert err < 1e-3 * step_deg
    info = control.step_info(sys_)
    assert info["RiseTime"] == pytest.approx(run.metrics["rise_time_s"], rel=0.02)


def test_large_step_is_rate_limited_not_linear(paper_params):
    p = _smooth(paper_params)
    sys_, _ = linearize_mechanism(p, 0.0, friction=False)
    small = control.step_info(sys_)
    big = run_step(p, target_deg=18.0, duration_s=0.2, friction=False, options=QUIET)
    assert big.metrics["rise_time_s"] > 1.5 * small["RiseTime"]  # saturation (speed/current limit) at 18 deg


def test_friction_on_and_off_both_settle(paper_params):
    runs = friction_comparison(paper_params, duration_s=0.2, options=QUIET)
    on, off = runs["with_friction"], runs["without_friction"]
    assert np.max(np.abs(off.result["friction_force_n"])) == 0.0
    assert np.max(np.abs(on.result["friction_force_n"])) > 0.9 * paper_params.friction.coulomb_n
    for r in (on, off):
        assert r.metrics["settling_time_s"] < 0.08
