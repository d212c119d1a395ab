"""The valve-controlled baseline's swash-angle loop: ``u = sat(K_p (gamma* - gamma) + I, +-u_max)``
(control/cascade.pi_loop, back-calculation anti-windup; ``ti = 0``: P only), its output the servo valve's spool
command (:mod:`~swashplate.systems.blocks.servo_valve`).
"""

from __future__ import annotations

from ...compile import kernel
from ...control.cascade import pi_loop
from ..block import Layout, Param, Var, from_section

__all__ = ["VALVE_POSITION_LOOP", "LOOP_LAYOUT"]

LOOP_LAYOUT = Layout(
    "valve_position_loop",
    states=(Var("integral", "1", atol=1e-7),),
    inputs=(Var("angle_cmd", "rad"), Var("angle", "rad")),
    outputs=(Var("spool_cmd", "1"),),
    params=(Param("kp", "1/rad"), *from_section("valve_controller", ti="integral_time_s", limit="max_command")),
)
XL, UL, YL, PL = LOOP_LAYOUT.indices()


@kernel
def loop_out(t, x, u, p, y):
    y[YL.spool_cmd] = pi_loop(u[UL.angle_cmd] - u[UL.angle], x[XL.integral], p[PL.kp], p[PL.ti], p[PL.limit], 0.0)[0]


@kernel
def loop_rhs(t, x, u, p, y, dx):
    dx[XL.integral] = pi_loop(u[UL.angle_cmd] - u[UL.angle], x[XL.integral], p[PL.kp], p[PL.ti], p[PL.limit],
                              0.0)[1]


VALVE_POSITION_LOOP = LOOP_LAYOUT.spec(loop_out, loop_rhs, doc="u = sat(K_p (gamma* - gamma) + I, +-u_max).")
