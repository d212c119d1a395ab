"""Swash plate kinematics and the nut + swash plate as one body (paper Eq 10, model-spec §1.4).

Kinematics ``tangent``: the nut acts on the plate at lever l through a slider, x = l tan(gamma), so
gamma = atan(x / l), dgamma/dx = l / (l^2 + x^2), d2gamma/dx2 = -2 x l / (l^2 + x^2)^2.
Kinematics ``small_angle``: the paper's gamma = x / l (Eq 10 with sin(gamma) ~ gamma).

One body in the nut coordinate x (Lagrange, T = 1/2 (m_nut + J gamma'(x)^2) xdot^2):

    (m_nut + J gamma'^2) xddot + J gamma' gamma'' xdot^2
        = F_d - F_f + gamma' (M_ext - c_sw gammadot - M_c sgn(gammadot))

M_ext is the pump's moment on the plate (positive tends to increase gamma); a moment on the plate is worth
gamma'(x) * M on the nut (virtual work). For small angles this is the paper's m_eq = m_nut + J / l^2 and
F = M / l.
"""

from __future__ import annotations

import math

from ..compile import compiled_only

__all__ = ["angle_from_nut", "nut_from_angle", "angle_derivatives"]

TANGENT = 0
SMALL_ANGLE = 1


@compiled_only
def angle_from_nut(x_m, lever_m, kinematics):
    """gamma(x): atan(x / l) (tangent) or x / l (small angle)."""
    if kinematics == TANGENT:
        return math.atan(x_m / lever_m)
    return x_m / lever_m


@compiled_only
def nut_from_angle(gamma_rad, lever_m, kinematics):
    """x(gamma): l tan(gamma) (tangent) or l gamma (small angle)."""
    if kinematics == TANGENT:
        return lever_m * math.tan(gamma_rad)
    return lever_m * gamma_rad


@compiled_only
def angle_derivatives(x_m, lever_m, kinematics):
    """(dgamma/dx, d2gamma/dx2)."""
    if kinematics == TANGENT:
        q = lever_m * lever_m + x_m * x_m
        return lever_m / q, -2.0 * x_m * lever_m / (q * q)
    return 1.0 / lever_m, 0.0
