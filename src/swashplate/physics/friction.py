"""LuGre friction between the nut assembly and its guideway (paper Eqs 14-16, model-spec §1.5).

    F_f  = sigma0 z + sigma1 dz/dt + sigma2 v                         (Eq 14)
    dz/dt = v - sigma0 |v| z / g(v)                                    (Eq 15, sigma0 restored)
    g(v) = F_c + (F_s - F_c) exp(-(v / v_s)^2)                         (Eq 16)

Canudas de Wit, Olsson, Astrom & Lischinsky, "A new model for control of systems with friction",
IEEE TAC 40(3), 1995. The paper's Eq 15 omits sigma0; with g in newtons it must be there.
Steady sliding (dz/dt = 0): z = g(v) sgn(v) / sigma0 and F_f = g(v) sgn(v) + sigma2 v. |z| <= F_s / sigma0 when
z starts inside that bound.
"""

from __future__ import annotations

import math

import numpy as np

from ..compile import compiled_only

__all__ = ["gaussian", "stribeck", "lugre_state_rate", "lugre_force", "lugre_steady_force", "dahl_state_rate"]


#: ``exp(-x)`` is exactly 0.0 in double precision for every ``x`` above this (the smallest subnormal is
#: ``exp(-744.44)``); libm takes a slow underflow path (errno) there, which a moving nut (``|v| >> v_s``) hits on
#: almost every right-hand side
EXP_ZERO_BEYOND = 746.0


@compiled_only
def gaussian(r):
    """``exp(-r^2)``, the same number as ``math.exp(-r * r)`` to the last bit (NaN for NaN), without libm's underflow
    path."""
    rr = r * r
    return 0.0 if rr >= EXP_ZERO_BEYOND else math.exp(-rr)  # NaN: exp's NaN


@compiled_only
def stribeck(v, coulomb_n, static_n, stribeck_velocity_m_s):
    """g(v) = F_c + (F_s - F_c) exp(-(v / v_s)^2)  (Eq 16)."""
    r = v / stribeck_velocity_m_s
    return coulomb_n + (static_n - coulomb_n) * gaussian(r)


@compiled_only
def lugre_state_rate(v, z, sigma0, coulomb_n, static_n, stribeck_velocity_m_s):
    """dz/dt = v - sigma0 |v| z / g(v)  (Eq 15)."""
    return v - sigma0 * abs(v) * z / stribeck(v, coulomb_n, static_n, stribeck_velocity_m_s)


@compiled_only
def lugre_force(v, z, zdot, sigma0, sigma1, sigma2):
    """F_f = sigma0 z + sigma1 dz/dt + sigma2 v  (Eq 14)."""
    return sigma0 * z + sigma1 * zdot + sigma2 * v


@compiled_only
def dahl_state_rate(v, z, sigma0, coulomb_n):
    """Dahl model (Dahl 1968; Olsson et al., Eur. J. Control 4, 1998, §3.2): dz/dt = v - sigma0 |v| z / F_c,
    F = sigma0 z (+ sigma2 v). Steady sliding: F = F_c sgn(v); no Stribeck effect, no stiction peak."""
    return v - sigma0 * abs(v) * z / coulomb_n


def lugre_steady_force(v, coulomb_n, static_n, stribeck_velocity_m_s, sigma2):
    """Closed-form steady sliding force g(v) sgn(v) + sigma2 v (vectorised over v)."""
    v = np.asarray(v, dtype=float)
    g = coulomb_n + (static_n - coulomb_n) * np.exp(-((v / stribeck_velocity_m_s) ** 2))
    return g * np.sign(v) + sigma2 * v
