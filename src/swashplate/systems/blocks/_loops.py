"""What the servo drive's cascade loops share (:mod:`~swashplate.systems.blocks.position_pid`,
:mod:`~swashplate.systems.blocks.speed_pi`, :mod:`~swashplate.systems.blocks.current_pi`): their gains, designed
once per parameter set from the bandwidths of ``[controller]``
(:func:`~swashplate.control.cascade.gains_from_bandwidths`), the position-level anti-windup switch, and the
Jacobian rows of a PI law through its clamp (back-calculation anti-windup, :func:`~swashplate.control.cascade.pi_loop`).
"""

from __future__ import annotations

from ...compile import kernel
from ...control.cascade import gains_from_bandwidths, pid_law_slopes

__all__ = ["designed", "designed_gain", "anti_windup", "pi_jacobian"]


_DESIGNED: list = [(None, None)]  # (parameter set, its gains): the last design, replaced as one tuple (threads)


def designed(params):
    """``gains_from_bandwidths(params)``, designed once for the eight gains the cascade's blocks read from one (frozen,
    so unchanging) parameter set."""
    last, gains = _DESIGNED[0]
    if last is not params:
        gains = gains_from_bandwidths(params)
        _DESIGNED[0] = (params, gains)
    return gains


def designed_gain(name):
    """A parameter source: the designed gain ``name`` of the parameter set."""
    return lambda params: getattr(designed(params), name)


def anti_windup(params) -> float:
    """``controller.anti_windup`` governs the position-level integrator (the cascade's position PID or the single
    PID); the drive's own speed and current loops always have it, as servo drives do (their anti_windup parameter
    can still be set by name)."""
    return 1.0 if params.controller.anti_windup else 0.0


@kernel
def pi_jacobian(error, integral, kp, ti, limit, ff, aw, y_row, x_row, dfdx, dydx, dfdu, dydu, u_cmd, u_meas, u_ff,
                 ff_gain):
    """A PI law's rows: ``v = kp (u_cmd - u_meas) + I + ff_gain u_ff`` through the clamp (out) and the integrator
    (rate, with the error's ``kp / ti``); ``u_ff < 0``: no feedforward input."""
    out_v, rate_v = pid_law_slopes(error, integral, kp, ti, limit, ff, aw)
    e_rate = kp / ti if ti > 0.0 else 0.0
    dydu[y_row, u_cmd] = out_v * kp
    dydu[y_row, u_meas] = -out_v * kp
    dydx[y_row, x_row] = out_v
    dfdu[x_row, u_cmd] = rate_v * kp + e_rate
    dfdu[x_row, u_meas] = -rate_v * kp - e_rate
    dfdx[x_row, x_row] = rate_v
    if u_ff >= 0:
        dydu[y_row, u_ff] = out_v * ff_gain
        dfdu[x_row, u_ff] = rate_v * ff_gain
