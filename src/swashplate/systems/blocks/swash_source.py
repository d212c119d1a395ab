"""The swash angle of the pump alone, with its rate and acceleration: a
:class:`~swashplate.systems.pump_inputs.SwashInput` as outputs ``angle``, ``rate``, ``acceleration``: constant;
cosine ramp ``g0 + (g1 - g0)(1 - cos(pi s))/2``, ``s = (t - t0)/(t1 - t0)``; sine ``g0 + a sin(2 pi f t)``; or a
linear table (rate piecewise constant, acceleration 0). Parameter tail: the table's times, then its angles (``n``
each).

In a model with the mechanism the swash plate block gives the angle and rate instead (acceleration 0: the
pistons' inertia enters through their reflected inertia, see :mod:`~swashplate.systems.blocks.pump_chambers`).
"""

from __future__ import annotations

import math

import numpy as np

from ...compile import kernel
from ..block import Block, Layout, Param, Var
from ..pump_inputs import SWASH_KINDS
from ..signals import interp_with_slope

__all__ = ["SWASH_SOURCE", "swash_source", "swash_value"]


SWASH_LAYOUT = Layout(
    "swash_source",
    outputs=(Var("angle", "rad"), Var("rate", "rad/s"), Var("acceleration", "rad/s^2")),
    params=(Param("kind", "1"), Param("g0", "rad"), Param("g1", "rad"), Param("t0", "s"), Param("t1", "s"),
            Param("n", "1")),
)
XW, UW, YW, PW = SWASH_LAYOUT.indices()
_NW = len(SWASH_LAYOUT.params)


@kernel
def swash_value(t, p):
    """``(gamma, gamma_dot, gamma_ddot)`` at ``t``; for a sine ``g1`` is the amplitude and ``t0`` the frequency."""
    kind = int(p[PW.kind])
    if kind == 0:
        return p[PW.g0], 0.0, 0.0
    if kind == 1:
        t0 = p[PW.t0]
        t1 = p[PW.t1]
        dg = p[PW.g1] - p[PW.g0]
        if t <= t0:
            return p[PW.g0], 0.0, 0.0
        if t >= t1:
            return p[PW.g1], 0.0, 0.0
        d = t1 - t0
        s = (t - t0) / d
        g = p[PW.g0] + dg * 0.5 * (1.0 - math.cos(math.pi * s))
        gd = dg * 0.5 * math.pi / d * math.sin(math.pi * s)
        gdd = dg * 0.5 * (math.pi / d) ** 2 * math.cos(math.pi * s)
        return g, gd, gdd
    if kind == 2:
        w = 2.0 * math.pi * p[PW.t0]
        a = p[PW.g1]
        return p[PW.g0] + a * math.sin(w * t), a * w * math.cos(w * t), -a * w * w * math.sin(w * t)
    n = int(p[PW.n])
    g, gd = interp_with_slope(t, p[_NW:_NW + n], p[_NW + n:_NW + 2 * n])
    return g, gd, 0.0


@kernel
def swash_out(t, x, u, p, y):
    g, gd, gdd = swash_value(t, p)
    y[YW.angle] = g
    y[YW.rate] = gd
    y[YW.acceleration] = gdd


SWASH_SOURCE = SWASH_LAYOUT.spec(swash_out, feedthrough=False, doc="The swash angle of a SwashInput.",
                                 autonomous=lambda p: int(p[PW.kind]) == 0)  # constant: the same at every t


def swash_source(swash, name: str = "swash") -> Block:
    """Source block for a :class:`~swashplate.systems.pump_inputs.SwashInput`."""
    kind = SWASH_KINDS.index(swash.kind)
    if swash.kind == "ramp":
        head = SWASH_LAYOUT.pack(kind=kind, g0=swash.angle_rad, g1=swash.end_angle_rad, t0=swash.start_s,
                                 t1=swash.end_s, n=0)
    elif swash.kind == "sine":
        head = SWASH_LAYOUT.pack(kind=kind, g0=swash.angle_rad, g1=swash.amplitude_rad, t0=swash.frequency_hz,
                                 t1=0.0, n=0)
    else:
        head = SWASH_LAYOUT.pack(kind=kind, g0=swash.angle_rad, g1=0.0, t0=0.0, t1=0.0,
                                 n=len(swash.table_time_s))
    return Block(name, SWASH_SOURCE, np.concatenate([head, np.asarray(swash.table_time_s, float),
                                                     np.asarray(swash.table_angle_rad, float)]))
