"""The piezo stack's composite force loop (control/stiffness_compensation.py): the inverse-polynomial feedforward
on ``y_ref + h_model`` (the model's hysteresis state runs alongside, driven by the applied voltage rate: the
amplifier's law, :mod:`~swashplate.systems.blocks.piezo_amplifier`, on this loop's command) plus PI on
``y_ref - y`` with back-calculation anti-windup; output the voltage command. With ``enabled = 0`` (no
compensation) the command is zero and the integrator relaxes.
"""

from __future__ import annotations

from ...compile import kernel
from ...control.stiffness_compensation import invert_polynomial
from ...physics.piezo import hysteresis_rate, hysteresis_slopes, polynomial_slope
from ..block import Layout, Param, Var, from_section
from .piezo_amplifier import AMP_LAYOUT, amplifier_rate, amplifier_slope
from .piezo_stack import BOUC_WEN_PARAMS

__all__ = ["FORCE_LOOP", "LOOP_LAYOUT", "RELAX_RATE_PER_S", "MIN_TRACKING_TIME_S", "MIN_INTEGRAL_GAIN"]

#: Rate (1/s) at which a disabled loop's integrator relaxes to zero.
RELAX_RATE_PER_S = 1e3
#: Floor (s) of the anti-windup tracking time kp / ki, and floor of ki in that ratio.
MIN_TRACKING_TIME_S = 1e-4
MIN_INTEGRAL_GAIN = 1e-12

LOOP_LAYOUT = Layout(
    "force_loop",
    states=(Var("model_hysteresis", "N", atol=1e-3), Var("integral", "V", atol=1e-5)),
    inputs=(Var("force_ref", "N"), Var("stack_force", "N"), Var("voltage", "V")),
    outputs=(Var("voltage_cmd", "V"),),
    params=tuple(Param(f"model_{n}", unit) for n, unit, _ in BOUC_WEN_PARAMS) + (
        Param("enabled", "1"),
        *from_section("stiffness_compensation", kp="force_kp_v_per_n", ki="force_ki_v_per_n_s"),
        *from_section("piezo", min_voltage="min_voltage_v", max_voltage="max_voltage_v"),
    ) + AMP_LAYOUT.params,
)
XF, UF, YF, PF = LOOP_LAYOUT.indices()


@kernel
def _loop_law(x, u, p):
    """(u_cmd, dI/dt)."""
    if p[PF.enabled] <= 0.0:
        return 0.0, -x[XF.integral] * RELAX_RATE_PER_S
    y_ref = u[UF.force_ref]
    u_ff = invert_polynomial(y_ref + x[XF.model_hysteresis], p[PF.model_k1], p[PF.model_k2], p[PF.model_dp],
                             p[PF.min_voltage], p[PF.max_voltage])
    e = y_ref - u[UF.stack_force]
    u_raw = u_ff + p[PF.kp] * e + x[XF.integral]
    u_cmd = min(max(u_raw, p[PF.min_voltage]), p[PF.max_voltage])
    tracking = max(p[PF.kp] / max(p[PF.ki], MIN_INTEGRAL_GAIN), MIN_TRACKING_TIME_S)
    return u_cmd, p[PF.ki] * e + (u_cmd - u_raw) / tracking


@kernel
def loop_out(t, x, u, p, y):
    y[YF.voltage_cmd] = _loop_law(x, u, p)[0]


@kernel
def loop_rhs(t, x, u, p, y, dx):
    # the applied voltage rate, as the amplifier makes it from this loop's command (its law, its parameters)
    udot = amplifier_rate(y[YF.voltage_cmd], u[UF.voltage], p[PF.time_constant], p[PF.max_current],
                          p[PF.capacitance])
    dx[XF.model_hysteresis] = hysteresis_rate(x[XF.model_hysteresis], udot, p[PF.model_alpha], p[PF.model_beta],
                                              p[PF.model_lam])
    dx[XF.integral] = _loop_law(x, u, p)[1]


@kernel
def loop_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """Hand-derived from :func:`_loop_law` and :func:`loop_rhs`: the feedforward's slope ``1 / P'(u_ff)`` (0 where
    the inverse is clamped), ``u_raw = u_ff + kp e + I`` through the voltage clamp (slope ``s`` 1 inside, 0 on it),
    the integrator ``ki e + (u_cmd - u_raw) / T_t``, and the model hysteresis driven by the amplifier's rate on this
    loop's command (:func:`amplifier_slope`, :func:`hysteresis_slopes`). Disabled: ``u_cmd = 0``, ``I' = -1000 I``."""
    u_cmd = y[YF.voltage_cmd]
    # derivatives of u_cmd and of I' with respect to (hm, I, y_ref, y_stack), the voltage input entering neither
    c_hm = c_i = c_ref = c_ys = 0.0
    if p[PF.enabled] <= 0.0:
        dfdx[XF.integral, XF.integral] = -RELAX_RATE_PER_S
    else:
        y_ref = u[UF.force_ref]
        target = y_ref + x[XF.model_hysteresis]
        lo, hi = p[PF.min_voltage], p[PF.max_voltage]
        u_ff = invert_polynomial(target, p[PF.model_k1], p[PF.model_k2], p[PF.model_dp], lo, hi)
        slope = polynomial_slope(u_ff, p[PF.model_k1], p[PF.model_k2], p[PF.model_dp])
        ff = 1.0 / slope if lo < u_ff < hi and slope > 0.0 else 0.0
        e = y_ref - u[UF.stack_force]
        u_raw = u_ff + p[PF.kp] * e + x[XF.integral]
        s = 1.0 if lo < u_raw < hi else 0.0
        tracking = max(p[PF.kp] / max(p[PF.ki], MIN_INTEGRAL_GAIN), MIN_TRACKING_TIME_S)
        r_hm, r_i, r_ref, r_ys = ff, 1.0, ff + p[PF.kp], -p[PF.kp]  # d u_raw / d (hm, I, y_ref, y_stack)
        c_hm, c_i, c_ref, c_ys = s * r_hm, s * r_i, s * r_ref, s * r_ys
        w = (s - 1.0) / tracking
        dfdx[XF.integral, XF.model_hysteresis] = w * r_hm
        dfdx[XF.integral, XF.integral] = w * r_i
        dfdu[XF.integral, UF.force_ref] = p[PF.ki] + w * r_ref
        dfdu[XF.integral, UF.stack_force] = -p[PF.ki] + w * r_ys
        dydx[YF.voltage_cmd, XF.model_hysteresis] = c_hm
        dydx[YF.voltage_cmd, XF.integral] = c_i
        dydu[YF.voltage_cmd, UF.force_ref] = c_ref
        dydu[YF.voltage_cmd, UF.stack_force] = c_ys
    udot = amplifier_rate(u_cmd, u[UF.voltage], p[PF.time_constant], p[PF.max_current], p[PF.capacitance])
    a = amplifier_slope(u_cmd, u[UF.voltage], p[PF.time_constant], p[PF.max_current], p[PF.capacitance])
    h_h, h_r = hysteresis_slopes(x[XF.model_hysteresis], udot, p[PF.model_alpha], p[PF.model_beta], p[PF.model_lam])
    g = h_r * a
    dfdx[XF.model_hysteresis, XF.model_hysteresis] = h_h + g * c_hm
    dfdx[XF.model_hysteresis, XF.integral] = g * c_i
    dfdu[XF.model_hysteresis, UF.force_ref] = g * c_ref
    dfdu[XF.model_hysteresis, UF.stack_force] = g * c_ys
    dfdu[XF.model_hysteresis, UF.voltage] = -g


FORCE_LOOP = LOOP_LAYOUT.spec(loop_out, loop_rhs, doc="Inverse Bouc-Wen feedforward + PI on the stack force.",
                              jacobian=loop_jacobian)
