"""LuGre friction on the nut's guideway (input: nut velocity; output: force), paper Eqs 14-16 (sigma_0 restored in
Eq 15, physics/friction.py): ``z' = v - sigma_0 |v| z / g(v)``, ``F = sigma_0 z + sigma_1 z' + sigma_2 v``;
``enabled = 0`` turns it off (the bristle then relaxes, ``z' = -1000 z``, and the force is zero).

Its interface (:data:`NUT_IO`: state ``bristle``, input ``velocity``, output ``force``) is that of every friction
law on the nut, so :mod:`~swashplate.systems.blocks.dahl_nut` swaps in with one line of a composition.
"""

from __future__ import annotations

from ...compile import kernel
from ...physics.friction import gaussian, lugre_force, lugre_state_rate
from ..block import Block, Layout, Param, Var, from_section

__all__ = ["LUGRE_NUT", "NUT_IO", "lugre_nut"]

#: The states, inputs and outputs of a friction law on the nut.
NUT_IO = dict(
    states=(Var("bristle", "m", atol=1e-11),),
    inputs=(Var("velocity", "m/s"),),
    outputs=(Var("force", "N"),),
)
LAYOUT = Layout(
    "lugre_nut",
    **NUT_IO,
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

def lugre_nut(params, name: str = "nut", enabled: bool = True, **values) -> Block:
    return Block(name, LUGRE_NUT, LAYOUT.pack(params, enabled=1.0 if enabled else 0.0, **values))
