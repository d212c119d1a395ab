"""A discrete PID controller with output saturation and anti-windup, for any loop.

At each sample (period dt) with error e_k (Åström & Hägglund, *Advanced PID Control*, 2006, §3.4–3.5)::

    P_k = Kp e_k
    I_k = I_{k−1} + Ki dt e_k                      (backward Euler; frozen while it would deepen saturation)
    D_k = (T_f D_{k−1} + Kd (e_k − e_{k−1})) / (T_f + dt)   (first-order filtered derivative)
    u_k = sat(u_ff + P_k + I_k + D_k, u_min, u_max)

Anti-windup is conditional integration (clamping): the integrator is not updated on a sample where the
unsaturated output is beyond a limit and the error pushes it further out. ``u_ff`` is an optional
feedforward added before the saturation, so the clamp sees the total command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["PID"]


@dataclass
class PID:
    kp: float
    ki: float = 0.0
    kd: float = 0.0
    derivative_filter_s: float = 0.0
    u_min: float = -math.inf
    u_max: float = math.inf
    integral: float = field(default=0.0)
    _d: float = field(default=0.0, repr=False)
    _e_prev: float | None = field(default=None, repr=False)
    saturated: bool = field(default=False, repr=False)

    def reset(self) -> None:
        self.integral, self._d, self._e_prev, self.saturated = 0.0, 0.0, None, False

    def update(self, error: float, dt: float, feedforward: float = 0.0) -> float:
        """One sample: the saturated command for this error (see the module docstring)."""
        p = self.kp * error
        if self.kd > 0.0 and self._e_prev is not None:
            self._d = (self.derivative_filter_s * self._d + self.kd * (error - self._e_prev)) / (
                self.derivative_filter_s + dt
            )
        self._e_prev = error
        i_new = self.integral + self.ki * dt * error
        u = feedforward + p + i_new + self._d
        if (u > self.u_max and error > 0.0) or (u < self.u_min and error < 0.0):
            u = feedforward + p + self.integral + self._d  # clamp: the integral stays as it is
        else:
            self.integral = i_new
        self.saturated = u > self.u_max or u < self.u_min
        return min(max(u, self.u_min), self.u_max)
