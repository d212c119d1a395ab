"""Time-dependent inputs evaluated inside compiled right-hand sides.

A signal is (kind, coef[4], t_table, v_table):
* HOLD: zero-order hold on the table (value v[k] from t[k] on; before t[0]: v[0]). Steps and step sequences;
  the table times are discontinuities, where the solver layer restarts the integration.
* LINEAR: linear interpolation on the table, held constant outside it (recorded traces).
* SINE: coef[0] + coef[1] sin(2 pi coef[2] (t - coef[3])) for t >= coef[3], coef[0] before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..compile import kernel
from ..physics.search import last_at_or_before

__all__ = ["HOLD", "LINEAR", "SINE", "Signal", "eval_signal", "table_segment", "interp_with_slope"]

HOLD = 0
LINEAR = 1
SINE = 2


@kernel
def eval_signal(kind, coef, tt, tv, t):
    """Value of the signal at time t (see the module docstring)."""
    if kind == SINE:
        if t < coef[3]:
            return coef[0]
        return coef[0] + coef[1] * math.sin(2.0 * math.pi * coef[2] * (t - coef[3]))
    k = table_segment(tt, t)
    if k < 0:
        return tv[0]
    if k == tt.shape[0] - 1 or kind == HOLD:
        return tv[k]
    w = (t - tt[k]) / (tt[k + 1] - tt[k])
    return tv[k] + w * (tv[k + 1] - tv[k])


@kernel
def table_segment(tt, t):
    """The table search (every tabulated input uses it): k with tt[k] <= t < tt[k + 1]; -1 at or before the
    first time, n - 1 at or after the last (the value is held there): ``np.searchsorted(tt, t, side="right") - 1``
    by :func:`~swashplate.physics.search.last_at_or_before`."""
    n = tt.shape[0]
    if t <= tt[0]:
        return -1
    if t >= tt[n - 1]:
        return n - 1
    return last_at_or_before(tt, 0, n - 1, t)


@kernel
def interp_with_slope(t, tt, vv):
    """Linear interpolation value and slope, held constant (slope 0) outside the table."""
    k = table_segment(tt, t)
    if k < 0:
        return vv[0], 0.0
    if k == tt.shape[0] - 1:
        return vv[k], 0.0
    s = (vv[k + 1] - vv[k]) / (tt[k + 1] - tt[k])
    return vv[k] + s * (t - tt[k]), s



@dataclass(frozen=True)
class Signal:
    """A scalar input signal in SI units."""

    kind: int
    coef: np.ndarray
    t_table: np.ndarray
    v_table: np.ndarray

    @staticmethod
    def constant(value: float) -> Signal:
        return Signal(HOLD, np.zeros(4), np.array([0.0]), np.array([float(value)]))

    @staticmethod
    def steps(times_s, values) -> Signal:
        """Piecewise constant: ``values[k]`` from ``times_s[k]`` on (``values[0]`` before)."""
        t = np.asarray(times_s, dtype=float)
        v = np.asarray(values, dtype=float)
        return Signal(HOLD, np.zeros(4), t, v)

    @staticmethod
    def table(times_s, values) -> Signal:
        return Signal(LINEAR, np.zeros(4), np.asarray(times_s, float), np.asarray(values, float))

    @staticmethod
    def sine(offset, amplitude, frequency_hz, start_s=0.0) -> Signal:
        return Signal(SINE, np.array([offset, amplitude, frequency_hz, start_s], float), np.zeros(1), np.zeros(1))

    @property
    def breakpoints(self) -> tuple[float, ...]:
        if self.kind == HOLD:
            return tuple(float(x) for x in self.t_table[1:])
        if self.kind == SINE:
            return (float(self.coef[3]),)
        return ()

    def __call__(self, t) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.array([eval_signal(self.kind, self.coef, self.t_table, self.v_table, ti) for ti in t])

    def args(self):
        return self.kind, self.coef, self.t_table, self.v_table
