"""``charge_pump``: a fixed-displacement pump on the shaft, ``q = D ω / 2π`` from a (inlet) to b.

Its input ``speed`` (rad/s) is the pump's shaft speed (``shaft.speed``); Hopsan's ``HydraulicFixedDisplacementPump``.
"""

from __future__ import annotations

import math

from ....compile import kernel
from ...block import Layout, Var
from ._element import Element, Field, block_params
from ._ports import FLOW, PORTS_IN, set_flow

__all__ = ["FIELDS", "ELEMENT", "CHARGE_PUMP"]

FIELDS = (
    Field("displacement_m3_per_rev", "m^3", "displacement D per revolution",
          "A4VG charge pumps: 20-30 % of the main pump's displacement", lo_open=True,
          ranges=(1e-8, 1e-6, 1e-3, 1e-2), param="displacement"),
)

_CHARGE = Layout("charge_pump", inputs=(*PORTS_IN, Var("speed", "rad/s")), outputs=FLOW, params=block_params(FIELDS))


@kernel
def charge_out(t, x, u, p, y):
    set_flow(y, p[0] * u[2] / (2.0 * math.pi))


@kernel
def charge_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """``∂q/∂ω = D / 2π``."""
    g = p[0] / (2.0 * math.pi)
    dydu[0, 2] = g
    dydu[1, 2] = -g
    dydu[2, 2] = g


CHARGE_PUMP = _CHARGE.spec(charge_out, doc=__doc__, jacobian=charge_jacobian)

ELEMENT = Element("charge_pump", "fixed displacement on the shaft: q = D omega / 2 pi from a (inlet) to b", FIELDS,
                  CHARGE_PUMP, ports=("a", "b"), inputs_from=(("speed", "shaft.speed"),))
