"""Cascade swash-angle controller, as servo drives are built: position PID -> speed PI -> current PI.

Why a cascade (model-spec §1.1 asks which limit handling we use): the current limit is a clamp on the speed
loop's output (the current command), which is how a drive enforces its peak torque; the speed limit is a clamp
on the position loop's output; the voltage limit a clamp on the current loop's output (the DC bus). The inner
loops turn the plant seen by the position loop into a near-integrator, so one bandwidth sets it.

Each loop (continuous time):

    u = K_p e + I + D,    u_sat = clamp(u, -u_max, u_max)
    dI/dt = (K_p / T_i) e + (u_sat - u) / T_t                  (back-calculation anti-windup, T_t = T_i;
                                                                Astrom & Hagglund, "Advanced PID Control", 2006)
    D = -K_p T_d (y - q) / T_f,  dq/dt = (y - q) / T_f         (derivative on the measurement y, first-order
                                                                filter T_f: no derivative kick on a step)

Gains from bandwidths (``gains_from_bandwidths``):
    current PI:  K_p = L w_c, K_i = R w_c  (zero cancels the armature pole R/L), plus back-EMF feedforward C_e w0
    speed PI:    K_p = J_eq w_s / K_2 (A per rad/s), T_i from the parameter file
    position:    K_p = w_p * (dtheta0/dgamma at gamma = 0) = w_p * l / K1 ((rad/s of motor) per rad of swash)
with J_eq = J1 + J2 + (m_nut + J_swash / l^2) K1^2 the inertia reflected to the motor shaft.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

__all__ = ["CascadeGains", "gains_from_bandwidths", "clamp", "pi_loop"]


@dataclass(frozen=True)
class CascadeGains:
    position_kp: float  # (rad/s) / rad
    position_ti_s: float  # 0 = no integral
    position_td_s: float
    derivative_filter_s: float
    speed_kp: float  # A / (rad/s)
    speed_ti_s: float
    current_kp: float  # V / A
    current_ti_s: float
    max_speed_rad_s: float
    max_current_a: float
    max_voltage_v: float
    reflected_inertia_kg_m2: float


def gains_from_bandwidths(params) -> CascadeGains:
    """Design the three loops from the bandwidths in ``params.controller`` (see the module docstring)."""
    c, m, bs, sw, dn = params.controller, params.motor, params.ball_screw, params.swash_plate, params.double_nut
    k1 = bs.lead_m / (2.0 * math.pi)
    m_eq = dn.nut_mass_kg + sw.inertia_kg_m2 / sw.lever_m**2
    j_eq = m.rotor_inertia_kg_m2 + bs.screw_inertia_kg_m2 + m_eq * k1 * k1
    w_c = 2.0 * math.pi * c.current_bandwidth_hz
    w_s = 2.0 * math.pi * c.speed_bandwidth_hz
    w_p = 2.0 * math.pi * c.position_bandwidth_hz
    return CascadeGains(
        position_kp=w_p * sw.lever_m / k1,
        position_ti_s=c.position_integral_time_s,
        position_td_s=c.position_derivative_time_s,
        derivative_filter_s=c.derivative_filter_time_s,
        speed_kp=j_eq * w_s / m.torque_constant_nm_per_a,
        speed_ti_s=c.speed_integral_time_s,
        current_kp=m.inductance_h * w_c,
        current_ti_s=m.inductance_h / m.resistance_ohm,
        max_speed_rad_s=m.max_speed_rad_s,
        max_current_a=m.peak_current_a,
        max_voltage_v=m.max_voltage_v,
        reflected_inertia_kg_m2=j_eq,
    )


@njit(cache=True)
def clamp(u, limit):
    """clamp(u, -limit, limit)."""
    if u > limit:
        return limit
    if u < -limit:
        return -limit
    return u


@njit(cache=True)
def pi_loop(error, integral, kp, ti_s, limit, feedforward):
    """One PI loop with output clamp and back-calculation anti-windup.

    Returns (saturated output, dI/dt). ``ti_s = 0`` means proportional only (dI/dt = 0).
    """
    u = kp * error + integral + feedforward
    u_sat = clamp(u, limit)
    if ti_s > 0.0:
        di = kp / ti_s * error + (u_sat - u) / ti_s
    else:
        di = 0.0
    return u_sat, di
