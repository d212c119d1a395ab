"""The piezo stack between the double nut's halves (Eq 17, physics/piezo.py the Bouc-Wen model): states the
voltage u and the hysteresis h, ``h' = alpha u' - beta |u'| h - lambda u' |h|``; outputs the voltage, the blocked
force ``y = k1 u^3 + k2 u^2 + d_p u - h`` and the force delivered to the preload, the root F of the clamped
stack's force balance against the nonlinear Hertz loop, ``(y - F)/k_p - g = d(F)`` (physics/preload_loop.py;
zero until the stroke closes the stack's clearance g). No feedthrough: its rate input (the amplifier's,
:mod:`~swashplate.systems.blocks.piezo_amplifier`) drives the states only.
"""

from __future__ import annotations

from ...compile import kernel
from ...physics.ball_screw import hertz_constant
from ...physics.piezo import hysteresis_rate, hysteresis_slopes, polynomial, polynomial_slope
from ...physics.preload_loop import delivered_force, delivered_slope
from ..block import Layout, Param, Var, from_section

__all__ = ["PIEZO_STACK", "STACK_LAYOUT", "BOUC_WEN_PARAMS", "PRELOAD_LOOP_PARAMS"]

#: The Bouc-Wen values of the stack (Eq 17): (name, unit, source).
BOUC_WEN_PARAMS = (("k1", "N/V^3", "piezo.k1_n_per_v3"), ("k2", "N/V^2", "piezo.k2_n_per_v2"),
                   ("dp", "N/V", "piezo.dp_n_per_v"), ("alpha", "N/V", "piezo.alpha_n_per_v"),
                   ("beta", "1/V", "piezo.beta_per_v"), ("lam", "1/V", "piezo.lambda_per_v"))
#: The preload loop the clamped stack works against (physics/preload_loop.py).
PRELOAD_LOOP_PARAMS = (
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
    params=tuple(Param(*q) for q in BOUC_WEN_PARAMS) + PRELOAD_LOOP_PARAMS,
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
