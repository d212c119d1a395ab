"""The servo drive's current loop: ``V = clamp(kp (i_cmd - i) + I + C_e w, +-V_max)``, back-EMF feedforward and the
DC-bus clamp, with back-calculation anti-windup (control/cascade.py); gains from the bandwidths of ``[controller]``."""

from __future__ import annotations

from ...compile import kernel
from ...control.cascade import pid_law
from ..block import Block, Layout, Param, Var, from_section
from ._loops import designed_gain, pi_jacobian

__all__ = ["CURRENT_PI", "current_pi"]

CURRENT_PI_LAYOUT = Layout(
    kind="current_pi",
    states=(Var("integral", "V", atol=1e-3),),
    inputs=(Var("current_cmd", "A"), Var("current", "A"), Var("speed", "rad/s")),
    outputs=(Var("voltage", "V"),),
    params=(Param("kp", "V/A", designed_gain("current_kp")), Param("ti", "s", designed_gain("current_ti_s")),
            *from_section("motor", limit="max_voltage_v", back_emf="back_emf_v_s_per_rad"),
            Param("anti_windup", "1", lambda pr: 1.0)),
)
XC, UC, YC, PC = CURRENT_PI_LAYOUT.indices()


@kernel
def _current_law(x, u, p):
    return pid_law(u[UC.current_cmd] - u[UC.current], x[XC.integral], p[PC.kp], p[PC.ti], p[PC.limit],
                   p[PC.back_emf] * u[UC.speed], p[PC.anti_windup])


@kernel
def current_out(t, x, u, p, y):
    y[YC.voltage] = _current_law(x, u, p)[0]


@kernel
def current_rhs(t, x, u, p, y, dx):
    dx[XC.integral] = _current_law(x, u, p)[1]


@kernel
def current_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """Hand-derived (:func:`~swashplate.systems.blocks._loops.pi_jacobian`, the back-EMF feedforward ``C_e w`` through the speed input)."""
    pi_jacobian(u[UC.current_cmd] - u[UC.current], x[XC.integral], p[PC.kp], p[PC.ti], p[PC.limit],
                 p[PC.back_emf] * u[UC.speed], p[PC.anti_windup], YC.voltage, XC.integral, dfdx, dydx, dfdu, dydu,
                 UC.current_cmd, UC.current, UC.speed, p[PC.back_emf])


CURRENT_PI = CURRENT_PI_LAYOUT.spec(current_out, current_rhs, jacobian=current_jacobian, doc="V = clamp(kp (i_cmd - i) + I + C_e w, +-V_max): back-EMF feedforward, DC-bus clamp.")


def current_pi(params, name: str = "current", **values) -> Block:
    return Block(name, CURRENT_PI, CURRENT_PI.pack(params, **values))
