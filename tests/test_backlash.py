"""The nut/plate joint with backlash: two bodies swapped in for the rigid plate when swash_plate.backlash_m > 0."""

import math

import numpy as np
import pytest

from swashplate.errors import ConfigError
from swashplate.solve import SolverOptions, simulate
from swashplate.systems.blocks.sources import signal_source
from swashplate.systems.blocks.swash_plate import SWASH_PLATE, swash_plate
from swashplate.systems.blocks.swash_plate_backlash import SWASH_PLATE_BACKLASH, joint_force, swash_plate_backlash
from swashplate.systems.compose import compose, to_ode_system
from swashplate.systems.models.electromechanical import MechanismInputs, build_electromechanical
from swashplate.systems.signals import Signal

B = 20e-6
OPTS = SolverOptions(progress=False, rtol=1e-9, sample_rate_hz=100_000.0)


def _plate_alone(plate, force_n, moment_nm=0.0):
    """The plate block driven by a constant force on the nut and a constant moment (no friction)."""
    blocks = [plate, signal_source("force", Signal.constant(force_n), "N"),
              signal_source("torque", Signal.constant(moment_nm), "N*m")]
    return compose(blocks, ["force.value -> plate.drive_force", "torque.value -> plate.moment"])


def _params(paper_params, **extra):
    return paper_params.replaced(**{"swash_plate.backlash_m": B, "swash_plate.coulomb_friction_nm": 0.0,
                                    "swash_plate.viscous_damping_nm_s_per_rad": 0.0, **extra})


def test_joint_force_has_a_dead_band_and_never_pulls():
    k, c = 5e8, 4000.0
    for d in (-B / 2, -3e-6, 0.0, 9.9e-6, B / 2):
        assert joint_force(d, 0.3, B / 2, k, c) == 0.0
    assert joint_force(B / 2 + 1e-6, 0.0, B / 2, k, c) == pytest.approx(k * 1e-6)
    assert joint_force(-B / 2 - 1e-6, 0.0, B / 2, k, c) == pytest.approx(-k * 1e-6)
    # separating fast: the damper would pull, the contact does not
    assert joint_force(B / 2 + 1e-6, -1.0, B / 2, k, c) == 0.0
    assert joint_force(-B / 2 - 1e-6, 1.0, B / 2, k, c) == 0.0


def test_plate_stays_put_while_the_nut_travels_the_dead_band(paper_params):
    p = _params(paper_params)
    f, m_nut = 40.0, p.double_nut.nut_mass_kg
    # the nut starts touching the plate's negative side: it must cross the whole backlash before it pushes
    plate = swash_plate_backlash(p).with_x0(nut_position=-B / 2)
    t_contact = math.sqrt(2.0 * m_nut * B / f)  # x_n(t) = -b/2 + F t^2 / (2 m)
    res = simulate(to_ode_system(_plate_alone(plate, f)), 1.6 * t_contact, OPTS)
    t = res.time_s
    before, after = t < 0.999 * t_contact, t > 1.2 * t_contact
    np.testing.assert_array_equal(res["plate.angle"][before], 0.0)
    np.testing.assert_array_equal(res["plate.joint_force"][before], 0.0)
    np.testing.assert_allclose(res["plate.nut_position"][before], -B / 2 + f * t[before] ** 2 / (2 * m_nut),
                               rtol=1e-6, atol=1e-12)
    # then it pushes (an impact: the nut may bounce off the plate it has set moving)
    assert np.all(res["plate.angle"][after] > 0.0) and np.max(res["plate.joint_force"][t > t_contact]) > f


def test_without_backlash_and_with_a_stiff_joint_the_two_bodies_are_the_rigid_plate(paper_params):
    p = _params(paper_params, **{"swash_plate.backlash_m": 0.0, "swash_plate.joint_stiffness_n_per_m": 5e9,
                                 "swash_plate.joint_damping_n_s_per_m": 1e5})
    f, m = 300.0, -20.0
    rigid = simulate(to_ode_system(_plate_alone(swash_plate(p), f, m)), 0.02, OPTS)
    two = simulate(to_ode_system(_plate_alone(swash_plate_backlash(p), f, m)), 0.02, OPTS)
    assert rigid["plate.angle"][-1] > 0.05  # it moved: 3 deg and more
    np.testing.assert_allclose(two["plate.angle"], rigid["plate.angle"], rtol=0, atol=2e-4 * rigid["plate.angle"][-1])
    np.testing.assert_allclose(two["plate.nut_position"], rigid["plate.nut_position"], rtol=0, atol=1e-6)


def _mechanism(params, moment_nm):
    inputs = MechanismInputs(Signal.constant(math.radians(10.0)), Signal.constant(moment_nm), Signal.constant(0.0))
    return build_electromechanical(params, inputs, initial_angle_rad=math.radians(10.0))


def test_the_mechanism_swaps_the_two_body_plate_in_only_with_backlash(paper_params):
    assert _mechanism(paper_params, 0.0).metadata["system"].block("plate").spec is SWASH_PLATE
    ode = _mechanism(_params(paper_params), -300.0)
    system = ode.metadata["system"]
    assert system.block("plate").spec is SWASH_PLATE_BACKLASH
    # at rest under -300 N*m the joint carries the nut force F = gamma' 300 N*m: delta = b/2 + F / k
    gamma = math.radians(10.0)
    lever = paper_params.swash_plate.lever_m
    f = 300.0 * math.cos(gamma) ** 2 / lever
    y0 = ode.y0
    xp = lever * math.tan(gamma)
    k = paper_params.swash_plate.joint_stiffness_n_per_m
    assert y0[system.state_index("plate.nut_position")] - xp == pytest.approx(B / 2 + f / k, rel=1e-9)
    assert y0[system.state_index("plate.angle")] == pytest.approx(gamma, rel=1e-12)
    # and it is an equilibrium: the two bodies do not accelerate
    dx = ode.rhs(0.0, y0)
    for name, scale in (("plate.nut_velocity", f / paper_params.double_nut.nut_mass_kg),
                        ("plate.rate", 300.0 / paper_params.swash_plate.inertia_kg_m2)):
        assert abs(dx[system.state_index(name)]) < 1e-9 * scale


@pytest.mark.filterwarnings("ignore:swash_plate.inertia_kg_m2")
def test_a_plate_without_inertia_cannot_have_backlash(paper_params):
    with pytest.raises(ConfigError, match="swash_plate.inertia_kg_m2"):
        swash_plate_backlash(_params(paper_params, **{"swash_plate.inertia_kg_m2": 0.0}))
