"""The mechanism driving the per-chamber pump in one simulation: consistency with the pump alone."""

import math

import numpy as np
import pytest

from swashplate.experiments.step import PumpLoad, run_step
from swashplate.solve import SolverOptions, simulate
from swashplate.systems.models.pump import SwashInput, pump_model, pump_system


@pytest.fixture(scope="module")
def coupled_hold(paper_params):
    # a small step to 18 deg, then hold: the last 9 ripple periods (z*n = 225 Hz) are at steady state
    return run_step(paper_params, target_deg=18.0, from_deg=17.0, duration_s=0.08,
                    pump=PumpLoad(speed_rpm=1500, pressure_mpa=35, pre_roll_s=0.04),
                    options=SolverOptions(progress=False))


def _tail(res, name, window_s=0.04):
    t = res.time_s
    return res[name][t >= t[-1] - window_s]


def test_coupled_mean_moment_matches_pump_alone(paper_params, coupled_hold):
    model = pump_model(paper_params, swash=SwashInput.constant(math.radians(18.0)), speed_rad_s=1500 * math.pi / 30,
                       delivery_pressure_pa=35e6)
    alone = simulate(pump_system(model), 0.12, SolverOptions(progress=False, sample_rate_hz=20000))
    m_alone = _tail(alone, "swash_moment_nm").mean()
    m_coupled = _tail(coupled_hold.result, "swash_moment_nm").mean()
    assert m_alone < -100  # destroking: pushes the plate toward zero angle
    assert m_coupled == pytest.approx(m_alone, rel=0.05)
    q_alone = _tail(alone, "port_a_flow_m3_s").mean()
    assert _tail(coupled_hold.result, "port_a_flow_m3_s").mean() == pytest.approx(q_alone, rel=0.02)


def test_drive_force_balances_the_pump_moment(paper_params, coupled_hold):
    r = coupled_hold.result
    lever = paper_params.swash_plate.lever_m
    gamma = math.radians(18.0)
    m = _tail(r, "swash_moment_nm").mean()
    f_expected = -m * math.cos(gamma) ** 2 / lever  # F_d = -gamma'(x) M at rest, gamma' = cos^2/l
    f_d = _tail(r, "drive_force_n").mean()
    f_f = _tail(r, "friction_force_n").mean()
    # what friction and the cradle's Coulomb moment may hold back
    slack = paper_params.friction.static_n + paper_params.swash_plate.coulomb_friction_nm / lever
    assert abs(f_d - f_f - f_expected) < slack
    # the screw's ripple load: the moment's alternating part reaches the nut
    assert np.ptp(_tail(r, "drive_force_n")) > 0.5 * np.ptp(_tail(r, "swash_moment_nm")) / lever * math.cos(gamma) ** 2


def test_coupled_step_reaches_target_against_the_pump(coupled_hold):
    m = coupled_hold.metrics
    assert abs(m["steady_state_error_deg"]) < 0.1
    assert m["peak_current_a"] <= 14.6 + 1e-9


def test_lumped_pump_moment_approximates_the_per_chamber_step(paper_params):
    q = SolverOptions(progress=False)
    full = run_step(paper_params, target_deg=18.0, duration_s=0.1, pump=PumpLoad(pre_roll_s=0.02), options=q)
    lumped = run_step(paper_params, target_deg=18.0, duration_s=0.1, pump=PumpLoad(pre_roll_s=0.02, model="lumped"),
                      options=q)
    assert lumped.metrics["rise_time_s"] == pytest.approx(full.metrics["rise_time_s"], rel=0.1)
    assert lumped.metrics["settling_time_s"] == pytest.approx(full.metrics["settling_time_s"], rel=0.15)
    # the held load: mean moment at 18 deg within a few percent
    tail = lumped.result.time_s > 0.07
    assert lumped.result["load_moment_nm"][tail].mean() == pytest.approx(
        full.result["swash_moment_nm"][full.result.time_s > 0.07].mean(), rel=0.08)
    # and a smaller model: no chamber states (auto: Rodas4 with the composed Jacobian for both, the mechanism with the
    # lumped moment at atol / 10), with far fewer right-hand side evaluations on one integrator at one tolerance
    assert (full.result.stats.method, lumped.result.stats.method) == ("Rodas4", "Rodas4")
    assert len(lumped.result.state_names) <= len(full.result.state_names) - 9 - 1  # 9 chambers and the shaft
    same = [run_step(paper_params, target_deg=18.0, duration_s=0.1, pump=PumpLoad(pre_roll_s=0.02, model=m),
                     options=SolverOptions(progress=False, method="ROS34PW2")) for m in ("lumped", "chambers")]
    # (the chambers' model is autonomous, so it spends no call on f_t, which the lumped moment, a function of
    # omega t, differences at every Jacobian)
    lumped_stats, chambers_stats = same[0].result.stats, same[1].result.stats
    assert lumped_stats.steps < chambers_stats.steps / 1.5
    assert lumped_stats.rhs_calls < chambers_stats.rhs_calls / 1.8
