"""The nut + swash plate as one body in the nut coordinate x (paper Eq 10, physics/swash_plate.py).

    (m_nut + J gamma'^2) v' + J gamma' gamma'' v^2 = F_d - F_f + gamma' (M - c_sw gammadot - M_c sgn(gammadot))
    x' = v,   gamma = gamma(x) (tangent or small-angle kinematics),   J = J_sw + J_extra

``M`` is the total moment on the plate (positive increases gamma), ``J_extra`` inertia added about the pivot (the
pump pistons' reflected inertia). The Coulomb sign is smoothed over ``coulomb_smoothing`` rad/s. The moment summing
block :data:`MOMENT_SUM` adds the external, pump and lumped moments and gives their force on the nut, gamma' M.
"""

from __future__ import annotations

import math

from numba import njit

from ...physics.drivetrain import smooth_sign
from ...physics.swash_plate import SMALL_ANGLE, TANGENT, angle_derivatives, angle_from_nut
from ..block import Block, Layout, Param, Var

__all__ = ["SWASH_PLATE", "MOMENT_SUM", "swash_plate", "moment_sum"]

LAYOUT = Layout(
    "swash_plate",
    states=(Var("nut_position", "m", atol=1e-9), Var("nut_velocity", "m/s", atol=1e-6)),
    inputs=(Var("drive_force", "N"), Var("friction_force", "N"), Var("moment", "N*m"),
            Var("extra_inertia", "kg*m^2")),
    outputs=(Var("angle", "rad"), Var("angle_deg", "deg"), Var("rate", "rad/s"), Var("nut_position", "m"),
             Var("nut_velocity", "m/s"), Var("lever_gain", "rad/m")),
    params=(
        Param("lever", "m", "swash_plate.lever_m"),
        Param("inertia", "kg*m^2", "swash_plate.inertia_kg_m2"),
        Param("damping", "N*m*s/rad", "swash_plate.viscous_damping_nm_s_per_rad"),
        Param("coulomb_moment", "N*m", "swash_plate.coulomb_friction_nm"),
        Param("coulomb_smoothing", "rad/s", "swash_plate.coulomb_smoothing_rad_s"),
        Param("kinematics", "1", lambda pr: TANGENT if pr.swash_plate.kinematics == "tangent" else SMALL_ANGLE),
        Param("nut_mass", "kg", "double_nut.nut_mass_kg"),
    ),
)
X, U, Y, P = LAYOUT.indices()


@njit(cache=True)
def plate_out(t, x, u, p, y):
    xn = x[X.nut_position]
    gamma = angle_from_nut(xn, p[P.lever], p[P.kinematics])
    g1, _ = angle_derivatives(xn, p[P.lever], p[P.kinematics])
    y[Y.angle] = gamma
    y[Y.angle_deg] = math.degrees(gamma)
    y[Y.rate] = g1 * x[X.nut_velocity]
    y[Y.nut_position] = xn
    y[Y.nut_velocity] = x[X.nut_velocity]
    y[Y.lever_gain] = g1


@njit(cache=True)
def plate_rhs(t, x, u, p, y, dx):
    v = x[X.nut_velocity]
    g1, g2 = angle_derivatives(x[X.nut_position], p[P.lever], p[P.kinematics])
    gamma_dot = g1 * v
    m_sw = u[U.moment] - p[P.damping] * gamma_dot - p[P.coulomb_moment] * smooth_sign(gamma_dot, p[P.coulomb_smoothing])
    j_sw = p[P.inertia] + u[U.extra_inertia]
    m_eff = p[P.nut_mass] + j_sw * g1 * g1
    dx[X.nut_position] = v
    dx[X.nut_velocity] = (u[U.drive_force] - u[U.friction_force] + g1 * m_sw - j_sw * g1 * g2 * v * v) / m_eff


SWASH_PLATE = LAYOUT.spec(plate_out, plate_rhs, feedthrough=False, doc=__doc__)

SUM_LAYOUT = Layout(
    "moment_sum",
    inputs=(Var("external", "N*m"), Var("pump", "N*m"), Var("lumped", "N*m"), Var("lever_gain", "rad/m")),
    outputs=(Var("moment", "N*m"), Var("force", "N")),
)
XS, US, YS, PS = SUM_LAYOUT.indices()


@njit(cache=True)
def sum_out(t, x, u, p, y):
    m = u[US.external] + u[US.lumped] + u[US.pump]
    y[YS.moment] = m
    y[YS.force] = u[US.lever_gain] * m


MOMENT_SUM = SUM_LAYOUT.spec(sum_out, doc="M = M_ext + M_lumped + M_pump; its force on the nut gamma'(x) M.")


def swash_plate(params, name: str = "plate", **values) -> Block:
    return Block(name, SWASH_PLATE, LAYOUT.pack(params, **values))


def moment_sum(name: str = "moments") -> Block:
    return Block(name, MOMENT_SUM, SUM_LAYOUT.pack())
