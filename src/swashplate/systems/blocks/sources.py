"""Source blocks: a time signal (:mod:`swashplate.systems.signals`) as a block output.

Parameter vector: the declared ``kind``, four coefficients and the table length ``n``, then the tail
``t_1..t_n, v_1..v_n`` (so a longer table is a longer vector, never a new kernel).
"""

from __future__ import annotations

from functools import cache

import numpy as np

from ...compile import kernel
from ..block import Block, Layout, Param, Var
from ..signals import HOLD, Signal, eval_signal

__all__ = ["SIGNAL", "signal_source"]


@kernel
def _signal_out(t, x, u, p, y):
    n = int(p[5])
    y[0] = eval_signal(int(p[0]), p[1:5], p[6:6 + n], p[6 + n:6 + 2 * n], t)


@cache
def _spec(unit: str):
    """The source spec for signals in ``unit`` (one object per unit: a system's shape is recognised by its specs)."""
    layout = Layout(
        "signal",
        outputs=(Var("value", unit),),
        params=(Param("kind", "1"), Param("c0", unit), Param("c1", unit), Param("c2", "Hz"), Param("c3", "s"),
                Param("n", "1")),
    )
    return layout.spec(_signal_out, feedthrough=False, doc="A time signal: hold / linear table / sine (systems/signals.py).",
                       autonomous=_held)


def _held(p) -> bool:
    """A held table (steps) is constant between its breakpoints; a linear table or a sine changes with ``t``."""
    return int(p[0]) == HOLD


SIGNAL = _spec("1")


def signal_source(name: str, signal: Signal, unit: str = "1") -> Block:
    """A source block named ``name`` whose output ``value`` is ``signal(t)``."""
    tt = np.asarray(signal.t_table, dtype=float)
    tv = np.asarray(signal.v_table, dtype=float)
    head = np.array([float(signal.kind), *np.asarray(signal.coef, dtype=float), float(tt.size)])
    return Block(name, _spec(unit), np.concatenate([head, tt, tv]))
