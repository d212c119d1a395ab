"""Hydraulic fluid: bulk modulus with entrained air, regularised orifice flow, laminar gap leakage, valves.

All functions are scalar, pure and compiled with numba (``@njit(cache=True)``) so that a system's right-hand
side can call them without Python overhead. SI units throughout (Pa, m³/s, m, Pa·s, kg/m³).

Smooth helpers
--------------
``softplus(x, w) = w · ln(1 + exp(x / w))`` is the smooth ramp ``max(x, 0)`` with width ``w``: it differs
from the ramp by at most ``w · ln 2`` (at ``x = 0``) and by ``w · exp(-|x|/w)`` away from it, so it has no
long tails (unlike ``(x + sqrt(x² + w²))/2``, whose tail ``w²/4|x|`` would leave a spurious opening on a
valve-plate bridge).
"""

from __future__ import annotations

import math

from ..compile import compiled_only, kernel

__all__ = [
    "softplus",
    "smooth_ramp",
    "sigmoid",
    "effective_bulk_modulus",
    "cavitation_factor",
    "volume_pressure_rate",
    "orifice_flow",
    "orifice_conductance_at_zero",
    "laminar_annulus_conductance",
    "slipper_conductance",
    "smooth_valve_flow",
    "smooth_step",
    "smooth_step_slope",
]


@compiled_only
def softplus(x: float, w: float) -> float:
    """Smooth ramp ``w·ln(1 + e^{x/w})`` ≈ ``max(x, 0)``, overflow-safe; width ``w`` > 0.

    Beyond ``|x/w| > 40`` the correction ``w e^{-|x|/w}`` is below half an ulp of ``x`` (above) and ``log1p`` of it
    is itself (below), so those branches return the same double without the two transcendental calls."""
    u = x / w
    if u > 40.0:
        return x
    if u < -40.0:
        return w * math.exp(u)
    if u > 0.0:
        return x + w * math.log1p(math.exp(-u))
    return w * math.log1p(math.exp(u))


@compiled_only
def sigmoid(x: float, w: float) -> float:
    """Logistic step ``1/(1 + e^{-x/w})``, the derivative of :func:`softplus`; overflow-safe."""
    u = x / w
    if u >= 0.0:
        return 1.0 / (1.0 + math.exp(-u))
    e = math.exp(u)
    return e / (1.0 + e)


@compiled_only
def effective_bulk_modulus(
    p: float, k_liquid: float, air_fraction: float, p_ref: float, polytropic_n: float, p_floor: float
) -> float:
    """Effective bulk modulus of oil with entrained (undissolved) air, Pa.

    A unit volume at ``p_ref`` holds liquid ``1 - x0`` and free air ``x0`` (``x0 = air_fraction``). The air
    follows a polytropic law ``V_g = x0 (p_ref / p)^(1/n)`` and the liquid has constant modulus ``K_l``::

        K_eff = (V_l + V_g) / (V_l / K_l + V_g / (n p)),     V_l = (1 - x0)(1 - (p - p_ref)/K_l) ≈ 1 - x0

    (e.g. Merritt, *Hydraulic Control Systems*, 1967, §2.3; Manring & Fales, *Hydraulic Control Systems*,
    2019, §2.5.) With ``x0 = 0`` this is ``K_l``. The pressure entering the air term is floored smoothly at
    ``p_floor`` so the expression stays finite at and below zero absolute pressure; the pressure state itself
    is kept physical by :func:`cavitation_factor`.
    """
    if air_fraction <= 0.0:
        return k_liquid
    pe = p_floor + softplus(p - p_floor, p_floor)
    vg = air_fraction * (p_ref / pe) ** (1.0 / polytropic_n)
    vl = 1.0 - air_fraction
    return (vl + vg) / (vl / k_liquid + vg / (polytropic_n * pe))


@compiled_only
def cavitation_factor(p: float, net_inflow: float, p_cav: float) -> float:
    """Factor on ``dp/dt`` that keeps an absolute pressure from going below zero (a gaseous-cavitation clamp).

    When a closed volume is being emptied (``net_inflow < 0``) and its pressure approaches zero, the pressure
    can no longer fall: the missing volume is vapour/released gas. The factor ``p⁺/(p⁺ + p_cav)`` with
    ``p⁺ = softplus(p, p_cav)`` lets ``dp/dt`` tend to zero as ``p → 0`` (so ``p`` stays above about
    ``-p_cav``), and is 1 whenever the volume is being filled, so a cavitated volume refills at once.
    At pressures well above ``p_cav`` the factor is ``1 - O(p_cav/p)``: with ``p_cav`` = 2 kPa it costs
    under 1 % of the compressibility at 0.2 MPa and nothing measurable at working pressure.
    """
    if net_inflow >= 0.0:
        return 1.0
    pp = softplus(p, p_cav)
    return pp / (pp + p_cav)


@compiled_only
def volume_pressure_rate(
    p: float, net_inflow: float, volume: float, k_liquid: float, air_fraction: float, p_ref: float,
    polytropic_n: float, p_cav: float,
) -> tuple[float, float]:
    """Continuity of a lumped compressible volume: ``(dp/dt, q_stored)``.

    ``(V / K(p)) dp/dt = q_stored``, ``q_stored = Q_net · c(p, Q_net)`` (Merritt 1967, §2.4), with ``K`` the
    :func:`effective_bulk_modulus` and ``c`` the :func:`cavitation_factor` (the net inflow that the clamp lets
    change the pressure; the rest is the void it creates or fills). One law for the piston chambers (``V`` their
    instantaneous volume) and the circuit's line volumes (``V`` constant).
    """
    k = effective_bulk_modulus(p, k_liquid, air_fraction, p_ref, polytropic_n, p_cav)
    stored = net_inflow * cavitation_factor(p, net_inflow, p_cav)
    return k / volume * stored, stored


@compiled_only
def orifice_flow(dp: float, cd_area: float, rho: float, dp_transition: float) -> float:
    """Turbulent orifice flow with a regularised square root, m³/s (positive in the direction of ``dp``).

    ``Q = C_d A sqrt(2/ρ) · Δp / (Δp² + Δp_t²)^{1/4}``: equals the orifice equation
    ``C_d A sqrt(2|Δp|/ρ) sgn Δp`` for ``|Δp| ≫ Δp_t`` (relative error below ``(Δp_t/Δp)²/4``) and is linear
    (laminar-like, conductance ``C_d A sqrt(2/ρ)/sqrt(Δp_t)``) near zero, so the Jacobian stays finite.
    ``cd_area`` is the product ``C_d · A`` in m².
    """
    return cd_area * math.sqrt(2.0 / rho) * dp / (dp * dp + dp_transition * dp_transition) ** 0.25


@compiled_only
def orifice_conductance_at_zero(cd_area: float, rho: float, dp_transition: float) -> float:
    """Slope ``dQ/dΔp`` of :func:`orifice_flow` at ``Δp = 0``: ``C_d A sqrt(2/ρ)/sqrt(Δp_t)``, m³/(s·Pa)."""
    return cd_area * math.sqrt(2.0 / rho) / math.sqrt(dp_transition)


@compiled_only
def laminar_annulus_conductance(diameter: float, gap: float, length: float, viscosity: float, eccentricity: float) -> float:
    """Leakage conductance of an annular gap (piston in bore), m³/(s·Pa).

    Poiseuille flow through an annulus of mean diameter ``d``, radial clearance ``h`` and length ``L``,
    with relative eccentricity ``ε``: ``Q = π d h³ Δp (1 + 1.5 ε²) / (12 μ L)``
    (Ivantysyn & Ivantysynova, *Hydrostatic Pumps and Motors*, 2001, §5; Merritt 1967, §3.4).
    """
    return math.pi * diameter * gap**3 * (1.0 + 1.5 * eccentricity * eccentricity) / (12.0 * viscosity * length)


@compiled_only
def slipper_conductance(gap: float, r_inner: float, r_outer: float, viscosity: float) -> float:
    """Leakage conductance of a hydrostatic slipper (radial flow across a flat annular land), m³/(s·Pa).

    ``Q = π h³ Δp / (6 μ ln(r_o / r_i))`` (Ivantysyn & Ivantysynova 2001, §5; Manring & Fales 2019, §6).
    """
    return math.pi * gap**3 / (6.0 * viscosity * math.log(r_outer / r_inner))


@compiled_only
def smooth_ramp(x: float, w: float) -> float:
    """C¹ ramp with compact support: ``0`` for ``x ≤ 0``, ``x²/(2w)`` for ``0 < x < w``, ``x - w/2`` beyond.

    Unlike :func:`softplus` it is *exactly* zero for ``x ≤ 0`` (a closed valve passes nothing); the corner is
    rounded over ``[0, w]``, and beyond it the ramp runs ``w/2`` behind ``max(x, 0)``.
    """
    if x <= 0.0:
        return 0.0
    if x < w:
        return 0.5 * x * x / w
    return x - 0.5 * w


@compiled_only
def smooth_valve_flow(dp: float, p_crack: float, gain: float, width: float) -> float:
    """Pressure-relief or check valve: ``Q = G · r(Δp - p_crack, w)``, m³/s (``≥ 0``), ``r`` = :func:`smooth_ramp`.

    The flow is exactly zero for ``Δp ≤ p_crack`` (closed, including reverse bias) and opens smoothly (C¹) over
    the band ``p_crack < Δp < p_crack + w``, where the gradient grows linearly from 0 to the pressure-flow
    gradient ``G`` (m³/(s·Pa), the rated flow over the override pressure); beyond the band
    ``Q = G (Δp - p_crack - w/2)``. A check valve is the same with ``p_crack = 0``. (Linear poppet
    characteristic with a quadratic opening band: Merritt, *Hydraulic Control Systems*, 1967, §3.5;
    Jelali & Kroll, *Hydraulic Servo-systems*, 2003, §4.)
    """
    return gain * smooth_ramp(dp - p_crack, width)


@kernel
def smooth_step(x: float, width: float) -> float:
    """C¹ step: 0 for ``x <= 0``, ``3u² - 2u³`` with ``u = x / width`` on (0, 1), 1 beyond."""
    if x <= 0.0:
        return 0.0
    if x >= width:
        return 1.0
    v = x / width
    return v * v * (3.0 - 2.0 * v)


# ------------------------------------------------------------------------------------------------------------
# Derivatives (hand-derived from the functions above; used by the blocks' analytic Jacobians, tested against
# finite differences in tests/test_jacobians.py)


@compiled_only
def smooth_ramp_slope(x: float, w: float) -> float:
    """``d/dx`` :func:`smooth_ramp`: 0 for ``x ≤ 0``, ``x/w`` on ``(0, w)``, 1 beyond."""
    if x <= 0.0:
        return 0.0
    if x < w:
        return x / w
    return 1.0


@kernel
def smooth_step_slope(x, width):
    """``d/dx`` :func:`smooth_step`: ``6 u (1 - u) / width`` on (0, 1), 0 elsewhere."""
    if x <= 0.0 or x >= width:
        return 0.0
    v = x / width
    return 6.0 * v * (1.0 - v) / width


@compiled_only
def orifice_flow_slopes(dp: float, cd_area: float, rho: float, dp_transition: float) -> tuple[float, float]:
    """``(∂Q/∂Δp, ∂Q/∂(C_d A))`` of :func:`orifice_flow`: with ``S = Δp² + Δp_t²``,
    ``∂Q/∂Δp = C_d A sqrt(2/ρ) S^{-1/4} (1 - Δp²/(2S))`` and ``∂Q/∂(C_d A) = sqrt(2/ρ) Δp S^{-1/4}``."""
    s = dp * dp + dp_transition * dp_transition
    g = math.sqrt(2.0 / rho) / math.sqrt(math.sqrt(s))
    return cd_area * g * (1.0 - 0.5 * dp * dp / s), g * dp


@compiled_only
def effective_bulk_modulus_slope(
    p: float, k_liquid: float, air_fraction: float, p_ref: float, polytropic_n: float, p_floor: float
) -> tuple[float, float]:
    """``(K_eff, dK_eff/dp)`` of :func:`effective_bulk_modulus`: with ``N = V_l + V_g``,
    ``D = V_l/K_l + V_g/(n p_e)``, ``dV_g/dp_e = -V_g/(n p_e)``, ``dD/dp_e = -V_g (1 + 1/n)/(n p_e²)`` and
    ``dp_e/dp = σ((p - p_floor)/p_floor)`` (the logistic :func:`sigmoid`)."""
    if air_fraction <= 0.0:
        return k_liquid, 0.0
    pe = p_floor + softplus(p - p_floor, p_floor)
    dpe = sigmoid(p - p_floor, p_floor)
    vg = air_fraction * (p_ref / pe) ** (1.0 / polytropic_n)
    vl = 1.0 - air_fraction
    num = vl + vg
    den = vl / k_liquid + vg / (polytropic_n * pe)
    dnum = -vg / (polytropic_n * pe)
    dden = -vg * (1.0 + 1.0 / polytropic_n) / (polytropic_n * pe * pe)
    return num / den, (dnum * den - num * dden) / (den * den) * dpe


@compiled_only
def cavitation_factor_slope(p: float, net_inflow: float, p_cav: float) -> tuple[float, float]:
    """``(c, dc/dp)`` of :func:`cavitation_factor` (``c`` does not vary with the inflow on either side of 0; the
    rate ``c · Q`` is continuous there): ``dc/dp = p_cav σ(p/p_cav)/(p⁺ + p_cav)²`` when emptying, else 0."""
    if net_inflow >= 0.0:
        return 1.0, 0.0
    pp = softplus(p, p_cav)
    return pp / (pp + p_cav), p_cav * sigmoid(p, p_cav) / ((pp + p_cav) * (pp + p_cav))
