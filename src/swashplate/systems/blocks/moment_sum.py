"""The moments on the swash plate summed: ``M = M_ext + M_lumped + M_pump`` and their force on the nut
``F = gamma'(x) M`` (paper Eq 10's right-hand side; the plate: :mod:`~swashplate.systems.blocks.swash_plate`)."""

from __future__ import annotations

from ...compile import kernel
from ..block import Block, Layout, Var

__all__ = ["MOMENT_SUM", "moment_sum"]

SUM_LAYOUT = Layout(
    "moment_sum",
    inputs=(Var("external", "N*m"), Var("pump", "N*m"), Var("lumped", "N*m"), Var("lever_gain", "rad/m")),
    outputs=(Var("moment", "N*m"), Var("force", "N")),
)
XS, US, YS, PS = SUM_LAYOUT.indices()


@kernel
def sum_out(t, x, u, p, y):
    m = u[US.external] + u[US.lumped] + u[US.pump]
    y[YS.moment] = m
    y[YS.force] = u[US.lever_gain] * m


@kernel
def sum_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """Hand-derived (linear in the moments): dM/dM_k = 1, dF/dM_k = gamma', dF/dgamma' = M."""
    g = u[US.lever_gain]
    dydu[YS.moment, US.external] = 1.0
    dydu[YS.moment, US.pump] = 1.0
    dydu[YS.moment, US.lumped] = 1.0
    dydu[YS.force, US.external] = g
    dydu[YS.force, US.pump] = g
    dydu[YS.force, US.lumped] = g
    dydu[YS.force, US.lever_gain] = u[US.external] + u[US.lumped] + u[US.pump]


MOMENT_SUM = SUM_LAYOUT.spec(sum_out, doc="M = M_ext + M_lumped + M_pump; its force on the nut gamma'(x) M.",
                             jacobian=sum_jacobian)


def moment_sum(name: str = "moments") -> Block:
    return Block(name, MOMENT_SUM, SUM_LAYOUT.pack())
