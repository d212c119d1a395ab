"""The servo drive's speed loop: ``i_cmd = clamp(kp (w_cmd - w) + I, +-i_max)``, the drive's current-command
clamp, with back-calculation anti-windup (control/cascade.py); gains from the bandwidths of ``[controller]``."""

from __future__ import annotations

from ...compile import kernel
from ...control.cascade import pid_law
from ..block import Block, Layout, Param, Var, from_section
from ._loops import designed_gain, pi_jacobian

__all__ = ["SPEED_PI", "speed_pi"]

SPEED_PI_LAYOUT = Layout(
    kind="speed_pi",
    states=(Var("integral", "A", atol=1e-4),),
    inputs=(Var("speed_cmd", "rad/s"), Var("speed", "rad/s")),
    outputs=(Var("current_cmd", "A"),),
    params=(Param("kp", "A*s/rad", designed_gain("speed_kp")), Param("ti", "s", designed_gain("speed_ti_s")),
            *from_section("motor", limit="peak_current_a"), Param("anti_windup", "1", lambda pr: 1.0)),
)
XS, US, YS, PS = SPEED_PI_LAYOUT.indices()


@kernel
def speed_out(t, x, u, p, y):
    y[YS.current_cmd] = pid_law(u[US.speed_cmd] - u[US.speed], x[XS.integral], p[PS.kp], p[PS.ti], p[PS.limit], 0.0,
                                  p[PS.anti_windup])[0]


@kernel
def speed_rhs(t, x, u, p, y, dx):
    dx[XS.integral] = pid_law(u[US.speed_cmd] - u[US.speed], x[XS.integral], p[PS.kp], p[PS.ti], p[PS.limit], 0.0,
                               p[PS.anti_windup])[1]


@kernel
def speed_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """Hand-derived (:func:`~swashplate.systems.blocks._loops.pi_jacobian`)."""
    pi_jacobian(u[US.speed_cmd] - u[US.speed], x[XS.integral], p[PS.kp], p[PS.ti], p[PS.limit], 0.0,
                 p[PS.anti_windup], YS.current_cmd, XS.integral, dfdx, dydx, dfdu, dydu, US.speed_cmd, US.speed, -1,
                 0.0)


SPEED_PI = SPEED_PI_LAYOUT.spec(speed_out, speed_rhs, jacobian=speed_jacobian, doc="i_cmd = clamp(kp (w_cmd - w) + I, +-i_max): the drive's current-command clamp.")


def speed_pi(params, name: str = "speed", **values) -> Block:
    return Block(name, SPEED_PI, SPEED_PI.pack(params, **values))
