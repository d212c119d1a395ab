"""The nut + swash plate as one body in the nut coordinate x (paper Eq 10, physics/swash_plate.py).

    (m_nut + J gamma'^2) v' + J gamma' gamma'' v^2 = F_d - F_f + gamma' (M - c_sw gammadot - M_c sgn(gammadot))
    x' = v,   gamma = gamma(x) (tangent or small-angle kinematics),   J = J_sw + J_extra

The cradle's end stops (``end_stops``) add a unilateral spring-damper moment beyond +-``stop_angle``
(:func:`stop_moment`); :func:`stop_penetration_bound` states how far past the stop the plate can go.

``M`` is the total moment on the plate (positive increases gamma), ``J_extra`` inertia added about the pivot (the
pump pistons' reflected inertia). The Coulomb sign is smoothed over ``coulomb_smoothing`` rad/s. ``M`` comes from
the moment sum (:mod:`~swashplate.systems.blocks.moment_sum`).
"""

from __future__ import annotations

import math

from ...compile import kernel
from ...physics.drivetrain import smooth_sign
from ...physics.swash_plate import SMALL_ANGLE, TANGENT, angle_derivatives, angle_from_nut
from ..block import Block, Layout, Param, Var, from_section

__all__ = ["SWASH_PLATE", "swash_plate", "stop_penetration_bound"]

LAYOUT = Layout(
    "swash_plate",
    states=(Var("nut_position", "m", atol=1e-9), Var("nut_velocity", "m/s", atol=1e-6)),
    inputs=(Var("drive_force", "N"), Var("friction_force", "N"), Var("moment", "N*m"),
            Var("extra_inertia", "kg*m^2")),
    outputs=(Var("angle", "rad"), Var("angle_deg", "deg"), Var("rate", "rad/s"), Var("nut_position", "m"),
             Var("nut_velocity", "m/s"), Var("lever_gain", "rad/m"), Var("stop_moment", "N*m")),
    params=(
        *from_section("swash_plate", lever="lever_m", inertia="inertia_kg_m2", damping="viscous_damping_nm_s_per_rad",
                      coulomb_moment="coulomb_friction_nm", coulomb_smoothing="coulomb_smoothing_rad_s"),
        Param("kinematics", "1", lambda pr: TANGENT if pr.swash_plate.kinematics == "tangent" else SMALL_ANGLE),
        *from_section("double_nut", nut_mass="nut_mass_kg"),
        Param("end_stops", "1", lambda pr: 1.0 if pr.swash_plate.end_stops else 0.0),
        *from_section("swash_plate", stop_angle="stop_angle_rad", stop_stiffness="stop_stiffness_nm_per_rad",
                      stop_damping="stop_damping_nm_s_per_rad"),
    ),
)
X, U, Y, P = LAYOUT.indices()


@kernel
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
    y[Y.stop_moment] = stop_moment(gamma, g1 * x[X.nut_velocity], p)


@kernel
def stop_moment(gamma, gamma_dot, p):
    """Moment of the cradle's stops: a unilateral spring-damper beyond +-stop_angle,
    M = -sgn(gamma) max(k (|gamma| - gamma_s) + c sgn(gamma) gammadot, 0) (it pushes, never pulls)."""
    if p[P.end_stops] == 0.0:
        return 0.0
    pen = abs(gamma) - p[P.stop_angle]
    if pen <= 0.0:
        return 0.0
    sg = 1.0 if gamma > 0.0 else -1.0
    f = p[P.stop_stiffness] * pen + p[P.stop_damping] * sg * gamma_dot
    return -sg * f if f > 0.0 else 0.0


@kernel
def plate_rhs(t, x, u, p, y, dx):
    v = x[X.nut_velocity]
    g1, g2 = angle_derivatives(x[X.nut_position], p[P.lever], p[P.kinematics])
    gamma_dot = g1 * v
    m_sw = u[U.moment] - p[P.damping] * gamma_dot - p[P.coulomb_moment] * smooth_sign(gamma_dot, p[P.coulomb_smoothing])
    m_sw += y[Y.stop_moment]
    j_sw = p[P.inertia] + u[U.extra_inertia]
    m_eff = p[P.nut_mass] + j_sw * g1 * g1
    dx[X.nut_position] = v
    dx[X.nut_velocity] = (u[U.drive_force] - u[U.friction_force] + g1 * m_sw - j_sw * g1 * g2 * v * v) / m_eff


@kernel
def _stop_slopes(gamma, gamma_dot, p):
    """``(dM_stop/dgamma, dM_stop/dgammadot)`` of :func:`stop_moment`: ``(-k, -c)`` while the stop pushes, else 0."""
    if p[P.end_stops] == 0.0 or abs(gamma) - p[P.stop_angle] <= 0.0:
        return 0.0, 0.0
    sg = 1.0 if gamma > 0.0 else -1.0
    if p[P.stop_stiffness] * (abs(gamma) - p[P.stop_angle]) + p[P.stop_damping] * sg * gamma_dot <= 0.0:
        return 0.0, 0.0
    return -p[P.stop_stiffness], -p[P.stop_damping]


@kernel
def plate_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """Hand-derived from :func:`plate_out` / :func:`plate_rhs` (tested against finite differences in
    ``tests/test_jacobians.py``). With ``g1, g2, g3`` the first three derivatives of gamma(x) (tangent kinematics:
    ``g3 = 2 l (3x^2 - l^2) / (l^2 + x^2)^3``; small angle: 0), ``N`` the right-hand side of Eq 10 and ``m_eff``
    its effective mass: ``dv'/dz = (dN/dz m_eff - N dm_eff/dz) / m_eff^2``."""
    xn = x[X.nut_position]
    v = x[X.nut_velocity]
    lever = p[P.lever]
    g1, g2 = angle_derivatives(xn, lever, p[P.kinematics])
    if p[P.kinematics] == TANGENT:
        q = lever * lever + xn * xn
        g3 = 2.0 * lever * (3.0 * xn * xn - lever * lever) / (q * q * q)
    else:
        g3 = 0.0
    gd = g1 * v
    ms_g, ms_gd = _stop_slopes(y[Y.angle], gd, p)
    stop_x = ms_g * g1 + ms_gd * g2 * v  # d M_stop / d x
    stop_v = ms_gd * g1
    # outputs
    dydx[Y.angle, X.nut_position] = g1
    dydx[Y.angle_deg, X.nut_position] = math.degrees(g1)
    dydx[Y.rate, X.nut_position] = g2 * v
    dydx[Y.rate, X.nut_velocity] = g1
    dydx[Y.nut_position, X.nut_position] = 1.0
    dydx[Y.nut_velocity, X.nut_velocity] = 1.0
    dydx[Y.lever_gain, X.nut_position] = g2
    dydx[Y.stop_moment, X.nut_position] = stop_x
    dydx[Y.stop_moment, X.nut_velocity] = stop_v
    # derivatives
    w = p[P.coulomb_smoothing]
    th = smooth_sign(gd, w)
    m_sw = u[U.moment] - p[P.damping] * gd - p[P.coulomb_moment] * th + y[Y.stop_moment]
    msd = -p[P.damping] - p[P.coulomb_moment] * (1.0 - th * th) / w  # d m_sw / d gammadot, without the stop
    msw_x = msd * g2 * v + stop_x
    msw_v = msd * g1 + stop_v
    j_sw = p[P.inertia] + u[U.extra_inertia]
    m_eff = p[P.nut_mass] + j_sw * g1 * g1
    num = u[U.drive_force] - u[U.friction_force] + g1 * m_sw - j_sw * g1 * g2 * v * v
    num_x = g2 * m_sw + g1 * msw_x - j_sw * v * v * (g2 * g2 + g1 * g3)
    num_v = g1 * msw_v - 2.0 * j_sw * g1 * g2 * v
    meff_x = 2.0 * j_sw * g1 * g2
    dfdx[X.nut_position, X.nut_velocity] = 1.0
    dfdx[X.nut_velocity, X.nut_position] = (num_x * m_eff - num * meff_x) / (m_eff * m_eff)
    dfdx[X.nut_velocity, X.nut_velocity] = num_v / m_eff
    dfdu[X.nut_velocity, U.drive_force] = 1.0 / m_eff
    dfdu[X.nut_velocity, U.friction_force] = -1.0 / m_eff
    dfdu[X.nut_velocity, U.moment] = g1 / m_eff
    dfdu[X.nut_velocity, U.extra_inertia] = (-g1 * g2 * v * v * m_eff - num * g1 * g1) / (m_eff * m_eff)


SWASH_PLATE = LAYOUT.spec(plate_out, plate_rhs, feedthrough=False, doc=__doc__, jacobian=plate_jacobian)

def swash_plate(params, name: str = "plate", **values) -> Block:
    return Block(name, SWASH_PLATE, LAYOUT.pack(params, **values))


def stop_penetration_bound(params, moment_nm: float = 0.0) -> float:
    """How far past its stop the plate can go (rad): the static penetration under the largest moment the drive
    can exert at the stop (motor at V_max / R: F = K_2 (V_max / R) / K_1 on the nut, a moment F / gamma' at the plate) plus the external ``moment_nm``, over k_stop; plus the impact of the whole drive arriving at the
    motor's no-load speed V_max / C_e, whose kinetic energy the stop spring absorbs:
    omega sqrt(J_eff / k_stop), J_eff = J_sw + (m_nut + (J_1 + J_2) / K_1^2) / gamma'^2 (reflected to the pivot)."""
    import math

    from ...physics.drivetrain import screw_conversion_factor

    sw, m, bs, dn = params.swash_plate, params.motor, params.ball_screw, params.double_nut
    kin = TANGENT if sw.kinematics == "tangent" else SMALL_ANGLE
    from ...physics.swash_plate import nut_from_angle

    x = nut_from_angle(sw.stop_angle_rad, sw.lever_m, kin)
    g1, _ = angle_derivatives(x, sw.lever_m, kin)
    k1 = screw_conversion_factor(bs.lead_m)
    f_max = m.torque_constant_nm_per_a * (m.max_voltage_v / m.resistance_ohm) / k1
    static = (f_max / g1 + abs(moment_nm)) / sw.stop_stiffness_nm_per_rad
    j_eff = sw.inertia_kg_m2 + (dn.nut_mass_kg + (m.rotor_inertia_kg_m2 + bs.screw_inertia_kg_m2) / k1**2) / g1**2
    omega = m.max_voltage_v / m.back_emf_v_s_per_rad * k1 * g1
    return static + omega * math.sqrt(j_eff / sw.stop_stiffness_nm_per_rad)
