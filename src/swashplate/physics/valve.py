"""Servo/proportional valve and double-acting control cylinder of the valve-controlled baseline (model-spec §4).

All functions are scalar, pure and compiled with numba (``@njit(cache=True)``). SI units (Pa, m³/s, m, N).

Spool (second order, normalised opening x_v ∈ [-1, 1])::

    ẍ_v = ω_v² (u − x_v) − 2 ζ_v ω_v ẋ_v,     opening = clamp(x_v, -1, 1)     (spool travel stop)

Critical-centre 4-way valve (P→A, B→T for x_v > 0; P→B, A→T for x_v < 0), turbulent metering edges::

    Q_edge = K_v · opening · sqrt(Δp_edge)      (regularised near Δp = 0 as fluid.orifice_flow)
    K_v = Q_rated / sqrt(Δp_rated / 2)          (rated flow at the total valve drop Δp_rated, split over two
                                                 metering edges: the servo-valve rating convention, e.g. Moog
                                                 G761: rated flow at 70 bar valve drop = 35 bar per land)

plus a laminar null leakage G_n Δp on each of the four edges (it sets both chamber pressures to about
(p_S + p_T)/2 at null and gives the valve its finite pressure gain; Merritt 1967, §5.3).

Control cylinder (double-acting, equal areas A; piston at x, + extends chamber A)::

    V_A = V_0 + A (s + x),   V_B = V_0 + A (s − x)        (s = half stroke, V_0 = dead volume incl. lines)
    ṗ_A = β/V_A (Q_A − A ẋ − C_ip (p_A − p_B)),   ṗ_B = β/V_B (Q_B + A ẋ + C_ip (p_A − p_B))

each rate multiplied by fluid.cavitation_factor so that absolute pressure stays ≥ 0 when a chamber empties.
Hydraulic natural frequency of the piston on its oil columns (Merritt 1967, §6.2)::

    ω_h = sqrt(β A² (1/V_A + 1/V_B) / m),   = sqrt(4 β A² / (V_t m)) at centre (V_t = V_A + V_B)

Centering spring (preloaded spring pack that returns the plate to zero displacement on loss of control)::

    F_s = k x + F_0 tanh(x / w)        (the preload's sign jump at x = 0 smoothed over a stated width w)
"""

from __future__ import annotations

import math

from ..compile import compiled_only
from .fluid import cavitation_factor, orifice_flow

__all__ = [
    "flow_coefficient",
    "spool_acceleration",
    "spool_opening",
    "metering_edge_flow",
    "four_way_valve_flows",
    "chamber_volumes",
    "chamber_pressure_rate",
    "centering_spring_force",
    "hydraulic_natural_frequency",
    "no_load_flow",
]


def flow_coefficient(rated_flow_m3_s: float, rated_drop_pa: float) -> float:
    """K_v = Q_rated / sqrt(Δp_rated / 2), m³/(s·√Pa) per metering edge at full opening."""
    return rated_flow_m3_s / math.sqrt(0.5 * rated_drop_pa)


def no_load_flow(k_v: float, supply_pa: float, tank_pa: float) -> float:
    """Full-opening flow with no load (p_A = p_B, each edge sees (p_S − p_T)/2): K_v sqrt((p_S − p_T)/2)."""
    return k_v * math.sqrt(0.5 * (supply_pa - tank_pa))


@compiled_only
def spool_acceleration(command, position, velocity, natural_frequency_rad_s, damping_ratio):
    """ẍ_v = ω_v² (u − x_v) − 2 ζ ω_v ẋ_v (second-order spool, command u already saturated to ±1)."""
    w = natural_frequency_rad_s
    return w * w * (command - position) - 2.0 * damping_ratio * w * velocity


@compiled_only
def spool_opening(position):
    """Metering opening clamp(x_v, -1, 1): the spool cannot open beyond its stop."""
    if position > 1.0:
        return 1.0
    if position < -1.0:
        return -1.0
    return position


@compiled_only
def metering_edge_flow(opening, dp, k_v, dp_transition):
    """Q = K_v · opening · sqrt(Δp) sgn(Δp), regularised below ``dp_transition`` (``opening`` ≥ 0).

    This is :func:`~swashplate.physics.fluid.orifice_flow` with C_d A sqrt(2/ρ) = K_v · opening (called with
    ρ = 2 so that sqrt(2/ρ) = 1).
    """
    return orifice_flow(dp, k_v * opening, 2.0, dp_transition)


@compiled_only
def four_way_valve_flows(opening, p_a, p_b, p_s, p_t, k_v, g_null, dp_transition):
    """Flows (Q_A, Q_B) into chambers A and B of a critical-centre 4-way valve, m³/s.

    x > 0: P→A and B→T open by x; x < 0: P→B and A→T open by |x|. Each of the four edges also leaks
    laminarly, G_n Δp (null leakage).
    """
    xp = opening if opening > 0.0 else 0.0
    xn = -opening if opening < 0.0 else 0.0
    q_pa = metering_edge_flow(xp, p_s - p_a, k_v, dp_transition) + g_null * (p_s - p_a)
    q_at = metering_edge_flow(xn, p_a - p_t, k_v, dp_transition) + g_null * (p_a - p_t)
    q_pb = metering_edge_flow(xn, p_s - p_b, k_v, dp_transition) + g_null * (p_s - p_b)
    q_bt = metering_edge_flow(xp, p_b - p_t, k_v, dp_transition) + g_null * (p_b - p_t)
    return q_pa - q_at, q_pb - q_bt


@compiled_only
def chamber_volumes(x, area, half_stroke, dead_volume):
    """(V_A, V_B) = (V_0 + A (s + x), V_0 + A (s − x))."""
    return dead_volume + area * (half_stroke + x), dead_volume + area * (half_stroke - x)


@compiled_only
def chamber_pressure_rate(pressure, net_inflow, volume, bulk_modulus, p_cav):
    """ṗ = β / V · Q_net, with the cavitation clamp of fluid.cavitation_factor (p stays ≥ 0 absolute)."""
    f = cavitation_factor(pressure, net_inflow, p_cav)
    return bulk_modulus / volume * net_inflow * f


@compiled_only
def centering_spring_force(x, stiffness, preload, smoothing):
    """F_s = k x + F_0 tanh(x / w): a preloaded centering spring pack (restoring, opposes x)."""
    return stiffness * x + preload * math.tanh(x / smoothing)


@compiled_only
def hydraulic_natural_frequency(bulk_modulus, area, v_a, v_b, mass):
    """ω_h = sqrt(β A² (1/V_A + 1/V_B) / m), rad/s (oil-column stiffness of both chambers on the mass m)."""
    return math.sqrt(bulk_modulus * area * area * (1.0 / v_a + 1.0 / v_b) / mass)
