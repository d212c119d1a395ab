"""Dahl friction on the nut's guideway (Dahl 1968; Olsson et al. 1998 §3.2), the LuGre model without Stribeck or
damping: ``z' = v - sigma_0 |v| z / F_c``, ``F = sigma_0 z + sigma_2 v``. The interface of
:mod:`~swashplate.systems.blocks.lugre_nut` (:data:`~swashplate.systems.blocks.lugre_nut.NUT_IO`): swapping one
for the other is one line in a composition.
"""

from __future__ import annotations

from ...compile import kernel
from ...physics.friction import dahl_state_rate
from ..block import Block, Layout, from_section
from .lugre_nut import NUT_IO

__all__ = ["DAHL_NUT", "dahl_nut"]

DAHL_LAYOUT = Layout(
    "dahl_nut",
    **NUT_IO,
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



def dahl_nut(params, name: str = "nut", **values) -> Block:
    return Block(name, DAHL_NUT, DAHL_LAYOUT.pack(params, **values))
