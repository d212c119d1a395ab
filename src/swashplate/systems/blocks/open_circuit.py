"""An open circuit: suction from a tank through a laminar conductance, delivery line, laminar orifice, load node,
turbulent load orifice (by its flow coefficient) to a 0 Pa return tank.

Three lumped line volumes (capacitance ``V/K(p)``, the fluid's bulk modulus), two constant-pressure tanks::

    (V_L / K) dp_B/dt = Q_B + G_s (p_s - p_B)                    suction line B, tank at p_s = charge_pressure
    (V_L / K) dp_A/dt = Q_A - G_l (p_A - p_C)                    delivery line A
    (V_L / K) dp_C/dt = G_l (p_A - p_C) - K_v r(p_C)             load node C, return tank at 0 Pa

with ``r(Δp) = Δp / (Δp² + Δp_t²)^{1/4}`` the turbulent law ``sign(Δp) sqrt|Δp|`` regularised below
``Δp_t = fluid.orifice_transition_pa`` (laminar there; :func:`~swashplate.physics.fluid.orifice_flow` with
``C_d A sqrt(2/ρ) = K_v``). Port A delivers at a positive swash angle. Laminar orifice ``q = K_c Δp`` and
tanks as in Hopsan's HydraulicLaminarOrifice / HydraulicMultiTankC (``../shared/data/hopsan-inline/README.md``
§3.5). Outputs as the closed circuit's (``load_flow`` = flow to the return tank, ``check_flow_b`` = suction
inflow, ``relief_flow`` = ``check_flow_a`` = 0) plus ``node_c`` and ``line_flow``.
"""

from __future__ import annotations

import math

from numba import njit

from ...physics.fluid import cavitation_factor, effective_bulk_modulus, orifice_flow
from ..block import Block, Layout, Param, Var, from_section
from .pump_chambers import FLUID_PARAMS, PRESSURE_ATOL_PA
from .pump_circuit import relief_setting

__all__ = ["OPEN_CIRCUIT", "open_circuit"]

LAYOUT = Layout(
    "open_circuit",
    states=(Var("line_a", "Pa", atol=PRESSURE_ATOL_PA), Var("line_b", "Pa", atol=PRESSURE_ATOL_PA),
            Var("node_c", "Pa", atol=PRESSURE_ATOL_PA)),
    inputs=(Var("port_a", "m^3/s"), Var("port_b", "m^3/s")),
    outputs=(Var("line_a", "Pa"), Var("line_b", "Pa"), Var("load_flow", "m^3/s"), Var("relief_flow", "m^3/s"),
             Var("check_flow_a", "m^3/s"), Var("check_flow_b", "m^3/s"), Var("node_c", "Pa"),
             Var("line_flow", "m^3/s")),
    params=(
        *from_section("circuit", line_volume="line_volume_m3", charge_pressure="charge_pressure_pa",
                      suction_conductance="suction_conductance_m3_s_per_pa",
                      line_conductance="line_conductance_m3_s_per_pa",
                      load_kv="load_flow_coefficient_m3_s_per_sqrt_pa"),
        Param("load_setting", "Pa"),
        Param("relief_setting", "Pa", relief_setting),
        *FLUID_PARAMS,
    ),
)
X, U, Y, P = LAYOUT.indices()


@njit(cache=True)
def open_out(t, x, u, p, y):
    p_a = x[X.line_a]
    p_b = x[X.line_b]
    p_c = x[X.node_c]
    cda = p[P.load_kv] / math.sqrt(2.0 / p[P.density])  # K_v = C_d A sqrt(2/rho)
    y[Y.line_a] = p_a
    y[Y.line_b] = p_b
    y[Y.node_c] = p_c
    y[Y.line_flow] = p[P.line_conductance] * (p_a - p_c)
    y[Y.load_flow] = orifice_flow(p_c, cda, p[P.density], p[P.orifice_transition])
    y[Y.relief_flow] = 0.0
    y[Y.check_flow_a] = 0.0
    y[Y.check_flow_b] = p[P.suction_conductance] * (p[P.charge_pressure] - p_b)


@njit(cache=True)
def _rate(pl, net, p):
    k = effective_bulk_modulus(pl, p[P.bulk_modulus], p[P.air_fraction], p[P.air_reference_pressure],
                               p[P.polytropic_index], p[P.cavitation_pressure])
    return k / p[P.line_volume] * net * cavitation_factor(pl, net, p[P.cavitation_pressure])


@njit(cache=True)
def open_rhs(t, x, u, p, y, dx):
    dx[X.line_a] = _rate(x[X.line_a], u[U.port_a] - y[Y.line_flow], p)
    dx[X.line_b] = _rate(x[X.line_b], u[U.port_b] + y[Y.check_flow_b], p)
    dx[X.node_c] = _rate(x[X.node_c], y[Y.line_flow] - y[Y.load_flow], p)


OPEN_CIRCUIT = LAYOUT.spec(open_out, open_rhs, feedthrough=False, doc=__doc__)


def open_circuit(params, *, load_setting: float, name: str = "circuit", x0=None, **values) -> Block:
    """The open circuit of ``params.circuit`` (``kind = "open"``); ``load_setting``: the expected delivery
    pressure over the suction pressure (start values only)."""
    return Block(name, OPEN_CIRCUIT, LAYOUT.pack(params, load_setting=load_setting, **values), x0)
