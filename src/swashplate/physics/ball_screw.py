"""Ball screw stiffness chain and the preloaded double nut (paper Eqs 5-8, model-spec §1.3).

Linear part of the chain, with B the distance from the fixed bearing to the nut centre (it changes with the
nut position x: B = B_0 + x):

    K_theta = G J_p / B = G pi d^4 / (32 B)                                (Eq 7, torsion of the shaft)
    K_s     = pi d_r^2 E / (4 B)                                            (Eq 8, axial shaft stiffness)
    1/K_lin = K1^2 / K_theta + 1/K_s                                        (Eq 6 without the nut term)

The nut: the paper's K_N = 0.8 K (F_pre / (0.1 C))^(1/3) (Eq 8; the HIWIN catalogue's nut rigidity law) is
the zero-load stiffness of two Hertzian ball contacts preloaded against each other. Model each half as
F = c delta^(3/2). With preload F_pre both halves sit at delta_0 = (F_pre / c)^(2/3); an external load F
moves the nut by s relative to the screw:

    F(s) = c [ (delta_0 + s)_+^(3/2) - (delta_0 - s)_+^(3/2) ]
    k(0) = 3 c^(2/3) F_pre^(1/3)         = 0.8 K (F_pre / (0.1 C))^(1/3)   fixes c from the catalogue
    one half unloads at s = delta_0, i.e. at F = 2^(3/2) F_pre ~ 2.83 F_pre (the catalogue's
    disengagement load); beyond it the stiffness is one half's, 1.5 c (delta_0 + s)^(1/2).

F_pre = F_pre,0 + F_pzt: a mechanical base preload plus the piezo stack's force (model-spec §1.3: with F_pzt
alone, zero piezo force would mean zero stiffness, which no double nut has).

The whole chain is a linear spring K_lin(B) in series with the nonlinear nut: for a total elastic deflection
u = K1 theta1 - x, the force solves K_lin (u - s) = F(s) (monotone in s, solved by safeguarded Newton).
"""

from __future__ import annotations

import math

from ..compile import compiled_only

__all__ = [
    "torsional_stiffness",
    "axial_shaft_stiffness",
    "linear_chain_stiffness",
    "catalogue_nut_stiffness",
    "hertz_constant",
    "double_nut_force",
    "double_nut_stiffness",
    "disengagement_load",
    "chain_force",
    "series_stiffness",
]


@compiled_only
def torsional_stiffness(shear_modulus_pa, nominal_diameter_m, bearing_to_nut_m):
    """K_theta = G pi d^4 / (32 B), N*m/rad  (Eq 7)."""
    return shear_modulus_pa * math.pi * nominal_diameter_m**4 / (32.0 * bearing_to_nut_m)


@compiled_only
def axial_shaft_stiffness(youngs_modulus_pa, root_diameter_m, bearing_to_nut_m):
    """K_s = pi d_r^2 E / (4 B), N/m  (Eq 8)."""
    return math.pi * root_diameter_m**2 * youngs_modulus_pa / (4.0 * bearing_to_nut_m)


@compiled_only
def linear_chain_stiffness(k1_m_per_rad, k_theta, k_s):
    """1/K_lin = K1^2/K_theta + 1/K_s (Eq 6 without the nut's contact compliance), N/m."""
    return 1.0 / (k1_m_per_rad * k1_m_per_rad / k_theta + 1.0 / k_s)


@compiled_only
def catalogue_nut_stiffness(catalogue_rigidity_n_per_m, dynamic_load_rating_n, preload_n):
    """K_N = 0.8 K (F_pre / (0.1 C))^(1/3), N/m  (Eq 8, HIWIN nut rigidity law)."""
    return 0.8 * catalogue_rigidity_n_per_m * (preload_n / (0.1 * dynamic_load_rating_n)) ** (1.0 / 3.0)


@compiled_only
def hertz_constant(catalogue_rigidity_n_per_m, dynamic_load_rating_n):
    """c of F = c delta^(3/2) per nut half, from 3 c^(2/3) F^(1/3) = 0.8 K (F / (0.1 C))^(1/3), N/m^1.5."""
    c23 = 0.8 * catalogue_rigidity_n_per_m / (3.0 * (0.1 * dynamic_load_rating_n) ** (1.0 / 3.0))
    return c23**1.5


@compiled_only
def _pos15(x):
    return x * math.sqrt(x) if x > 0.0 else 0.0


@compiled_only
def double_nut_force(s_m, preload_n, hertz_c):
    """F(s) = c [(delta0 + s)_+^1.5 - (delta0 - s)_+^1.5], delta0 = (F_pre / c)^(2/3)  (N)."""
    d0 = (preload_n / hertz_c) ** (2.0 / 3.0)
    return hertz_c * (_pos15(d0 + s_m) - _pos15(d0 - s_m))


@compiled_only
def double_nut_stiffness(s_m, preload_n, hertz_c):
    """dF/ds = 1.5 c [(delta0 + s)_+^0.5 + (delta0 - s)_+^0.5]  (N/m)."""
    d0 = (preload_n / hertz_c) ** (2.0 / 3.0)
    a = d0 + s_m
    b = d0 - s_m
    return 1.5 * hertz_c * ((math.sqrt(a) if a > 0.0 else 0.0) + (math.sqrt(b) if b > 0.0 else 0.0))


@compiled_only
def disengagement_load(preload_n):
    """External load at which one nut half unloads: 2^(3/2) F_pre."""
    return 2.0**1.5 * preload_n


@compiled_only
def chain_force(u_m, k_lin, preload_n, hertz_c):
    """Elastic force of the chain for total deflection u: solve K_lin (u - s) = F_nut(s).

    Returns (force_n, nut_deflection_s_m, tangent_stiffness_n_per_m). r(s) = K_lin(u - s) - F(s) is strictly
    decreasing with r(0) = K_lin u and r(u) = -F(u), so the root lies between 0 and u: safeguarded Newton.
    """
    if u_m == 0.0:
        kn = double_nut_stiffness(0.0, preload_n, hertz_c)
        return 0.0, 0.0, k_lin * kn / (k_lin + kn)
    lo = min(0.0, u_m)
    hi = max(0.0, u_m)
    kn0 = double_nut_stiffness(0.0, preload_n, hertz_c)
    s = u_m * k_lin / (k_lin + kn0)
    for _ in range(60):
        f = double_nut_force(s, preload_n, hertz_c)
        r = k_lin * (u_m - s) - f
        if r > 0.0:
            lo = s
        else:
            hi = s
        kn = double_nut_stiffness(s, preload_n, hertz_c)
        step = r / (k_lin + kn)
        s_new = s + step
        if s_new <= lo or s_new >= hi:
            s_new = 0.5 * (lo + hi)
        if abs(s_new - s) <= 1e-15 + 1e-13 * abs(s):
            s = s_new
            break
        s = s_new
    kn = double_nut_stiffness(s, preload_n, hertz_c)
    return k_lin * (u_m - s), s, k_lin * kn / (k_lin + kn)


@compiled_only
def series_stiffness(k1_m_per_rad, k_theta, k_s, k_nut):
    """1/K_T = K1^2/K_theta + 1/K_s + 1/K_N  (Eqs 6 and 8), N/m."""
    return 1.0 / (k1_m_per_rad * k1_m_per_rad / k_theta + 1.0 / k_s + 1.0 / k_nut)
