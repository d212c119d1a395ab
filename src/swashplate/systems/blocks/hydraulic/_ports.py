"""What the two-port elements share: their port inputs and flow outputs, and the kernels that fill them.

An element between nodes ``a`` and ``b`` reads the node pressures ``p_a``, ``p_b`` and gives ``flow`` (from a to
b) and the inflows ``into_a = -flow``, ``into_b = flow`` of the two nodes; its Jacobian's rows follow the same
pattern (:func:`set_slopes`).
"""

from __future__ import annotations

from ....compile import kernel
from ...block import Var

__all__ = ["FLOW", "PORTS_IN", "set_flow", "set_slopes"]

FLOW = (Var("flow", "m^3/s"), Var("into_a", "m^3/s"), Var("into_b", "m^3/s"))
PORTS_IN = (Var("p_a", "Pa"), Var("p_b", "Pa"))


@kernel
def set_flow(y, q):
    y[0] = q
    y[1] = -q
    y[2] = q


@kernel
def set_slopes(dydu, g_a, g_b):
    """Rows of ``(flow, into_a, into_b) = (q, -q, q)`` for ``∂q/∂p_a = g_a``, ``∂q/∂p_b = g_b``."""
    dydu[0, 0] = g_a
    dydu[0, 1] = g_b
    dydu[1, 0] = -g_a
    dydu[1, 1] = -g_b
    dydu[2, 0] = g_a
    dydu[2, 1] = g_b
