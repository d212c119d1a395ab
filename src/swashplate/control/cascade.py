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

from ..compile import compiled_only
from ..physics.drivetrain import screw_conversion_factor

__all__ = ["CascadeGains", "gains_from_bandwidths", "clamp", "pi_loop", "pid_law", "SinglePidGains", "single_pid_gains"]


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
    k1 = screw_conversion_factor(bs.lead_m)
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


@compiled_only
def clamp(u, limit):
    """clamp(u, -limit, limit)."""
    if u > limit:
        return limit
    if u < -limit:
        return -limit
    return u


@compiled_only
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


@compiled_only
def pid_law(error, integral, kp, ti_s, limit, feedforward, anti_windup):
    """:func:`pi_loop` with the anti-windup switchable: ``anti_windup = 0`` integrates the error alone, however
    deep the output is in its clamp (how many Simulink PID models run: the integrator winds up)."""
    u = kp * error + integral + feedforward
    u_sat = clamp(u, limit)
    if ti_s > 0.0:
        di = kp / ti_s * error
        if anti_windup > 0.0:
            di += (u_sat - u) / ti_s
    else:
        di = 0.0
    return u_sat, di


@compiled_only
def pid_law_slopes(error, integral, kp, ti_s, limit, feedforward, anti_windup):
    """``(d u_sat / dv, d di / dv)`` of :func:`pid_law` with respect to ``v = kp e + I + feedforward`` (the error's
    own ``kp / ti`` term of ``di`` is the caller's): ``s`` = 1 inside the clamp (its ends included, as
    :func:`clamp` passes them), 0 beyond; with anti-windup ``di`` has ``(s - 1) / ti``."""
    u = kp * error + integral + feedforward
    s = 1.0 if -limit <= u <= limit else 0.0
    rate = (s - 1.0) / ti_s if ti_s > 0.0 and anti_windup > 0.0 else 0.0
    return s, rate


@dataclass(frozen=True)
class SinglePidGains:
    """One swash-angle PID driving the current command (``pid_current``) or the armature voltage
    (``pid_voltage``) directly, without the speed loop."""

    kp: float  # A/rad or V/rad
    ti_s: float
    td_s: float
    derivative_filter_s: float
    limit: float  # A or V
    designed_crossover_hz: float


def single_pid_gains(params, architecture: str) -> SinglePidGains:
    """The single PID's gains: given in ``[controller]`` (``single_pid_kp > 0``) or designed so that the loop
    crosses over at ``position_bandwidth_hz`` on the rigid drive model

        pid_current:  G(s) = (K_1 / l) K_2 / (J_eq s^2)                       (current loop ideal)
        pid_voltage:  G(s) = (K_1 / l) K_2 / (s [(L s + R) J_eq s + K_2 C_e])  (armature + back-EMF)

    with C(s) = K_p (1 + 1/(T_i s) + T_d s / (T_f s + 1)): K_p = 1 / |C(j w_p)/K_p G(j w_p)|. The phase lead at the
    crossover comes from T_d and T_i as given (``single_pid_derivative_time_s`` or, in voltage mode,
    ``single_pid_voltage_derivative_time_s``; ``single_pid_integral_time_s``).
    """
    c, m, bs, sw = params.controller, params.motor, params.ball_screw, params.swash_plate
    g = gains_from_bandwidths(params)
    k1 = screw_conversion_factor(bs.lead_m)
    w = 2.0 * math.pi * c.position_bandwidth_hz
    s = 1j * w
    ti, tf = c.single_pid_integral_time_s, c.derivative_filter_time_s
    td = c.single_pid_derivative_time_s if architecture == "pid_current" else c.single_pid_voltage_derivative_time_s
    unit = 1.0 + (1.0 / (ti * s) if ti > 0 else 0.0) + td * s / (tf * s + 1.0)
    j = g.reflected_inertia_kg_m2
    if architecture == "pid_current":
        plant = (k1 / sw.lever_m) * m.torque_constant_nm_per_a / (j * s * s)
        limit = m.peak_current_a
    elif architecture == "pid_voltage":
        plant = (k1 / sw.lever_m) * m.torque_constant_nm_per_a / (
            s * ((m.inductance_h * s + m.resistance_ohm) * j * s + m.torque_constant_nm_per_a * m.back_emf_v_s_per_rad))
        limit = m.max_voltage_v
    else:
        raise ValueError(f"single PID architecture {architecture!r}")
    kp = c.single_pid_kp if c.single_pid_kp > 0 else 1.0 / abs(unit * plant)
    return SinglePidGains(kp, ti, td, tf, limit, c.position_bandwidth_hz)
