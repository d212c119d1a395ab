"""Servo motor + coupling + screw inertia: the two-inertia drive (paper Eqs 1-4, 11-13).

    L di/dt = V - R i - C_e w0                                   (Eqs 11-13, back-EMF on the motor shaft)
    J1 dw0/dt = K_2 i - C_0 w0 - T_in - T_f(w0, F_pre)             T_in = K_c (th0 - th1) + C_c (w0 - w1)
    J2 dw1/dt = T_in - C_1 w1 - K_1 F_d                          K_1 = P_h / 2 pi (lead to rad)
    d(th0 - th1)/dt = w0 - w1

T_f: bearing/seal torque plus the HIWIN preload drag, sign smoothed (physics/drivetrain.py). The twist is a state
so that micro-radian twists are not the difference of two large angles.
"""

from __future__ import annotations

import math

from ...compile import kernel
from ...physics.drivetrain import preload_drag_coefficient, screw_conversion_factor, screw_friction_torque, smooth_sign
from ...physics.motor import armature_current_rate
from ..block import Block, Layout, Param, Var, from_section

__all__ = ["MOTOR_DRIVE", "motor_drive"]


def _drag(params):
    bs = params.ball_screw
    return bs.preload_drag_coefficient or preload_drag_coefficient(bs.nominal_diameter_m, bs.lead_m)


LAYOUT = Layout(
    "motor_drive",
    states=(Var("current", "A", atol=1e-4), Var("motor_speed", "rad/s", atol=1e-3),
            Var("coupling_twist", "rad", atol=1e-7), Var("screw_speed", "rad/s", atol=1e-3)),
    inputs=(Var("voltage", "V"), Var("axial_force", "N"), Var("preload", "N")),
    outputs=(Var("current", "A"), Var("motor_speed", "rad/s"), Var("screw_speed", "rad/s"),
             Var("motor_torque", "N*m"), Var("coupling_torque", "N*m"), Var("coupling_twist", "rad")),
    params=(
        *from_section("motor", rotor_inertia="rotor_inertia_kg_m2", torque_constant="torque_constant_nm_per_a",
                      back_emf="back_emf_v_s_per_rad", resistance="resistance_ohm", inductance="inductance_h",
                      motor_damping="viscous_damping_nm_s_per_rad"),
        *from_section("coupling", coupling_stiffness="torsional_stiffness_nm_per_rad",
                      coupling_damping="damping_nm_s_per_rad"),
        Param("k1", "m/rad", lambda pr: screw_conversion_factor(pr.ball_screw.lead_m)),
        *from_section("ball_screw", lead="lead_m", screw_inertia="screw_inertia_kg_m2",
                      screw_damping="viscous_damping_nm_s_per_rad", coulomb_torque="coulomb_torque_nm"),
        Param("preload_drag", "1", _drag),
        *from_section("ball_screw", coulomb_smoothing="coulomb_smoothing_rad_s"),
    ),
)
X, U, Y, P = LAYOUT.indices()


@kernel
def drive_out(t, x, u, p, y):
    y[Y.current] = x[X.current]
    y[Y.motor_speed] = x[X.motor_speed]
    y[Y.screw_speed] = x[X.screw_speed]
    y[Y.motor_torque] = p[P.torque_constant] * x[X.current]
    y[Y.coupling_torque] = p[P.coupling_stiffness] * x[X.coupling_twist] + p[P.coupling_damping] * (
        x[X.motor_speed] - x[X.screw_speed])
    y[Y.coupling_twist] = x[X.coupling_twist]


@kernel
def drive_rhs(t, x, u, p, y, dx):
    w0 = x[X.motor_speed]
    w1 = x[X.screw_speed]
    t_in = y[Y.coupling_torque]
    t_f = screw_friction_torque(w0, p[P.coulomb_torque], p[P.preload_drag], u[U.preload], p[P.lead],
                                p[P.coulomb_smoothing])
    dx[X.current] = armature_current_rate(u[U.voltage], x[X.current], w0, p[P.resistance], p[P.inductance],
                                          p[P.back_emf])
    dx[X.motor_speed] = (y[Y.motor_torque] - p[P.motor_damping] * w0 - t_in - t_f) / p[P.rotor_inertia]
    dx[X.coupling_twist] = w0 - w1
    dx[X.screw_speed] = (t_in - p[P.screw_damping] * w1 - p[P.k1] * u[U.axial_force]) / p[P.screw_inertia]


@kernel
def drive_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """Hand-derived (linear but for the friction torque ``T_f(w0, F_pre) = T(F_pre) tanh(w0 / w_s)``, whose slopes
    are ``T (1 - tanh^2) / w_s`` and ``K_p P_h / (2 pi) tanh``); tested against finite differences."""
    kc, cc = p[P.coupling_stiffness], p[P.coupling_damping]
    j1, j2 = p[P.rotor_inertia], p[P.screw_inertia]
    w_s = p[P.coulomb_smoothing]
    th = smooth_sign(x[X.motor_speed], w_s)
    t_level = p[P.coulomb_torque] + p[P.preload_drag] * u[U.preload] * p[P.lead] / (2.0 * math.pi)
    tf_w = t_level * (1.0 - th * th) / w_s
    tf_pre = p[P.preload_drag] * p[P.lead] / (2.0 * math.pi) * th
    dydx[Y.current, X.current] = 1.0
    dydx[Y.motor_speed, X.motor_speed] = 1.0
    dydx[Y.screw_speed, X.screw_speed] = 1.0
    dydx[Y.motor_torque, X.current] = p[P.torque_constant]
    dydx[Y.coupling_torque, X.coupling_twist] = kc
    dydx[Y.coupling_torque, X.motor_speed] = cc
    dydx[Y.coupling_torque, X.screw_speed] = -cc
    dydx[Y.coupling_twist, X.coupling_twist] = 1.0
    lh = p[P.inductance]
    dfdx[X.current, X.current] = -p[P.resistance] / lh
    dfdx[X.current, X.motor_speed] = -p[P.back_emf] / lh
    dfdu[X.current, U.voltage] = 1.0 / lh
    dfdx[X.motor_speed, X.current] = p[P.torque_constant] / j1
    dfdx[X.motor_speed, X.motor_speed] = (-p[P.motor_damping] - cc - tf_w) / j1
    dfdx[X.motor_speed, X.coupling_twist] = -kc / j1
    dfdx[X.motor_speed, X.screw_speed] = cc / j1
    dfdu[X.motor_speed, U.preload] = -tf_pre / j1
    dfdx[X.coupling_twist, X.motor_speed] = 1.0
    dfdx[X.coupling_twist, X.screw_speed] = -1.0
    dfdx[X.screw_speed, X.coupling_twist] = kc / j2
    dfdx[X.screw_speed, X.motor_speed] = cc / j2
    dfdx[X.screw_speed, X.screw_speed] = (-cc - p[P.screw_damping]) / j2
    dfdu[X.screw_speed, U.axial_force] = -p[P.k1] / j2


MOTOR_DRIVE = LAYOUT.spec(drive_out, drive_rhs, feedthrough=False, doc=__doc__, jacobian=drive_jacobian)


def motor_drive(params, name: str = "drive", **values) -> Block:
    return Block(name, MOTOR_DRIVE, LAYOUT.pack(params, **values))
