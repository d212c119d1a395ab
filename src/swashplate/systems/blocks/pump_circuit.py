"""The closed circuit of the pump: two main lines A and B, the load between them, relief and make-up check valves.

Over centre: at a positive swash angle A is the delivery line and B the suction line; at a negative angle the
roles swap. Between the lines sits the load (an orifice sized for the working pressure, or a loading relief
valve), two cross-port relief valves (A->B, B->A), and two make-up check valves from the charge supply::

    (V_L / K(p_A)) dp_A/dt = Q_A - Q_load - Q_relief + Q_check,A          (and the mirror for B)

``Q_load``, ``Q_relief`` positive from A to B, check flows positive into the line. Every valve
(:func:`~swashplate.physics.fluid.smooth_valve_flow`) passes exactly zero flow when closed (Δp at or below its
cracking pressure, reverse bias included) and opens over the band ``valve_smoothing`` Pa
(``circuit.valve_smoothing_pa``) above it. Inputs: the pump's flows into the ports
(``port_a``, ``port_b``); outputs: the line pressures and valve flows, which depend on the states only (no
feedthrough: the chambers read the line pressures, the lines the chambers' flows, without an algebraic loop).
"""

from __future__ import annotations

from numba import njit

from ...physics.fluid import cavitation_factor, effective_bulk_modulus, orifice_flow, smooth_valve_flow
from ..block import Block, Layout, Param, Var, from_section
from .pump_chambers import FLUID_PARAMS, PRESSURE_ATOL_PA

__all__ = ["PUMP_CIRCUIT", "pump_circuit", "relief_setting"]


def relief_setting(params) -> float:
    """The relief valves' setting (Pa) as both circuits' kernels use it: ``circuit.relief_pressure_pa`` less
    ``circuit.charge_pressure_pa``."""
    return params.circuit.relief_pressure_pa - params.circuit.charge_pressure_pa

LAYOUT = Layout(
    "pump_circuit",
    states=(Var("line_a", "Pa", atol=PRESSURE_ATOL_PA), Var("line_b", "Pa", atol=PRESSURE_ATOL_PA)),
    inputs=(Var("port_a", "m^3/s"), Var("port_b", "m^3/s")),
    outputs=(Var("line_a", "Pa"), Var("line_b", "Pa"), Var("load_flow", "m^3/s"), Var("relief_flow", "m^3/s"),
             Var("check_flow_a", "m^3/s"), Var("check_flow_b", "m^3/s")),
    params=(
        *from_section("circuit", line_volume="line_volume_m3", charge_pressure="charge_pressure_pa",
                      check_gain="check_valve_gain_m3_s_per_pa"),
        Param("load_valve", "1", lambda pr: 0.0 if pr.circuit.load_kind == "orifice" else 1.0),
        Param("load_cd_area", "m^2"),
        Param("load_setting", "Pa"),
        *from_section("circuit", load_gain="load_valve_gain_m3_s_per_pa"),
        Param("relief_setting", "Pa", relief_setting),
        *from_section("circuit", relief_gain="relief_gain_m3_s_per_pa", valve_smoothing="valve_smoothing_pa"),
        *FLUID_PARAMS,
    ),
)
X, U, Y, P = LAYOUT.indices()


@njit(cache=True)
def circuit_out(t, x, u, p, y):
    p_a = x[X.line_a]
    p_b = x[X.line_b]
    w = p[P.valve_smoothing]
    dp = p_a - p_b
    if p[P.load_valve] == 0.0:
        q_load = orifice_flow(dp, p[P.load_cd_area], p[P.density], p[P.orifice_transition])
    else:
        q_load = (smooth_valve_flow(dp, p[P.load_setting], p[P.load_gain], w)
                  - smooth_valve_flow(-dp, p[P.load_setting], p[P.load_gain], w))
    y[Y.line_a] = p_a
    y[Y.line_b] = p_b
    y[Y.load_flow] = q_load
    y[Y.relief_flow] = (smooth_valve_flow(dp, p[P.relief_setting], p[P.relief_gain], w)
                        - smooth_valve_flow(-dp, p[P.relief_setting], p[P.relief_gain], w))
    y[Y.check_flow_a] = smooth_valve_flow(p[P.charge_pressure] - p_a, 0.0, p[P.check_gain], w)
    y[Y.check_flow_b] = smooth_valve_flow(p[P.charge_pressure] - p_b, 0.0, p[P.check_gain], w)


@njit(cache=True)
def _line_rate(pl, net, p):
    k = effective_bulk_modulus(pl, p[P.bulk_modulus], p[P.air_fraction], p[P.air_reference_pressure],
                               p[P.polytropic_index], p[P.cavitation_pressure])
    return k / p[P.line_volume] * net * cavitation_factor(pl, net, p[P.cavitation_pressure])


@njit(cache=True)
def circuit_rhs(t, x, u, p, y, dx):
    net_a = u[U.port_a] - y[Y.load_flow] - y[Y.relief_flow] + y[Y.check_flow_a]
    net_b = u[U.port_b] + y[Y.load_flow] + y[Y.relief_flow] + y[Y.check_flow_b]
    dx[X.line_a] = _line_rate(x[X.line_a], net_a, p)
    dx[X.line_b] = _line_rate(x[X.line_b], net_b, p)


PUMP_CIRCUIT = LAYOUT.spec(circuit_out, circuit_rhs, feedthrough=False, doc=__doc__)


def pump_circuit(params, *, load_cd_area: float, load_setting: float, name: str = "circuit", x0=None,
                 **values) -> Block:
    """The circuit of ``params.circuit``; the load orifice and loading-valve setting are sized by the caller
    (:func:`swashplate.systems.pump.pump_model`) for the working pressure."""
    return Block(name, PUMP_CIRCUIT, LAYOUT.pack(params, load_cd_area=load_cd_area, load_setting=load_setting,
                                                 **values), x0)
