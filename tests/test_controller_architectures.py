"""Controller architectures, position feedback and end stops: designs, closed forms, bounds."""

import math

import control
import numpy as np
import pytest

from swashplate.analysis.linearize import LINEARIZATION_OFF, linearize
from swashplate.experiments.step import run_step
from swashplate.physics.ball_screw import chain_force
from swashplate.physics.drivetrain import screw_conversion_factor
from swashplate.physics.swash_plate import TANGENT, angle_derivatives, nut_from_angle
from swashplate.solve import SolverOptions
from swashplate.systems.blocks.ball_screw import linear_chain
from swashplate.systems.blocks.swash_plate import stop_penetration_bound
from swashplate.systems.models.electromechanical import MechanismInputs, build_electromechanical, load_moment_signal
from swashplate.systems.signals import Signal

QUIET = SolverOptions(progress=False)


def _ode(params, angle_deg=9.0, friction=False):
    a = math.radians(angle_deg)
    return build_electromechanical(
        params, MechanismInputs(Signal.constant(a), load_moment_signal(params),
                                Signal.constant(params.piezo_preload.force_n)),
        initial_angle_rad=a, friction=friction)


@pytest.mark.parametrize("arch", ["cascade", "pid_current", "pid_voltage"])
def test_each_architecture_crosses_over_at_its_design_bandwidth(paper_params, arch):
    p = paper_params.replaced(**{"controller.architecture": arch})
    ode = _ode(p)
    s = ode.metadata["system"].with_params(LINEARIZATION_OFF)
    g = linearize(s, ode.y0, inputs=["position.angle"], outputs=["plate.angle"], open=["plate.angle -> position.angle"])
    _gm, pm, _sm, _wpc, wgc, _ = control.stability_margins(-g)
    assert wgc / (2 * math.pi) == pytest.approx(p.controller.position_bandwidth_hz, rel=0.10)
    assert pm > 30.0  # and each design is a sane loop


def test_single_pid_replaces_the_speed_loop(paper_params):
    s = _ode(paper_params.replaced(**{"controller.architecture": "pid_current"})).metadata["system"]
    names = {b.name for b in s.blocks}
    assert "speed" not in names and {"position", "current"} <= names
    assert "position.command -> current.current_cmd [A]" in [r.strip() for r in s.connection_table().splitlines()]
    sv = _ode(paper_params.replaced(**{"controller.architecture": "pid_voltage"})).metadata["system"]
    assert {"speed", "current"}.isdisjoint({b.name for b in sv.blocks})


def test_encoder_feedback_leaves_the_chains_static_deflection_as_steady_error(paper_params):
    """Under a constant moment the encoder loop holds K1 theta0 at the command: the plate sits short by the
    deflection of the chain and the coupling, u + K1 T/K_c, seen through gamma'(x) (closed form below). Coulomb
    terms off by name: at rest their smoothed signs are stiff dampers that make the last micro-degrees creep."""
    from scipy.optimize import brentq

    from swashplate.solve import simulate
    from swashplate.systems.compose import to_ode_system
    from swashplate.systems.models.mechanism import mechanism_signals

    m_load = -300.0
    p = paper_params.replaced(**{"controller.position_feedback": "motor_encoder", "load.moment_nm": m_load})
    ode = build_electromechanical(
        p, MechanismInputs(Signal.constant(math.radians(18.0)), load_moment_signal(p), Signal.constant(0.0)),
        initial_angle_rad=0.0)
    system = ode.metadata["system"].with_params(LINEARIZATION_OFF)
    res = simulate(to_ode_system(system, y0=ode.y0, aliases=mechanism_signals(system)), 0.5, QUIET)
    gamma = res["swash_angle_rad"][-1]
    sw, bs = p.swash_plate, p.ball_screw
    x = nut_from_angle(gamma, sw.lever_m, TANGENT)
    g1, _ = angle_derivatives(x, sw.lever_m, TANGENT)
    f_d = -g1 * m_load  # the nut carries the moment (no friction, at rest)
    screw = system.block("screw")
    k_lin = linear_chain(screw.p, x)
    u = brentq(lambda uu: chain_force(uu, k_lin, screw.param("base_preload"), screw.param("hertz"))[0] - f_d, 0.0, 1e-3)
    k1 = screw_conversion_factor(bs.lead_m)
    twist = k1 * f_d / p.coupling.torsional_stiffness_nm_per_rad
    assert res["screw.chain_deflection"][-1] == pytest.approx(u, rel=1e-4)
    assert res["drive.coupling_twist"][-1] == pytest.approx(twist, rel=1e-4)
    gamma_enc = math.atan((x + u + k1 * twist) / sw.lever_m)
    assert gamma_enc == pytest.approx(math.radians(18.0), abs=1e-7)  # the encoder angle is held at the command
    assert res["measured_angle_deg"][-1] == pytest.approx(18.0, abs=1e-5)
    # so the true angle falls short by the deflection over the lever (positive here: the load pushes it back)
    short = math.radians(18.0) - gamma
    assert short == pytest.approx(g1 * (u + k1 * twist), rel=2e-3)
    assert math.degrees(short) > 1e-3  # not trivially zero


def test_with_swash_feedback_the_same_load_leaves_no_steady_error(paper_params):
    from swashplate.solve import simulate
    from swashplate.systems.compose import to_ode_system
    from swashplate.systems.models.mechanism import mechanism_signals

    p = paper_params.replaced(**{"load.moment_nm": -300.0})
    ode = build_electromechanical(
        p, MechanismInputs(Signal.constant(math.radians(18.0)), load_moment_signal(p), Signal.constant(0.0)),
        initial_angle_rad=0.0)
    system = ode.metadata["system"].with_params(LINEARIZATION_OFF)
    res = simulate(to_ode_system(system, y0=ode.y0, aliases=mechanism_signals(system)), 0.5, QUIET)
    assert res["swash_angle_deg"][-1] == pytest.approx(18.0, abs=1e-5)


def test_end_stops_hold_the_plate_within_the_stated_penetration(paper_params):
    """A voltage-mode PID without anti-windup overshoots 18 deg; the stop at 18.5 deg catches the plate within
    the penetration under the largest moment the drive and load can put on it, M_max / k_stop."""
    base = paper_params.replaced(**{"controller.architecture": "pid_voltage", "controller.anti_windup": False})
    free = run_step(base.replaced(**{"swash_plate.end_stops": False}), target_deg=18.0, duration_s=0.15,
                    options=QUIET)
    stopped = run_step(base, target_deg=18.0, duration_s=0.15, options=QUIET)
    stop_deg = math.degrees(base.swash_plate.stop_angle_rad)
    assert np.max(free.result["swash_angle_deg"]) > stop_deg + 0.1  # without stops it swings through
    pen_max = stop_penetration_bound(base, base.load.moment_nm)
    peak = np.max(stopped.result["swash_angle_deg"])
    assert stop_deg < peak <= stop_deg + math.degrees(pen_max)
    assert np.min(stopped.result["plate.stop_moment"]) < 0  # it pushed back
    assert np.max(stopped.result["plate.stop_moment"]) <= 0  # and never pulled
