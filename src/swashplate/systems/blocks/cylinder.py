"""The valve-controlled baseline's double-acting control cylinder (physics/valve.py, model-spec §4): two
compressible chambers with cross-piston leakage, ``(V_A / beta) p_A' = Q_A - A v - C_ip (p_A - p_B)`` (and the
mirror for B); output the hydraulic force ``A (p_A - p_B)``. No feedthrough: the servo valve
(:mod:`~swashplate.systems.blocks.servo_valve`) reads its pressures, it reads the valve's flows.
"""

from __future__ import annotations

from ...compile import kernel
from ...physics.valve import chamber_pressure_rate, chamber_volumes
from ..block import Layout, Param, Var, from_section

__all__ = ["CYLINDER", "CYLINDER_LAYOUT"]

CYLINDER_LAYOUT = Layout(
    "cylinder",
    states=(Var("pressure_a", "Pa", atol=10.0), Var("pressure_b", "Pa", atol=10.0)),
    inputs=(Var("flow_a", "m^3/s"), Var("flow_b", "m^3/s"), Var("position", "m"), Var("velocity", "m/s")),
    outputs=(Var("pressure_a", "Pa"), Var("pressure_b", "Pa"), Var("load_pressure", "Pa"),
             Var("hydraulic_force", "N")),
    params=(
        Param("area", "m^2"),
        *from_section("valve_cylinder", half_stroke="half_stroke_m", dead_volume="dead_volume_m3",
                      bulk_modulus="bulk_modulus_pa", leakage="internal_leakage_m3_s_per_pa",
                      cavitation_pressure="cavitation_pressure_pa"),
    ),
)
XC, UC, YC, PC = CYLINDER_LAYOUT.indices()


@kernel
def cylinder_out(t, x, u, p, y):
    pa = x[XC.pressure_a]
    pb = x[XC.pressure_b]
    y[YC.pressure_a] = pa
    y[YC.pressure_b] = pb
    y[YC.load_pressure] = pa - pb
    y[YC.hydraulic_force] = p[PC.area] * (pa - pb)


@kernel
def cylinder_rhs(t, x, u, p, y, dx):
    pa = x[XC.pressure_a]
    pb = x[XC.pressure_b]
    area = p[PC.area]
    v = u[UC.velocity]
    va, vb = chamber_volumes(u[UC.position], area, p[PC.half_stroke], p[PC.dead_volume])
    q_ip = p[PC.leakage] * (pa - pb)
    na = u[UC.flow_a] - area * v - q_ip
    nb = u[UC.flow_b] + area * v + q_ip
    dx[XC.pressure_a] = chamber_pressure_rate(pa, na, va, p[PC.bulk_modulus], p[PC.cavitation_pressure])
    dx[XC.pressure_b] = chamber_pressure_rate(pb, nb, vb, p[PC.bulk_modulus], p[PC.cavitation_pressure])


CYLINDER = CYLINDER_LAYOUT.spec(cylinder_out, cylinder_rhs, feedthrough=False,
                                doc="Double-acting cylinder: two compressible chambers, cross-piston leakage.")
