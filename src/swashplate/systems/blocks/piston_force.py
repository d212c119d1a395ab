"""The net force on the valve-controlled baseline's piston (physics/valve.py, model-spec §4): the cylinder's
hydraulic force minus the centering spring ``F_s(x)`` and the seal damping ``c_p v``: the drive force of the swash
plate block (piston + plate as one body in the piston coordinate, :mod:`~swashplate.systems.blocks.swash_plate`
with the piston mass as its nut mass).
"""

from __future__ import annotations

from ...compile import kernel
from ...physics.valve import centering_spring_force
from ..block import Layout, Var, from_section

__all__ = ["PISTON_FORCE", "PISTON_LAYOUT"]

PISTON_LAYOUT = Layout(
    "piston_force",
    inputs=(Var("hydraulic_force", "N"), Var("position", "m"), Var("velocity", "m/s")),
    outputs=(Var("force", "N"), Var("spring_force", "N")),
    params=from_section("valve_cylinder", spring_stiffness="spring_stiffness_n_per_m", spring_preload="spring_preload_n",
                        spring_smoothing="spring_smoothing_m", damping="viscous_damping_n_s_per_m"),
)
XF, UF, YF, PF = PISTON_LAYOUT.indices()


@kernel
def piston_out(t, x, u, p, y):
    f_s = centering_spring_force(u[UF.position], p[PF.spring_stiffness], p[PF.spring_preload], p[PF.spring_smoothing])
    y[YF.force] = u[UF.hydraulic_force] - f_s - p[PF.damping] * u[UF.velocity]
    y[YF.spring_force] = f_s


PISTON_FORCE = PISTON_LAYOUT.spec(piston_out, doc="F = A (p_A - p_B) - F_s(x) - c_p v.")
