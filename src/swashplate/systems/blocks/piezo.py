"""The piezo stack between the double nut's halves and its stiffness-compensation control, as four blocks
(control/stiffness_compensation.py has the law and its reasoning, physics/piezo.py the Bouc-Wen model).

* :data:`PIEZO_AMPLIFIER` — the amplifier: a first-order lag with a current limit,
  ``u' = clamp((u_cmd - u)/tau, +-I_max/C)``; outputs the voltage rate and the current ``C u'``.
* :data:`PIEZO_STACK` — the stack (Eq 17): states the voltage u and the hysteresis h,
  ``h' = alpha u' - beta |u'| h - lambda u' |h|``; outputs the voltage, the blocked force
  ``y = k1 u^3 + k2 u^2 + d_p u - h`` and the force delivered to the preload, the root F of the clamped stack's
  force balance against the nonlinear Hertz loop, ``(y - F)/k_p - g = d(F)`` (physics/preload_loop.py; zero
  until the stroke closes the stack's clearance g). No feedthrough: its rate input drives the states only.
* :data:`COMPENSATION_LAW` — the law with its load filter: state the low-pass filtered |drive force| (the nut
  load), inputs drive force, angle command, angle; output the stack force reference, the blocked force that
  delivers the requested preload increase, ``y_ref = F_req + k_p (g + d(F_req))`` (the inverse of the stack's
  force balance: at F_req = 0 the stack just touches its seat).
* :data:`FORCE_LOOP` — the composite force loop: the inverse-polynomial feedforward on ``y_ref + h_model`` (the
  model's hysteresis state runs alongside, driven by the applied voltage rate: the amplifier's law on this
  loop's command) plus PI on ``y_ref - y`` with
  back-calculation anti-windup; output the voltage command. With ``enabled = 0`` (no compensation) the command is
  zero and the integrator relaxes.
"""

from __future__ import annotations

import numpy as np

from ...compile import kernel
from ...control.stiffness_compensation import deliverable_force, invert_polynomial, preload_request
from ...physics.ball_screw import hertz_constant
from ...physics.piezo import hysteresis_rate, hysteresis_slopes, polynomial, polynomial_slope
from ...physics.preload_loop import delivered_force, delivered_slope, loop_stiffness, stack_force_for
from ..block import Block, Layout, Param, Var, from_section

__all__ = ["PIEZO_AMPLIFIER", "PIEZO_STACK", "COMPENSATION_LAW", "FORCE_LOOP", "piezo_blocks",
           "PIEZO_CONNECTIONS", "RELAX_RATE_PER_S", "MIN_TRACKING_TIME_S", "MIN_INTEGRAL_GAIN"]

#: Rate (1/s) at which a disabled loop's integrator relaxes to zero.
RELAX_RATE_PER_S = 1e3
#: Floor (s) of the anti-windup tracking time kp / ki, and floor of ki in that ratio.
MIN_TRACKING_TIME_S = 1e-4
MIN_INTEGRAL_GAIN = 1e-12

# ---------------------------------------------------------------------------------------------- amplifier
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

# ---------------------------------------------------------------------------------------------- stack
_THETA = (("k1", "N/V^3", "piezo.k1_n_per_v3"), ("k2", "N/V^2", "piezo.k2_n_per_v2"), ("dp", "N/V", "piezo.dp_n_per_v"),
          ("alpha", "N/V", "piezo.alpha_n_per_v"), ("beta", "1/V", "piezo.beta_per_v"),
          ("lam", "1/V", "piezo.lambda_per_v"))
#: The preload loop the clamped stack works against (physics/preload_loop.py).
_LOOP_PARAMS = (
    *from_section("piezo_preload", stack_stiffness="stack_stiffness_n_per_m"),
    *from_section("double_nut", base_preload="base_preload_n"),
    Param("hertz", "N/m^1.5", lambda pr: hertz_constant(pr.double_nut.catalogue_rigidity_n_per_m,
                                                       pr.double_nut.dynamic_load_rating_n)),
    *from_section("double_nut", clearance="stack_clearance_m"),
)
STACK_LAYOUT = Layout(
    "piezo_stack",
    states=(Var("voltage", "V", atol=1e-4), Var("hysteresis", "N", atol=1e-3)),
    inputs=(Var("rate", "V/s"),),
    outputs=(Var("voltage", "V"), Var("stack_force", "N"), Var("delivered_force", "N")),
    params=tuple(Param(*q) for q in _THETA) + _LOOP_PARAMS,
)
XP, UP, YP, PP = STACK_LAYOUT.indices()


@kernel
def stack_out(t, x, u, p, y):
    ys = polynomial(x[XP.voltage], p[PP.k1], p[PP.k2], p[PP.dp]) - x[XP.hysteresis]
    y[YP.voltage] = x[XP.voltage]
    y[YP.stack_force] = ys
    y[YP.delivered_force] = delivered_force(ys, p[PP.stack_stiffness], p[PP.base_preload], p[PP.hertz],
                                            p[PP.clearance])


@kernel
def stack_rhs(t, x, u, p, y, dx):
    udot = u[UP.rate]
    dx[XP.voltage] = udot
    dx[XP.hysteresis] = hysteresis_rate(x[XP.hysteresis], udot, p[PP.alpha], p[PP.beta], p[PP.lam])


@kernel
def stack_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """Hand-derived: ``y = P(u) - h``, the delivered force through :func:`delivered_slope`, the hysteresis rate
    through :func:`hysteresis_slopes`."""
    g_u = polynomial_slope(x[XP.voltage], p[PP.k1], p[PP.k2], p[PP.dp])
    g_f = delivered_slope(y[YP.stack_force], y[YP.delivered_force], p[PP.stack_stiffness], p[PP.base_preload],
                          p[PP.hertz], p[PP.clearance])
    dydx[YP.voltage, XP.voltage] = 1.0
    dydx[YP.stack_force, XP.voltage] = g_u
    dydx[YP.stack_force, XP.hysteresis] = -1.0
    dydx[YP.delivered_force, XP.voltage] = g_f * g_u
    dydx[YP.delivered_force, XP.hysteresis] = -g_f
    h_h, h_r = hysteresis_slopes(x[XP.hysteresis], u[UP.rate], p[PP.alpha], p[PP.beta], p[PP.lam])
    dfdu[XP.voltage, UP.rate] = 1.0
    dfdx[XP.hysteresis, XP.hysteresis] = h_h
    dfdu[XP.hysteresis, UP.rate] = h_r


PIEZO_STACK = STACK_LAYOUT.spec(stack_out, stack_rhs, feedthrough=False, doc="Bouc-Wen stack (Eq 17) in the nut.",
                                jacobian=stack_jacobian)

# ---------------------------------------------------------------------------------------------- law
LAW_LAYOUT = Layout(
    "compensation_law",
    states=(Var("load_estimate", "N", atol=1e-2),),
    inputs=(Var("drive_force", "N"), Var("angle_cmd", "rad"), Var("angle", "rad")),
    outputs=(Var("force_ref", "N"), Var("load_estimate", "N")),
    params=(
        Param("enabled", "1"),
        *_LOOP_PARAMS,
        Param("deliverable", "N", deliverable_force),
        *from_section("stiffness_compensation", margin="engagement_margin", move_threshold="move_threshold_rad",
                      move_fraction="move_force_fraction", filter_time="load_filter_time_s"),
    ),
)
XL, UL, YL, PL = LAW_LAYOUT.indices()


@kernel
def law_out(t, x, u, p, y):
    f_load = x[XL.load_estimate]
    if p[PL.enabled] > 0.0:
        want = preload_request(f_load, u[UL.angle_cmd] - u[UL.angle], p[PL.base_preload], p[PL.deliverable],
                               p[PL.margin], p[PL.move_threshold], p[PL.move_fraction])
        y[YL.force_ref] = stack_force_for(want, p[PL.stack_stiffness], p[PL.base_preload], p[PL.hertz],
                                          p[PL.clearance])
    else:
        y[YL.force_ref] = 0.0
    y[YL.load_estimate] = f_load


@kernel
def law_rhs(t, x, u, p, y, dx):
    dx[XL.load_estimate] = (abs(u[UL.drive_force]) - x[XL.load_estimate]) / p[PL.filter_time]


@kernel
def law_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """Hand-derived: the request ``margin |F_d| / 2^1.5 - F_0`` clamped to ``[0, F_deliverable]`` (its slope in the
    load estimate inside, 0 where clamped or where the move floor governs; none in the angle error, piecewise
    constant), through ``y_ref = F + k_p (g + d(F))`` (``dy/dF = 1 + k_p / k_loop(F)`` for ``F > 0``); the filter
    ``(|F_d| - F)/T``."""
    dydx[YL.load_estimate, XL.load_estimate] = 1.0
    f_load = x[XL.load_estimate]
    if p[PL.enabled] > 0.0:
        need = p[PL.margin] * f_load / 2.0**1.5 - p[PL.base_preload]
        floor = need
        if abs(u[UL.angle_cmd] - u[UL.angle]) > p[PL.move_threshold]:
            floor = max(need, p[PL.move_fraction] * p[PL.deliverable])
        want = min(max(floor, 0.0), p[PL.deliverable])
        active = floor == need and 0.0 < need < p[PL.deliverable]
        if active:
            dy_df = 1.0 + p[PL.stack_stiffness] / loop_stiffness(want, p[PL.base_preload], p[PL.hertz])
            dydx[YL.force_ref, XL.load_estimate] = dy_df * p[PL.margin] / 2.0**1.5
    fd = u[UL.drive_force]
    sd = 1.0 if fd > 0.0 else (-1.0 if fd < 0.0 else 0.0)
    dfdu[XL.load_estimate, UL.drive_force] = sd / p[PL.filter_time]
    dfdx[XL.load_estimate, XL.load_estimate] = -1.0 / p[PL.filter_time]


COMPENSATION_LAW = LAW_LAYOUT.spec(law_out, law_rhs, doc="F_req from the filtered nut load and the angle error.",
                                   jacobian=law_jacobian)

# ---------------------------------------------------------------------------------------------- force loop
LOOP_LAYOUT = Layout(
    "force_loop",
    states=(Var("model_hysteresis", "N", atol=1e-3), Var("integral", "V", atol=1e-5)),
    inputs=(Var("force_ref", "N"), Var("stack_force", "N"), Var("voltage", "V")),
    outputs=(Var("voltage_cmd", "V"),),
    params=tuple(Param(f"model_{n}", unit) for n, unit, _ in _THETA) + (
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

#: The four blocks (named piezo, force_loop, law, amplifier) wired to each other and to the mechanism.
PIEZO_CONNECTIONS = (
    "piezo.delivered_force -> screw.piezo_force",
    "amplifier.rate -> piezo.rate",
    "force_loop.voltage_cmd -> amplifier.voltage_cmd",
    "piezo.voltage -> amplifier.voltage",
    "law.force_ref -> force_loop.force_ref",
    "piezo.stack_force -> force_loop.stack_force",
    "piezo.voltage -> force_loop.voltage",
    "screw.drive_force -> law.drive_force",
    "command.value -> law.angle_cmd",
    "plate.angle -> law.angle",
)


def piezo_blocks(params, compensation: bool, model_scale=None) -> list[Block]:
    """Stack, force loop, law and amplifier from ``params`` (the stack starts de-energised: u = h = 0).
    ``model_scale`` multiplies the feedforward model's six Bouc-Wen values (plant mismatch studies); None:
    model = plant. ``compensation=False``: the same plant, the voltage command zero."""
    on = 1.0 if compensation else 0.0
    pz = params.piezo
    theta = np.array([pz.k1_n_per_v3, pz.k2_n_per_v2, pz.dp_n_per_v, pz.alpha_n_per_v, pz.beta_per_v,
                      pz.lambda_per_v])
    model = theta * (1.0 if model_scale is None else np.asarray(model_scale, float))
    loop = LOOP_LAYOUT.pack(params, enabled=on, **{f"model_{n}": v for (n, _, _), v in zip(_THETA, model, strict=True)})
    return [
        Block("piezo", PIEZO_STACK, STACK_LAYOUT.pack(params)),
        Block("force_loop", FORCE_LOOP, loop),
        Block("law", COMPENSATION_LAW, LAW_LAYOUT.pack(params, enabled=on)),
        Block("amplifier", PIEZO_AMPLIFIER, AMP_LAYOUT.pack(params)),
    ]
