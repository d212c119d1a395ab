"""Stiffness compensation: the law's closed forms, and switching with and without it."""

import numpy as np
import pytest

from swashplate.control.stiffness_compensation import (
    deliverable_force,
    delivered_force_ratio,
    invert_polynomial,
    preload_request,
    stack_force_limit,
)
from swashplate.experiments.switching import run_switching, switching_comparison
from swashplate.physics.ball_screw import catalogue_nut_stiffness
from swashplate.physics.piezo import polynomial
from swashplate.solve import SolverOptions


@pytest.mark.parametrize("y", [-100.0, 0.0, 10.0, 500.0, 1700.0])
def test_polynomial_inverse_round_trip(paper_params, y):
    pz = paper_params.piezo
    u = invert_polynomial(y, pz.k1_n_per_v3, pz.k2_n_per_v2, pz.dp_n_per_v, pz.min_voltage_v, pz.max_voltage_v)
    assert polynomial(u, pz.k1_n_per_v3, pz.k2_n_per_v2, pz.dp_n_per_v) == pytest.approx(y, abs=1e-8)
    # unreachable forces saturate at the voltage limits
    assert invert_polynomial(1e6, pz.k1_n_per_v3, pz.k2_n_per_v2, pz.dp_n_per_v, -20, 120) == 120
    assert invert_polynomial(-1e6, pz.k1_n_per_v3, pz.k2_n_per_v2, pz.dp_n_per_v, -20, 120) == -20


def test_preload_request_keeps_both_halves_engaged():
    base, deliv = 565.0, 700.0
    # a load of 2000 N needs F_pre >= 1.25 * 2000 / 2^1.5 = 884 N: the piezo adds 319 N
    assert preload_request(2000.0, 0.0, base, deliv, 1.25, 0.035, 1.0) == pytest.approx(1.25 * 2000 / 2**1.5 - base)
    # small loads need nothing; huge loads are capped at what the stack can deliver
    assert preload_request(100.0, 0.0, base, deliv, 1.25, 0.035, 1.0) == 0.0
    assert preload_request(1e5, 0.0, base, deliv, 1.25, 0.035, 1.0) == deliv
    # a large move holds the requested fraction of the deliverable force
    assert preload_request(0.0, 0.1, base, deliv, 1.25, 0.035, 0.6) == pytest.approx(0.6 * deliv)


def test_clamped_stack_delivers_its_share(paper_params):
    r = delivered_force_ratio(paper_params)
    dn = paper_params.double_nut
    k_loop = catalogue_nut_stiffness(dn.catalogue_rigidity_n_per_m, dn.dynamic_load_rating_n, dn.base_preload_n) / 4
    assert r == pytest.approx(k_loop / (k_loop + paper_params.piezo_preload.stack_stiffness_n_per_m))
    assert 0.2 < r < 0.6
    assert 1000 < stack_force_limit(paper_params) <= paper_params.piezo_preload.blocking_force_n
    # the nonlinear Hertz loop stiffens with the preload: more than the linear share reaches the nut
    assert r * stack_force_limit(paper_params) < deliverable_force(paper_params) < stack_force_limit(paper_params)
    # a clearance of 15 um takes 1.5 kN of the stack's ~1.74 kN before any preload builds
    tight = deliverable_force(paper_params.replaced(**{"double_nut.stack_clearance_m": 15e-6}))
    assert 0.0 < tight < 0.2 * deliverable_force(paper_params)


@pytest.fixture(scope="module")
def switching(paper_params):
    return switching_comparison(paper_params, duration_s=0.15, options=SolverOptions(progress=False))


def test_switching_reaches_negative_full_displacement(switching):
    for run in switching.values():
        assert abs(run.metrics["steady_state_error_deg"]) < 0.1
        assert run.metrics["settling_time_s"] < 0.15
        assert run.result["swash_angle_deg"][0] == pytest.approx(18.0, abs=0.05)


def test_compensation_stiffens_the_nut_within_the_piezo_limits(paper_params, switching):
    off, on = switching["without_compensation"], switching["with_compensation"]
    pz = paper_params.piezo
    assert off.metrics["peak_piezo_force_n"] == 0.0
    assert pz.min_voltage_v - 1e-6 <= on.metrics["min_piezo_voltage_v"]
    assert on.metrics["max_piezo_voltage_v"] <= pz.max_voltage_v + 1e-6
    assert on.metrics["peak_piezo_force_n"] <= paper_params.piezo_preload.blocking_force_n
    assert on.metrics["peak_piezo_current_a"] <= paper_params.stiffness_compensation.amplifier_current_a + 1e-9
    # the preload raises the nut's stiffness and shortens the time a nut half is unloaded
    assert on.metrics["min_stiffness_n_per_m"] > 1.1 * off.metrics["min_stiffness_n_per_m"]
    assert on.metrics["peak_nut_deflection_m"] < off.metrics["peak_nut_deflection_m"]
    # at least 30 % less time with a nut half unloaded in the default case
    assert on.metrics["time_with_one_nut_half_unloaded_s"] <= 0.7 * off.metrics["time_with_one_nut_half_unloaded_s"]
    # and the steady ripple vibration of the nut (~450 Hz) falls with the stiffer, preloaded nut
    assert on.metrics["nut_vibration_um"] < 0.9 * off.metrics["nut_vibration_um"]
    assert 200.0 < on.metrics["nut_vibration_hz"] < 1000.0
    assert on.metrics["excess_variation_deg"] < off.metrics["excess_variation_deg"]
    # and it does not make the switching worse
    assert on.metrics["overshoot_pct"] <= off.metrics["overshoot_pct"] + 0.1


def test_force_loop_tracks_its_reference_when_not_saturated(paper_params):
    p = paper_params.replaced(**{"stiffness_compensation.move_force_fraction": 0.5,
                                 "stiffness_compensation.engagement_margin": 1.0})
    run = run_switching(p, compensation=True, duration_s=0.03, pressure_mpa=5.0, options=SolverOptions(progress=False))
    r = run.result
    hold = (r.time_s > 0.005) & (r.time_s < 0.02)  # mid-move: the reference is constant at half the force
    ref = r["piezo_force_reference_n"][hold]
    assert np.ptp(ref) < 1e-6 * ref.mean()
    np.testing.assert_allclose(r["piezo_stack_force_n"][hold], ref, rtol=2e-3)
    assert np.all(r["piezo_voltage_v"][hold] < p.piezo.max_voltage_v - 1)
