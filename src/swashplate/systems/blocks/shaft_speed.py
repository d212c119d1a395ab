"""The pump's shaft speed and its acceleration: constant, or a linear table (parameter tail: times, speeds)."""

from __future__ import annotations

import numpy as np

from ...compile import kernel
from ..block import Block, Layout, Param, Var
from ..signals import interp_with_slope

__all__ = ["SHAFT_SPEED", "shaft_speed"]


SPEED_LAYOUT = Layout(
    "shaft_speed",
    outputs=(Var("speed", "rad/s"), Var("acceleration", "rad/s^2")),
    params=(Param("table", "1"), Param("speed", "rad/s"), Param("n", "1")),
)
XS, US, YS, PS = SPEED_LAYOUT.indices()
_NS = len(SPEED_LAYOUT.params)


@kernel
def speed_out(t, x, u, p, y):
    if p[PS.table] == 0.0:
        y[YS.speed] = p[PS.speed]
        y[YS.acceleration] = 0.0
        return
    n = int(p[PS.n])
    w, a = interp_with_slope(t, p[_NS:_NS + n], p[_NS + n:_NS + 2 * n])
    y[YS.speed] = w
    y[YS.acceleration] = a


SHAFT_SPEED = SPEED_LAYOUT.spec(speed_out, feedthrough=False, doc="Shaft speed: constant or a linear table.",
                                autonomous=lambda p: p[PS.table] == 0.0)  # constant: the same at every t


def shaft_speed(speed_rad_s: float, table_time_s=None, table_speed_rad_s=None, name: str = "shaft") -> Block:
    """Constant shaft speed, or (with a table) the table interpolated linearly."""
    tt = np.zeros(0) if table_time_s is None else np.asarray(table_time_s, float)
    tv = np.zeros(0) if table_speed_rad_s is None else np.asarray(table_speed_rad_s, float)
    head = SPEED_LAYOUT.pack(table=1.0 if tt.size else 0.0, speed=speed_rad_s, n=tt.size)
    return Block(name, SHAFT_SPEED, np.concatenate([head, tt, tv]))
