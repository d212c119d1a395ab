"""Axial piston pump with z pistons on a swash plate: kinematics, chambers, valve plate, forces, moment.

Conventions (used by every function here and by :mod:`swashplate.systems.models.pump`)
---------------------------------------------------------------------------------
* Shaft angle ``φ`` (rad) increases with rotation; piston ``i = 0..z-1`` sits at ``φ_i = φ + 2π i / z``.
* ``φ_i = 0`` is the outer dead centre (ODC, largest chamber volume for ``γ > 0``), ``φ_i = π`` the inner dead
  centre (IDC). The swash plate tilts about an axis through the shaft axis that lies in the slipper plane and
  points at ``φ = ±π/2``.
* Piston extension out of its bore (towards the plate)::

      x_i = R tan γ cos φ_i                                                        (K1)

  so the chamber volume is ``V_i = V_0 + A x_i`` with ``V_0 = V_dead + A R tan γ_max``: ``V_dead`` is the
  smallest chamber volume (IDC at full displacement) and at ``γ = 0`` every piston sits at mid-stroke.
  For ``γ > 0`` the pistons on ``0 < φ_i < π`` are displacing (port A delivers); for ``γ < 0`` (over centre)
  those on ``π < φ_i < 2π`` are, and port B delivers: the ports are fixed, the lines swap roles.
* Velocity and acceleration, including the swash plate's own motion (``T = tan γ``,
  ``Ṫ = γ̇ sec²γ``, ``T̈ = γ̈ sec²γ + 2 γ̇² sec²γ tan γ``)::

      ẋ_i = R (Ṫ cos φ_i - T ω sin φ_i)                                            (K2)
      ẍ_i = R (T̈ cos φ_i - 2 Ṫ ω sin φ_i - T ω̇ sin φ_i - T ω² cos φ_i)            (K3)

* Force of piston ``i`` on the plate (along the shaft, outwards): ``N_i = (p_i - p_case) A - m ẍ_i``
  (Newton on piston + slipper, mass ``m``).
* Swash moment about the pivot, from virtual work ``δW = Σ N_i δx_i = Σ N_i R cos φ_i sec²γ δγ``::

      M = Σ N_i R cos φ_i / cos²γ  +  M_friction                                      (M1)

  **A positive moment tends to increase γ** (everywhere in this package). A piston at ``φ_i`` crossing a
  dead centre into or out of the high-pressure port changes ``M`` by ``Δp A R cos φ_i / cos²γ``; at the dead
  centres (``cos φ_i = ±1``) that is ``Δp A R / cos²γ`` (≈ 740 N·m at 35 MPa with Table 3's geometry).
* Slipper friction: each slipper is dragged along its path at ``ω R`` with ``f_i = μ N_i⁺ + c_s ω R``. Its
  force lies in the slipper plane, so it has a moment about the pivot only through the offset ``e`` of the
  pivot behind that plane: ``M_friction = -e Σ f_i sin φ_i`` (sign: with ``e > 0`` the drag in the
  delivering half destrokes the pump). It adds ``Σ f_i R`` to the shaft torque.
* Shaft torque (power balance ``T ω = -Σ N_i ẋ_i|_γ̇=0``)::

      T_shaft = Σ N_i R tan γ sin φ_i + Σ f_i R sgn(ω) + c_shaft ω                  (T1)

  whose pressure part averages to ``Δp D / (2π)`` with ``D`` the displacement.

Geometric displacement: ``D = z A · 2 R tan γ_max`` (stroke ``2 R tan γ_max``), the paper's Table 3 gives
111.5 cm³/rev.

Kinematic flow non-uniformity (ideal porting, incompressible, no leakage) — derivation
--------------------------------------------------------------------------------------
Delivered flow ``Q = A R ω tan γ Σ_i max(sin φ_i, 0) = ½ A R ω tan γ Σ_i |sin φ_i|`` (``Σ sin φ_i = 0``
for ``z ≥ 2``); mean ``Q̄ = z A R ω tan γ / π`` (``(1/2π)∫|sin| = 2/π``). Write ``S = Σ_i |sin φ_i|``.

* **odd z**: the angles ``φ_i mod π`` are ``z`` distinct points spaced ``π/z``, so with ``u ∈ [0, π/z)``
  ``S = Σ_{k=0}^{z-1} sin(u + kπ/z) = cos(u - π/2z) / sin(π/2z)`` (sum of sines in arithmetic progression).
  ``S_max = 1/sin(π/2z)`` (at ``u = π/2z``), ``S_min = cos(π/2z)/sin(π/2z)`` (at ``u = 0``), so
  ``δ = (S_max - S_min)/S̄ = (π/z)(1 - cos(π/2z))/sin(π/2z) / 2 = (π/2z) tan(π/4z)``,
  period ``π/z`` in ``φ``: fundamental ``2 z n``.
* **even z**: ``φ_i mod π`` coincide in pairs, ``z/2`` points spaced ``2π/z``; the same sum gives
  ``S = 2 cos(u - π/z)/sin(π/z)``, ``δ = (π/z) tan(π/2z)``, period ``2π/z``: fundamental ``z n``.

z = 9: δ = 1.53 % at 2zn; z = 8: 7.81 % at zn; z = 5: 4.98 % at 2zn. Odd z is why pumps have 7, 9, 11 pistons.

Valve plate opening areas
-------------------------
Port A is centred at ``φ_i = π/2 + δ_t``, port B at ``3π/2 + δ_t`` (``δ_t``: valve-plate timing offset, positive
in the direction of rotation, i.e. high pressure carried past the dead centres). Each port spans the angle
``L_p``; the cylinder's kidney (window) spans ``w``; the bridges between the ports span ``π - L_p`` and the
chamber is closed to both for ``π - L_p - w`` around each dead centre. With ``ψ`` the chamber's angle measured in
the port's frame (port on ``[a, b]``, ``a = π/2 - L_p/2``, ``b = π/2 + L_p/2``) the window/port overlap is::

    o(ψ) = s(ψ + w/2 - a) - s(ψ - w/2 - a) - s(ψ + w/2 - b) + s(ψ - w/2 - b)                  (V1)

with ``s = max(·, 0)``, smoothed by :func:`~swashplate.physics.fluid.smooth_ramp` of width ``ε`` (the stated
port-smoothing width), which is exactly zero for a negative argument: the opening edge's two terms use
``s(·)``, the closing edge's two ``s(· + ε)``, so the chamber starts to open exactly when the window's edge
reaches the port's opening edge and is exactly closed when it leaves the closing edge; each edge's opening
runs ``ε/2`` behind (opening) or ahead of (closing) the sharp-edged one and is rounded over ``ε``. At
line-to-line timing (``L_p + w = π``) the overlap with both ports is therefore exactly zero at the dead centres
(``softplus`` edges would leave both ports open there, short-circuiting A to B). The
kidney area is ``A_w o/w``. A triangular (V) relief groove of length ``L_g`` before the opening edge ``a``
(cut with depth and width growing linearly from its tip) adds ``a_g (c/L_g)²`` with ``c`` the window edge's
penetration into the groove clamped to ``[0, L_g]`` (``smooth_ramp`` edges), faded out linearly over ``ε`` once the
window's trailing edge has passed the port's opening edge.
A user's own valve plate is a table ``angle_deg, area_suction_m2, area_delivery_m2`` over one revolution of
``φ_i`` (``delivery`` = port A, ``suction`` = port B), interpolated linearly and periodically.
"""

from __future__ import annotations

import math

import numpy as np

from ..compile import compiled_only, kernel
from .fluid import smooth_ramp, smooth_ramp_slope, softplus
from .search import last_at_or_before

__all__ = [
    "piston_area",
    "geometric_displacement",
    "piston_kinematics",
    "chamber_volume",
    "port_area_geometric",
    "port_area_wrapped_slope",
    "port_areas_table_slope",
    "port_areas_geometric",
    "port_areas_table",
    "piston_force",
    "slipper_friction",
    "moment_arm",
    "torque_arm",
    "kinematic_flow",
    "kinematic_ripple",
    "kinematic_ripple_order",
]

TWO_PI = 2.0 * math.pi


def piston_area(diameter_m: float) -> float:
    """Piston area ``A = π d² / 4``, m²."""
    return math.pi * diameter_m**2 / 4.0


def geometric_displacement(z: int, diameter_m: float, pitch_radius_m: float, max_angle_rad: float) -> float:
    """Geometric displacement per revolution ``D = z A 2 R tan γ_max``, m³/rev (Table 3: 111.5 cm³)."""
    return z * piston_area(diameter_m) * 2.0 * pitch_radius_m * math.tan(max_angle_rad)


@compiled_only
def piston_kinematics(
    phi_i: float, omega: float, alpha: float, gamma: float, gdot: float, gddot: float, radius: float
) -> tuple[float, float, float]:
    """Piston extension, velocity and acceleration ``(x, ẋ, ẍ)`` (Eqs K1-K3), m, m/s, m/s².

    ``alpha`` is the shaft angular acceleration ``ω̇``; ``gdot``, ``gddot`` the swash plate rate and
    acceleration.
    """
    c = math.cos(phi_i)
    s = math.sin(phi_i)
    t = math.tan(gamma)
    sec2 = 1.0 + t * t
    td = gdot * sec2
    tdd = gddot * sec2 + 2.0 * gdot * gdot * sec2 * t
    x = radius * t * c
    v = radius * (td * c - t * omega * s)
    a = radius * (tdd * c - 2.0 * td * omega * s - t * alpha * s - t * omega * omega * c)
    return x, v, a


@compiled_only
def chamber_volume(x: float, area: float, v0: float) -> float:
    """Chamber volume ``V = V_0 + A x``, m³ (``V_0 = V_dead + A R tan γ_max``)."""
    return v0 + area * x


@compiled_only
def _wrap_centered(psi: float) -> float:
    """Wrap an angle into ``[-π/2, 3π/2)``, i.e. around a port centred at ``π/2``."""
    return (psi + 0.5 * math.pi) % TWO_PI - 0.5 * math.pi


@compiled_only
def port_area_geometric(
    psi: float,
    port_angle: float,
    window_angle: float,
    window_area: float,
    groove_angle: float,
    groove_area: float,
    eps: float,
) -> float:
    """Opening area of one kidney port centred at ``ψ = π/2`` to a chamber at port-frame angle ``ψ``, m² (V1)."""
    return port_area_wrapped_slope(_wrap_centered(psi), port_angle, window_angle, window_area, groove_angle,
                                   groove_area, eps)[0]


@compiled_only
def port_areas_geometric(
    phi_i: float,
    timing: float,
    port_angle: float,
    window_angle: float,
    window_area: float,
    groove_angle: float,
    groove_area: float,
    eps: float,
) -> tuple[float, float]:
    """Opening areas ``(A_A, A_B)`` of a chamber at shaft angle ``φ_i`` to ports A and B, m²."""
    aa = port_area_geometric(phi_i - timing, port_angle, window_angle, window_area, groove_angle, groove_area, eps)
    ab = port_area_geometric(
        phi_i - timing - math.pi, port_angle, window_angle, window_area, groove_angle, groove_area, eps
    )
    return aa, ab


@kernel
def port_areas_table(phi_i: float, ang: np.ndarray, area_a: np.ndarray, area_b: np.ndarray) -> tuple[float, float]:
    """Opening areas ``(A_A, A_B)`` from a user table over one revolution (periodic linear interpolation).

    ``ang`` (rad) must be strictly increasing within ``[0, 2π)``; ``area_a`` is the delivery (port A) column,
    ``area_b`` the suction (port B) column.
    """
    aa, ab, _, _ = port_areas_table_slope(phi_i, ang, area_a, area_b)
    return aa, ab


@compiled_only
def slipper_friction(n_force: float, omega: float, radius: float, mu: float, viscous: float, width: float) -> float:
    """Drag of one slipper on the swash plate ``f = μ N⁺ + c_s |ω| R``, N, with ``N⁺ = softplus(N, w)``.

    Only a compressive piston force ``N > 0`` presses the slipper on the plate; a tensile one (``N < 0``, the
    slipper held by its retainer) gives no Coulomb friction. ``N⁺`` is smoothed over the width ``w`` N
    (``softplus``: ``w ln 2`` at ``N = 0``, ``w e^{-|N|/w}`` away from it), so the friction is smooth when the
    force changes sign (Manring & Fales, *Hydraulic Control Systems*, 2019, §6; Ivantysyn & Ivantysynova 2001,
    §4).
    """
    return mu * softplus(n_force, width) + viscous * abs(omega) * radius


@compiled_only
def piston_force(p: float, p_case: float, area: float, mass: float, accel: float) -> float:
    """Axial force of a piston on the swash plate ``N = (p - p_case) A - m ẍ``, N (outwards positive)."""
    return (p - p_case) * area - mass * accel


@compiled_only
def moment_arm(phi_i: float, gamma: float, radius: float) -> float:
    """``∂x_i/∂γ = R cos φ_i / cos²γ``: the moment about the pivot per newton of piston force (M1), m."""
    c = math.cos(gamma)
    return radius * math.cos(phi_i) / (c * c)


@compiled_only
def torque_arm(phi_i: float, gamma: float, radius: float) -> float:
    """``-∂x_i/∂φ = R tan γ sin φ_i``: shaft torque per newton of piston force (T1), m."""
    return radius * math.tan(gamma) * math.sin(phi_i)


def kinematic_flow(phi: np.ndarray, z: int, area: float, radius: float, gamma: float, omega: float) -> np.ndarray:
    """Ideal delivered flow ``A R ω tan γ Σ_i max(sin φ_i, 0)`` (positive for γ > 0), m³/s."""
    phi = np.asarray(phi, dtype=float)
    s = np.zeros_like(phi)
    sgn = 1.0 if gamma >= 0 else -1.0
    for i in range(z):
        s += np.maximum(sgn * np.sin(phi + TWO_PI * i / z), 0.0)
    return sgn * area * radius * omega * abs(math.tan(gamma)) * s


def kinematic_ripple(z: int) -> float:
    """Kinematic flow non-uniformity ``(Q_max - Q_min)/Q_mean`` of a z-piston pump (derivation in the module).

    odd z: ``(π/2z) tan(π/4z)``; even z: ``(π/z) tan(π/2z)``.
    """
    if z % 2:
        return math.pi / (2 * z) * math.tan(math.pi / (4 * z))
    return math.pi / z * math.tan(math.pi / (2 * z))


def kinematic_ripple_order(z: int) -> int:
    """Order (multiple of shaft frequency) of the kinematic flow ripple's fundamental: 2z (odd z), z (even)."""
    return 2 * z if z % 2 else z


# ------------------------------------------------------------------------------------------------------------
# Slopes of the valve-plate areas (hand-derived; the chambers' analytic Jacobian uses them)


@compiled_only
def port_area_wrapped_slope(psi: float, port_angle: float, window_angle: float, window_area: float,
                            groove_angle: float, groove_area: float, eps: float) -> tuple[float, float]:
    """``(A, dA/dψ)``: :func:`port_area_geometric` for ``ψ`` already wrapped into ``[-π/2, 3π/2)`` (the chamber
    loop advances the wrapped angle by ``2π/z`` per piston instead of wrapping each one), and its slope (V1
    differentiated edge by edge: ``r'`` of each smoothed ramp, the groove's ``2 a_g c c'/L_g²`` times its fade
    plus its fade's slope ``-1/ε`` inside the fade). Exactly 0 while the window's leading edge (or the groove's
    tip) has not reached the port and once its trailing edge has left it. (A caller using only ``A`` pays for
    nothing else: the slope terms are pure and compiled away.)"""
    a = 0.5 * math.pi - 0.5 * port_angle
    b = 0.5 * math.pi + 0.5 * port_angle
    hw = 0.5 * window_angle
    lead = psi + hw
    grooved = groove_area > 0.0 and groove_angle > 0.0
    if lead <= (a - groove_angle if grooved else a) or psi - hw >= b:
        return 0.0, 0.0
    o = (
        smooth_ramp(lead - a, eps)
        - smooth_ramp(psi - hw - a, eps)
        - smooth_ramp(lead - b + eps, eps)
        + smooth_ramp(psi - hw - b + eps, eps)
    )
    do = (
        smooth_ramp_slope(lead - a, eps)
        - smooth_ramp_slope(psi - hw - a, eps)
        - smooth_ramp_slope(lead - b + eps, eps)
        + smooth_ramp_slope(psi - hw - b + eps, eps)
    )
    area = 0.0
    slope = 0.0
    if o > 0.0:
        area = window_area * o / window_angle
        slope = window_area * do / window_angle
    if grooved:
        c = smooth_ramp(lead - (a - groove_angle), eps) - smooth_ramp(lead - a, eps)
        dc = smooth_ramp_slope(lead - (a - groove_angle), eps) - smooth_ramp_slope(lead - a, eps)
        q = (psi - hw - a) / eps
        fade = 1.0 - min(max(q, 0.0), 1.0)
        dfade = -1.0 / eps if 0.0 < q < 1.0 else 0.0
        area += groove_area * (c / groove_angle) ** 2 * fade
        slope += groove_area * (2.0 * c * dc / (groove_angle * groove_angle) * fade + (c / groove_angle) ** 2 * dfade)
    return area, slope


@kernel
def port_areas_table_slope(phi_i: float, ang: np.ndarray, area_a: np.ndarray, area_b: np.ndarray):
    """``(A_A, A_B, dA_A/dφ, dA_B/dφ)`` of :func:`port_areas_table` (the values and slopes of the linear
    segment ``φ_i`` lies on)."""
    n = ang.shape[0]
    th = phi_i % TWO_PI
    if th < ang[0]:
        th += TWO_PI
    # find k with ang[k] <= th < ang[k+1] (ang[n] = ang[0] + 2π): first guess as if the grid were uniform
    # (exact for the generated tables), then bisection between the bounds the guess gives
    k = 0
    if n > 1:
        k = min(max(int((th - ang[0]) * (n - 1) / (ang[n - 1] - ang[0])), 0), n - 1)
    if not (ang[k] <= th and (k + 1 >= n or th < ang[k + 1])):
        lo, hi = (0, k) if ang[k] > th else (k + 1, n)
        k = last_at_or_before(ang, lo, hi, th)
    k1 = k + 1
    if k1 < n:
        a1 = ang[k1]
        j = k1
    else:
        a1 = ang[0] + TWO_PI
        j = 0
    d = a1 - ang[k]
    f = (th - ang[k]) / d
    sa = (area_a[j] - area_a[k]) / d
    sb = (area_b[j] - area_b[k]) / d
    return area_a[k] + f * (area_a[j] - area_a[k]), area_b[k] + f * (area_b[j] - area_b[k]), sa, sb
