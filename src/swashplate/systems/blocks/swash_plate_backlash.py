"""The nut and the swash plate as two bodies joined by a contact with backlash (swapped in for the rigid
:data:`~swashplate.systems.blocks.swash_plate.SWASH_PLATE` when ``swash_plate.backlash_m > 0``).

The nut (mass m_nut, position x_n) acts on the plate (angle gamma) through a slider whose point of action on the
plate is x_p = x(gamma) (tangent or small-angle kinematics, physics/swash_plate.py). The joint's deflection
delta = x_n - x_p has a dead band of the backlash b (|delta| <= b/2: no contact); beyond it a unilateral
spring-damper pushes the two apart, never pulls:

    F_j = +max(k (delta - b/2) + c delta', 0)   (delta > b/2),    F_j = -max(k (-delta - b/2) - c delta', 0)
    (delta < -b/2),   delta' = v_n - gammadot / gamma'(x_p)

    m_nut v_n' = F_d - F_f - F_j,     x_n' = v_n
    J gamma''  = M - c_sw gammadot - M_c sgn(gammadot) + M_stop + F_j / gamma'(x_p),     J = J_sw + J_extra

(the joint's force along the nut axis is worth F_j / gamma' = F_j dx_p/dgamma about the pivot, virtual work).
With k -> infinity and b = 0 the sum of the two equations is the rigid body's Eq 10
(blocks/swash_plate.py). Inputs and outputs are the rigid block's, so :meth:`System.replaced` swaps it in one
line: ``nut_position``/``nut_velocity`` are the nut's (the screw and the guideway friction act on the nut),
``angle``/``rate`` the plate's; ``joint_force`` and ``joint_deflection`` are added.
"""

from __future__ import annotations

import math

from ...compile import kernel
from ...errors import ConfigError
from ...physics.drivetrain import smooth_sign
from ...physics.swash_plate import angle_derivatives, nut_from_angle
from ..block import Block, Layout, Var, from_section
from .swash_plate import LAYOUT as RIGID_LAYOUT
from .swash_plate import stop_moment

__all__ = ["SWASH_PLATE_BACKLASH", "swash_plate_backlash", "joint_force", "joint_static_deflection",
           "initial_state"]

LAYOUT = Layout(
    "swash_plate_backlash",
    states=(Var("nut_position", "m", atol=1e-9), Var("nut_velocity", "m/s", atol=1e-6),
            Var("angle", "rad", atol=1e-8), Var("rate", "rad/s", atol=1e-5)),
    inputs=RIGID_LAYOUT.inputs,
    outputs=RIGID_LAYOUT.outputs + (Var("joint_force", "N"), Var("joint_deflection", "m")),
    params=RIGID_LAYOUT.params + from_section("swash_plate", backlash="backlash_m",
                                               joint_stiffness="joint_stiffness_n_per_m",
                                               joint_damping="joint_damping_n_s_per_m"),
)
X, U, Y, P = LAYOUT.indices()
# the rigid block's parameters come first, at the same indices: its stop law applies unchanged
assert all(getattr(P, q.name) == k for k, q in enumerate(RIGID_LAYOUT.params))


@kernel
def joint_force(delta, delta_rate, half_gap, stiffness, damping):
    """Unilateral contact with a dead band of ``2 half_gap``: pushes nut and plate apart, never pulls (N)."""
    if delta > half_gap:
        f = stiffness * (delta - half_gap) + damping * delta_rate
        return f if f > 0.0 else 0.0
    if delta < -half_gap:
        f = stiffness * (delta + half_gap) + damping * delta_rate
        return f if f < 0.0 else 0.0
    return 0.0


@kernel
def _joint(x, p):
    """(x_p, gamma', gamma'', delta, delta', F_j)."""
    gamma = x[X.angle]
    xp = nut_from_angle(gamma, p[P.lever], p[P.kinematics])
    g1, g2 = angle_derivatives(xp, p[P.lever], p[P.kinematics])
    delta = x[X.nut_position] - xp
    delta_rate = x[X.nut_velocity] - x[X.rate] / g1
    f = joint_force(delta, delta_rate, 0.5 * p[P.backlash], p[P.joint_stiffness], p[P.joint_damping])
    return xp, g1, g2, delta, delta_rate, f


@kernel
def backlash_out(t, x, u, p, y):
    _, g1, _, delta, _, f = _joint(x, p)
    gamma = x[X.angle]
    y[Y.angle] = gamma
    y[Y.angle_deg] = math.degrees(gamma)
    y[Y.rate] = x[X.rate]
    y[Y.nut_position] = x[X.nut_position]
    y[Y.nut_velocity] = x[X.nut_velocity]
    y[Y.lever_gain] = g1
    y[Y.stop_moment] = stop_moment(gamma, x[X.rate], p)
    y[Y.joint_force] = f
    y[Y.joint_deflection] = delta


@kernel
def backlash_rhs(t, x, u, p, y, dx):
    g1 = y[Y.lever_gain]
    f = y[Y.joint_force]
    w = x[X.rate]
    m = u[U.moment] - p[P.damping] * w - p[P.coulomb_moment] * smooth_sign(w, p[P.coulomb_smoothing])
    m += y[Y.stop_moment] + f / g1
    dx[X.nut_position] = x[X.nut_velocity]
    dx[X.nut_velocity] = (u[U.drive_force] - u[U.friction_force] - f) / p[P.nut_mass]
    dx[X.angle] = w
    dx[X.rate] = m / (p[P.inertia] + u[U.extra_inertia])


SWASH_PLATE_BACKLASH = LAYOUT.spec(backlash_out, backlash_rhs, feedthrough=False, doc=__doc__)


def swash_plate_backlash(params, name: str = "plate", **values) -> Block:
    """The two-body plate. Refused without plate inertia (the plate is then no body of its own)."""
    if params.swash_plate.inertia_kg_m2 <= 0.0:
        raise ConfigError(
            f"swash_plate.inertia_kg_m2 = {params.swash_plate.inertia_kg_m2:g}: with swash_plate.backlash_m > 0 "
            "the plate is a body of its own and needs a positive inertia; give it or set backlash_m = 0"
        )
    return Block(name, SWASH_PLATE_BACKLASH, LAYOUT.pack(params, **values))


def joint_static_deflection(force_n: float, backlash_m: float, stiffness_n_per_m: float) -> float:
    """The joint's deflection delta = x_n - x_p carrying a static force F (nut on plate): sgn(F)(b/2 + |F|/k)."""
    if force_n == 0.0:
        return 0.0
    return math.copysign(0.5 * backlash_m + abs(force_n) / stiffness_n_per_m, force_n)


def initial_state(block: Block, gamma0: float, force_n: float) -> dict[str, float]:
    """The two bodies at rest at angle ``gamma0`` with the joint carrying ``force_n``."""
    lever, kin = block.param("lever"), int(block.param("kinematics"))
    xp = nut_from_angle(gamma0, lever, kin)
    delta = joint_static_deflection(force_n, block.param("backlash"), block.param("joint_stiffness"))
    return {f"{block.name}.angle": gamma0, f"{block.name}.nut_position": xp + delta}
