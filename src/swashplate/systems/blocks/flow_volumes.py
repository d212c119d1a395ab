"""Integrated pump flows (a bookkeeping block for mass-conservation checks): the volumes displaced by the pistons,
passed through ports A and B and leaked to the case since the start, m^3."""

from __future__ import annotations

from ...compile import kernel
from ..block import Block, Layout, Var

__all__ = ["FLOW_VOLUMES", "flow_volumes", "VOLUME_ATOL_M3"]

#: Absolute tolerance of an integrated volume, m^3.
VOLUME_ATOL_M3 = 1e-12

_NAMES = ("displaced", "port_a", "port_b", "leakage")
LAYOUT = Layout(
    "flow_volumes",
    states=tuple(Var(n, "m^3", atol=VOLUME_ATOL_M3) for n in _NAMES),
    inputs=tuple(Var(n, "m^3/s") for n in _NAMES),
)
X, U, Y, P = LAYOUT.indices()


@kernel
def volumes_out(t, x, u, p, y):
    pass


@kernel
def volumes_rhs(t, x, u, p, y, dx):
    dx[X.displaced] = u[U.displaced]
    dx[X.port_a] = u[U.port_a]
    dx[X.port_b] = u[U.port_b]
    dx[X.leakage] = u[U.leakage]


FLOW_VOLUMES = LAYOUT.spec(volumes_out, volumes_rhs, feedthrough=False, doc=__doc__)

#: Connections from the chamber block ``pump`` to a flow-volumes block ``volumes``.
CONNECTIONS = ("pump.displacement_flow -> volumes.displaced", "pump.port_a_flow -> volumes.port_a",
               "pump.port_b_flow -> volumes.port_b", "pump.leakage_flow -> volumes.leakage")


def flow_volumes(name: str = "volumes") -> Block:
    return Block(name, FLOW_VOLUMES, LAYOUT.pack())
