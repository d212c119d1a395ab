"""The valve-controlled baseline's 4-way servo valve (physics/valve.py, model-spec §4): second-order spool
``x_v'' = w^2 (u - x_v) - 2 zeta w x_v'`` and turbulent metering edges (``four_way_valve_flows``; the opening is
clamped to +-1). Flows into the cylinder's chambers A and B (:mod:`~swashplate.systems.blocks.cylinder`).
"""

from __future__ import annotations

from ...compile import kernel
from ...physics.valve import four_way_valve_flows, spool_acceleration, spool_opening
from ..block import Layout, Param, Var, from_section

__all__ = ["SERVO_VALVE", "VALVE_LAYOUT"]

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
