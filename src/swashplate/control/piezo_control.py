"""Composite force control of the piezo stack (paper Fig. 6): inverse Bouc–Wen feedforward + PID.

    u_k = sat(u_ff,k + u_PID,k, u_min, u_max)

* **feedforward** u_ff: the voltage that makes the model (Eq 17) produce the reference y_ref,k from the model's
  own state (ĥ, u_{k−1}); :func:`swashplate.physics.piezo.inverse_step` solves k1u³ + k2u² + d_p u = y_ref + ĥ(u)
  on the branch selected by the sign of Δu, with ĥ(u) from the forward model's exact update, so it is exact
  when plant = model. The model runs alongside, driven by the voltage actually applied (after PID and
  saturation), so its state tracks the plant's;
* **feedback** u_PID: :class:`swashplate.control.pid.PID` on the force error of the last measured sample,
  e = y_ref,k−1 − y_meas,k−1 (the measurement taken at the previous sample is compared with the reference that
  sample aimed at: a one-sample computation delay, and zero error when feedforward is exact);
* **open loop**: the anhysteretic inverse only (cubic k1u³ + k2u² + d_p u = y_ref, hysteresis ignored;
  :func:`~swashplate.control.stiffness_compensation.invert_polynomial`, the one polynomial inverse).

Modes: ``open_loop``, ``ff``, ``pid``, ``ff+pid``. :class:`CompositeController` has the per-step API
``step(y_ref, y_measured, dt) -> voltage`` for use inside other simulations (stiffness compensation);
:func:`voltage_for_reference` gives the feedforward voltage for a whole sampled reference.
"""

from __future__ import annotations

import numpy as np

from ..physics.piezo import hysteresis_step, inverse_bouc_wen, inverse_step, polynomial
from .pid import PID
from .stiffness_compensation import invert_polynomial

__all__ = ["MODES", "CompositeController", "simulate_tracking", "voltage_for_reference"]

MODES = ("open_loop", "ff", "pid", "ff+pid")


class CompositeController:
    """Fig. 6 controller with an internal Bouc–Wen model; one call per sample.

    ``theta``: model parameters (k1, k2, dp, alpha, beta, lambda); ``u0``, ``h0``: the stack's state at start.
    """

    def __init__(
        self,
        theta,
        *,
        kp: float,
        ki: float,
        kd: float = 0.0,
        derivative_filter_s: float = 0.0,
        u_min: float,
        u_max: float,
        mode: str = "ff+pid",
        u0: float = 0.0,
        h0: float = 0.0,
    ):
        if mode not in MODES:
            raise ValueError(f"mode {mode!r}: allowed {', '.join(MODES)}")
        self.theta = tuple(float(x) for x in theta)
        self.mode = mode
        self.u_min, self.u_max = float(u_min), float(u_max)
        use_pid = mode in ("pid", "ff+pid")
        self.pid = PID(kp if use_pid else 0.0, ki if use_pid else 0.0, kd if use_pid else 0.0,
                       derivative_filter_s, self.u_min, self.u_max)
        self.u = float(u0)
        self.h = float(h0)
        self._ref_prev: float | None = None
        self.saturated = False
        self.u_ff = float(u0)

    def step(self, y_ref: float, y_measured: float, dt: float) -> float:
        """Voltage for this sample. ``y_measured``: the force measured at the previous sample."""
        k1, k2, dp, a, b, lam = self.theta
        if self.mode in ("ff", "ff+pid"):
            u_ff, _ = inverse_step(y_ref, self.h, self.u, k1, k2, dp, a, b, lam, self.u_min, self.u_max)
        elif self.mode == "open_loop":
            u_ff = invert_polynomial(y_ref, k1, k2, dp, self.u_min, self.u_max)
        else:
            u_ff = 0.0
        self.u_ff = u_ff
        if self.mode in ("pid", "ff+pid"):
            e = 0.0 if self._ref_prev is None else self._ref_prev - y_measured
            u = self.pid.update(e, dt, feedforward=u_ff)
            self.saturated = self.pid.saturated
        else:
            u = min(max(u_ff, self.u_min), self.u_max)
            self.saturated = u != u_ff
        self.h = hysteresis_step(self.h, u - self.u, a, b, lam)  # the model runs alongside on the applied voltage
        self.u = u
        self._ref_prev = float(y_ref)
        return u


def simulate_tracking(yref, dt, model_theta, plant_theta, pc, pz, mode="ff+pid", seed=0) -> dict:
    """Run a controller (``pc``: PiezoControlParams, ``pz``: PiezoParams limits) against a Bouc–Wen plant.

    The plant is Eq 17 with ``plant_theta``, starting at u = 0, h = 0; its force at sample k results from the
    voltage of sample k; the controller sees it (plus ``pc.sensor_noise_n`` white noise) at sample k + 1."""
    ctrl = CompositeController(
        model_theta, kp=pc.kp_v_per_n, ki=pc.ki_v_per_n_s, kd=pc.kd_v_s_per_n,
        derivative_filter_s=pc.derivative_filter_s, u_min=pz.min_voltage_v, u_max=pz.max_voltage_v, mode=mode,
    )
    k1, k2, dp, a, b, lam = (float(x) for x in plant_theta)
    rng = np.random.default_rng(seed)
    yref = np.asarray(yref, dtype=float)
    n = yref.size
    y = np.empty(n)
    u = np.empty(n)
    sat = np.zeros(n, dtype=bool)
    up, hp, y_meas = 0.0, 0.0, 0.0
    for k in range(n):
        uk = ctrl.step(yref[k], y_meas, dt)
        hp = hysteresis_step(hp, uk - up, a, b, lam)
        up = uk
        y[k] = polynomial(uk, k1, k2, dp) - hp
        u[k] = uk
        sat[k] = ctrl.saturated
        y_meas = y[k] + (pc.sensor_noise_n * rng.standard_normal() if pc.sensor_noise_n > 0 else 0.0)
    return {"force_n": y, "voltage_v": u, "saturated": sat}


def voltage_for_reference(yref, theta, u_min: float, u_max: float, u0: float = 0.0, h0: float = 0.0) -> np.ndarray:
    """Feedforward voltage for a sampled force reference (the inverse model alone; exact if plant = model)."""
    u, _ = inverse_bouc_wen(yref, theta, u_min, u_max, u0=u0, h0=h0)
    return u

