"""``tank``: a node at a constant pressure (any flow in or out), Hopsan's ``HydraulicPressureSourceC``."""

from __future__ import annotations

from ....compile import kernel
from ...block import Layout, Var
from ._element import Element, Field, block_params

__all__ = ["FIELDS", "ELEMENT", "TANK"]

FIELDS = (
    Field("pressure_pa", "Pa", "tank pressure", "0: gauge pressures, as in Hopsan", ranges=(0.0, 0.0, 5e7, 1e8),
          param="pressure", setting=True),
)

_TANK = Layout("tank", outputs=(Var("pressure", "Pa"),), params=block_params(FIELDS))


@kernel
def tank_out(t, x, u, p, y):
    y[0] = p[0]


TANK = _TANK.spec(tank_out, feedthrough=False, doc=__doc__)

ELEMENT = Element("tank", "constant-pressure tank (a node)", FIELDS, TANK, node=True)
