"""The piezo stack's amplifier (control/stiffness_compensation.py): a first-order lag with a current limit,
``u' = clamp((u_cmd - u)/tau, +-I_max/C)``; outputs the voltage rate and the current ``C u'``."""

from __future__ import annotations

from ...compile import kernel
from ..block import Layout, Var, from_section

__all__ = ["PIEZO_AMPLIFIER", "AMP_LAYOUT", "amplifier_rate", "amplifier_slope"]

AMP_LAYOUT = Layout(
    "piezo_amplifier",
    inputs=(Var("voltage_cmd", "V"), Var("voltage", "V")),
    outputs=(Var("rate", "V/s"), Var("current", "A")),
    params=(*from_section("stiffness_compensation", time_constant="amplifier_time_constant_s",
                          max_current="amplifier_current_a"),
            *from_section("piezo", capacitance="capacitance_f")),
)
XA, UA, YA, PA = AMP_LAYOUT.indices()


@kernel
def amplifier_rate(u_cmd, u, time_constant, max_current, capacitance):
    """The stack's voltage rate u' = clamp((u_cmd - u)/tau, +-I_max/C)."""
    slew = max_current / capacitance
    return min(max((u_cmd - u) / time_constant, -slew), slew)


@kernel
def amplifier_out(t, x, u, p, y):
    udot = amplifier_rate(u[UA.voltage_cmd], u[UA.voltage], p[PA.time_constant], p[PA.max_current],
                          p[PA.capacitance])
    y[YA.rate] = udot
    y[YA.current] = p[PA.capacitance] * udot


@kernel
def amplifier_slope(u_cmd, u, time_constant, max_current, capacitance):
    """``d u' / d u_cmd`` of :func:`amplifier_rate` (``-`` that with respect to ``u``): ``1/tau`` inside the
    current limit, 0 on it."""
    slew = max_current / capacitance
    r = (u_cmd - u) / time_constant
    return 1.0 / time_constant if -slew < r < slew else 0.0


@kernel
def amplifier_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """Hand-derived: the lag's ``1/tau`` inside the current limit, 0 on it; the current ``C u'``."""
    g = amplifier_slope(u[UA.voltage_cmd], u[UA.voltage], p[PA.time_constant], p[PA.max_current], p[PA.capacitance])
    dydu[YA.rate, UA.voltage_cmd] = g
    dydu[YA.rate, UA.voltage] = -g
    dydu[YA.current, UA.voltage_cmd] = p[PA.capacitance] * g
    dydu[YA.current, UA.voltage] = -p[PA.capacitance] * g


PIEZO_AMPLIFIER = AMP_LAYOUT.spec(amplifier_out, doc="u' = clamp((u_cmd - u)/tau, +-I_max/C), i = C u'.",
                                  jacobian=amplifier_jacobian)
