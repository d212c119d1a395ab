"""The valve-controlled baseline's hydraulics as blocks (physics/valve.py, model-spec §4).

* :data:`SERVO_VALVE` — 4-way valve: second-order spool ``x_v'' = w^2 (u - x_v) - 2 zeta w x_v'`` and turbulent
  metering edges (``four_way_valve_flows``; the opening is clamped to +-1). Flows into chambers A and B.
* :data:`CYLINDER` — the double-acting control cylinder's two compressible chambers with cross-piston leakage,
  ``(V_A / beta) p_A' = Q_A - A v - C_ip (p_A - p_B)`` (and the mirror for B); output the hydraulic force
  ``A (p_A - p_B)``. No feedthrough: the valve reads its pressures, it reads the valve's flows.
* :data:`PISTON_FORCE` — the net force on the piston: hydraulic force minus centering spring ``F_s(x)`` and seal
  damping ``c_p v``: the drive force of the swash plate block (piston + plate as one body in the piston
  coordinate, :mod:`~swashplate.systems.blocks.swash_plate` with the piston mass as its nut mass).
* :data:`VALVE_POSITION_LOOP` — ``u = sat(K_p (gamma* - gamma) + I, +-u_max)`` (control/cascade.pi_loop,
  back-calculation anti-windup; ``ti = 0``: P only).
"""

from __future__ import annotations

from ...compile import kernel
from ...control.cascade import pi_loop
from ...physics.valve import (
    centering_spring_force,
    chamber_pressure_rate,
    chamber_volumes,
    four_way_valve_flows,
    spool_acceleration,
    spool_opening,
)
from ..block import Layout, Param, Var, from_section

__all__ = ["SERVO_VALVE", "CYLINDER", "PISTON_FORCE", "VALVE_POSITION_LOOP", "VALVE_LAYOUT", "CYLINDER_LAYOUT",
           "PISTON_LAYOUT", "LOOP_LAYOUT"]

# ---------------------------------------------------------------------------------------------- valve
VALVE_LAYOUT = Layout(
    "servo_valve",
    states=(Var("spool_position", "1", atol=1e-7), Var("spool_velocity", "1/s", atol=1e-4)),
    inputs=(Var("spool_cmd", "1"), Var("pressure_a", "Pa"), Var("pressure_b", "Pa")),
    outputs=(Var("flow_a", "m^3/s"), Var("flow_b", "m^3/s"), Var("spool_position", "1")),
    params=(
        Param("natural_frequency", "rad/s"), *from_section("valve", damping_ratio="damping_ratio"),
        Param("flow_coefficient", "m^3/(s*Pa^0.5)"),
        *from_section("valve", null_leakage="null_leakage_m3_s_per_pa", supply_pressure="supply_pressure_pa",
                      tank_pressure="tank_pressure_pa", transition="transition_pa"),
    ),
)
XV, UV, YV, PV = VALVE_LAYOUT.indices()


@kernel
def valve_out(t, x, u, p, y):
    qa, qb = four_way_valve_flows(spool_opening(x[XV.spool_position]), u[UV.pressure_a], u[UV.pressure_b],
                                  p[PV.supply_pressure], p[PV.tank_pressure], p[PV.flow_coefficient],
                                  p[PV.null_leakage], p[PV.transition])
    y[YV.flow_a] = qa
    y[YV.flow_b] = qb
    y[YV.spool_position] = x[XV.spool_position]


@kernel
def valve_rhs(t, x, u, p, y, dx):
    dx[XV.spool_position] = x[XV.spool_velocity]
    dx[XV.spool_velocity] = spool_acceleration(u[UV.spool_cmd], x[XV.spool_position], x[XV.spool_velocity],
                                               p[PV.natural_frequency], p[PV.damping_ratio])


SERVO_VALVE = VALVE_LAYOUT.spec(valve_out, valve_rhs, doc="4-way servo valve: second-order spool, turbulent edges.")

# ---------------------------------------------------------------------------------------------- cylinder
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

# ---------------------------------------------------------------------------------------------- piston force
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

# ---------------------------------------------------------------------------------------------- position loop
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
