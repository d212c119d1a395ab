"""Friction laws on the nut's guideway, as interchangeable blocks (input: nut velocity; output: force).

* :data:`LUGRE_NUT` — LuGre (paper Eqs 14-16, sigma_0 restored in Eq 15, physics/friction.py):
  ``z' = v - sigma_0 |v| z / g(v)``, ``F = sigma_0 z + sigma_1 z' + sigma_2 v``; ``enabled = 0`` turns it off
  (the bristle then relaxes, ``z' = -1000 z``, and the force is zero).
* :data:`DAHL_NUT` — Dahl (Dahl 1968; Olsson et al. 1998 §3.2), the LuGre model without Stribeck or damping:
  ``z' = v - sigma_0 |v| z / F_c``, ``F = sigma_0 z + sigma_2 v``.

Swapping one for the other is one line in a composition (same inputs, outputs and state name).
"""

from __future__ import annotations

from ...compile import kernel
from ...physics.friction import dahl_state_rate, gaussian, lugre_force, lugre_state_rate
from ..block import Block, Layout, Param, Var, from_section

__all__ = ["LUGRE_NUT", "DAHL_NUT", "lugre_nut", "dahl_nut"]

_IO = dict(
    states=(Var("bristle", "m", atol=1e-11),),
    inputs=(Var("velocity", "m/s"),),
    outputs=(Var("force", "N"),),
)
LAYOUT = Layout(
    "lugre_nut",
    **_IO,
    params=(
        *from_section("friction", sigma0="bristle_stiffness_n_per_m", sigma1="bristle_damping_n_s_per_m",
                      sigma2="viscous_n_s_per_m", coulomb="coulomb_n", static="static_n",
                      stribeck_velocity="stribeck_velocity_m_s"),
        Param("enabled", "1", lambda pr: 1.0),
    ),
)
X, U, Y, P = LAYOUT.indices()


@kernel
def _lugre(x, u, p):
    v = u[U.velocity]
    z = x[X.bristle]
    if p[P.enabled] > 0.0:
        dz = lugre_state_rate(v, z, p[P.sigma0], p[P.coulomb], p[P.static], p[P.stribeck_velocity])
        return dz, lugre_force(v, z, dz, p[P.sigma0], p[P.sigma1], p[P.sigma2])
    return -z * 1e3, 0.0


@kernel
def lugre_out(t, x, u, p, y):
    y[Y.force] = _lugre(x, u, p)[1]


@kernel
def lugre_rhs(t, x, u, p, y, dx):
    dx[X.bristle] = _lugre(x, u, p)[0]


@kernel
def lugre_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """Hand-derived from Eqs 14-16: with ``g(v) = F_c + (F_s - F_c) e^{-(v/v_s)^2}``,
    ``dz'/dz = -sigma_0 |v| / g``, ``dz'/dv = 1 - sigma_0 z (sgn(v) g - |v| g') / g^2`` and
    ``F = sigma_0 z + sigma_1 z' + sigma_2 v``; off: ``z' = -1000 z``, ``F = 0``."""
    if p[P.enabled] <= 0.0:
        dfdx[X.bristle, X.bristle] = -1e3
        return
    v = u[U.velocity]
    z = x[X.bristle]
    s0 = p[P.sigma0]
    r = v / p[P.stribeck_velocity]
    e = gaussian(r)
    g = p[P.coulomb] + (p[P.static] - p[P.coulomb]) * e
    g_v = (p[P.static] - p[P.coulomb]) * e * (-2.0 * r / p[P.stribeck_velocity])
    sv = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
    dz_z = -s0 * abs(v) / g
    dz_v = 1.0 - s0 * z * (sv * g - abs(v) * g_v) / (g * g)
    dfdx[X.bristle, X.bristle] = dz_z
    dfdu[X.bristle, U.velocity] = dz_v
    dydx[Y.force, X.bristle] = s0 + p[P.sigma1] * dz_z
    dydu[Y.force, U.velocity] = p[P.sigma1] * dz_v + p[P.sigma2]


LUGRE_NUT = LAYOUT.spec(lugre_out, lugre_rhs, doc="LuGre friction on the nut (Eqs 14-16).", jacobian=lugre_jacobian)

DAHL_LAYOUT = Layout(
    "dahl_nut",
    **_IO,
    params=from_section("friction", sigma0="bristle_stiffness_n_per_m", sigma2="viscous_n_s_per_m", coulomb="coulomb_n"),
)
XD, UD, YD, PD = DAHL_LAYOUT.indices()


@kernel
def dahl_out(t, x, u, p, y):
    y[YD.force] = p[PD.sigma0] * x[XD.bristle] + p[PD.sigma2] * u[UD.velocity]


@kernel
def dahl_rhs(t, x, u, p, y, dx):
    dx[XD.bristle] = dahl_state_rate(u[UD.velocity], x[XD.bristle], p[PD.sigma0], p[PD.coulomb])


@kernel
def dahl_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """Hand-derived: ``dz'/dz = -sigma_0 |v| / F_c``, ``dz'/dv = 1 - sigma_0 sgn(v) z / F_c``,
    ``F = sigma_0 z + sigma_2 v``."""
    v = u[UD.velocity]
    sv = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
    dfdx[XD.bristle, XD.bristle] = -p[PD.sigma0] * abs(v) / p[PD.coulomb]
    dfdu[XD.bristle, UD.velocity] = 1.0 - p[PD.sigma0] * sv * x[XD.bristle] / p[PD.coulomb]
    dydx[YD.force, XD.bristle] = p[PD.sigma0]
    dydu[YD.force, UD.velocity] = p[PD.sigma2]


DAHL_NUT = DAHL_LAYOUT.spec(dahl_out, dahl_rhs, doc="Dahl friction on the nut.", jacobian=dahl_jacobian)


def lugre_nut(params, name: str = "nut", enabled: bool = True, **values) -> Block:
    return Block(name, LUGRE_NUT, LAYOUT.pack(params, enabled=1.0 if enabled else 0.0, **values))


def dahl_nut(params, name: str = "nut", **values) -> Block:
    return Block(name, DAHL_NUT, DAHL_LAYOUT.pack(params, **values))
