"""Position sensors for the swash-angle loop.

* the plate's own angle (``plate.angle``, no block needed);
* :data:`MOTOR_ENCODER` — the semi-closed loop of most servo-driven ball screws: the motor shaft's angle theta_0
  through the lead as if the chain were rigid, x_enc = K_1 theta_0 = x + u + K_1 (theta_0 - theta_1), then
  gamma_enc = gamma(x_enc). The chain's deflection u and the coupling's twist are invisible to it: under a steady
  load the loop holds gamma_enc at the command and the plate sits short by gamma'(x) (u + K_1 twist).
"""

from __future__ import annotations

from ...compile import kernel
from ...physics.drivetrain import screw_conversion_factor
from ...physics.swash_plate import SMALL_ANGLE, TANGENT, angle_from_nut
from ..block import Block, Layout, Param, Var, from_section

__all__ = ["MOTOR_ENCODER", "motor_encoder"]

LAYOUT = Layout(
    "motor_encoder",
    inputs=(Var("nut_position", "m"), Var("chain_deflection", "m"), Var("coupling_twist", "rad")),
    outputs=(Var("angle", "rad"),),
    params=(
        Param("k1", "m/rad", lambda pr: screw_conversion_factor(pr.ball_screw.lead_m)),
        *from_section("swash_plate", lever="lever_m"),
        Param("kinematics", "1", lambda pr: TANGENT if pr.swash_plate.kinematics == "tangent" else SMALL_ANGLE),
    ),
)
X, U, Y, P = LAYOUT.indices()


@kernel
def encoder_out(t, x, u, p, y):
    x_enc = u[U.nut_position] + u[U.chain_deflection] + p[P.k1] * u[U.coupling_twist]
    y[Y.angle] = angle_from_nut(x_enc, p[P.lever], p[P.kinematics])


MOTOR_ENCODER = LAYOUT.spec(encoder_out, doc=__doc__)


def motor_encoder(params, name: str = "encoder") -> Block:
    return Block(name, MOTOR_ENCODER, LAYOUT.pack(params))
