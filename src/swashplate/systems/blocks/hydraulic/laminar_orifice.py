"""``laminar_orifice``: ``q = G (p_a - p_b)``, Hopsan's ``HydraulicLaminarOrifice``."""

from __future__ import annotations

from ....compile import kernel
from ...block import Layout
from ._element import Element, Field, block_params
from ._ports import FLOW, PORTS_IN, set_flow, set_slopes

__all__ = ["FIELDS", "ELEMENT", "LAMINAR_ORIFICE"]

FIELDS = (
    Field("conductance_m3_s_per_pa", "m^3/(s*Pa)", "conductance G", "Hagen-Poiseuille: G = pi d^4 / (128 mu l)",
          lo_open=True, ranges=(1e-15, 1e-13, 1e-4, 1e-2), param="conductance"),
)

_LAMINAR = Layout("laminar_orifice", inputs=PORTS_IN, outputs=FLOW, params=block_params(FIELDS))


@kernel
def laminar_out(t, x, u, p, y):
    set_flow(y, p[0] * (u[0] - u[1]))


@kernel
def laminar_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """``∂q/∂p_a = G = -∂q/∂p_b``."""
    set_slopes(dydu, p[0], -p[0])


LAMINAR_ORIFICE = _LAMINAR.spec(laminar_out, doc=__doc__, jacobian=laminar_jacobian)

ELEMENT = Element("laminar_orifice", "q = G (p_a - p_b)", FIELDS, LAMINAR_ORIFICE, ports=("a", "b"))
