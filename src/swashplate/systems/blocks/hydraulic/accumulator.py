"""``accumulator``: a gas-charged accumulator on one port, the stored liquid volume its state.

``dV_l/dt = q = G (p_a - p_gas(V_l))`` with the polytropic gas ``p_gas = p0 (V0 / (V0 - V_l))^n`` and the
inlet's poppet closing as the last ``closing_fraction · V0`` of liquid leaves, so that below the precharge
pressure the accumulator is empty (its gas at ``p0`` filling ``V0``) and passes nothing back
(:mod:`swashplate.physics.accumulator`: the laws, their smoothness and sources, Simscape's *Gas-Charged Accumulator
(IL)*, Wolfram's ``GasChargedAccumulator``). At rest at a port pressure ``p > p0`` it holds
``V_l = V0 (1 - (p0/p)^(1/n))``; about that point its capacitance is ``C = dV_l/dp = V_g / (n p)``, charged through
``G`` with the time constant ``C / G``.

Outputs: ``flow`` (into the accumulator, from its port ``a``), ``into_a = -flow`` (the node's inflow),
``gas_pressure`` and ``liquid_volume``. The state starts at ``initial_liquid_volume_m3`` or, by default, at the
circuit's steady state (:func:`swashplate.systems.models.circuit.steady_state`: rest at the start pressure of its node).
"""

from __future__ import annotations

from ....compile import kernel
from ....errors import ConfigError
from ....physics.accumulator import accumulator_flow, accumulator_flow_slopes, gas_pressure
from ...block import Layout, Var
from ._element import Element, Field, block_params

__all__ = ["FIELDS", "ELEMENT", "ACCUMULATOR", "LIQUID_VOLUME_ATOL_M3"]

#: Absolute tolerance of the stored liquid volume, m^3 (0.1 mm^3).
LIQUID_VOLUME_ATOL_M3 = 1e-10

FIELDS = (
    Field("precharge_pressure_pa", "Pa", "gas precharge pressure p0 (the accumulator empty)",
          "rule of thumb: 0.9 x the lowest working pressure (bladder accumulator catalogues)", lo_open=True,
          ranges=(1e4, 1e5, 3.5e7, 1e8), param="precharge"),
    Field("gas_volume_m3", "m^3", "gas volume V0 at the precharge pressure (the shell's capacity)",
          "catalogue sizes 0.075 L to 50 L", lo_open=True, ranges=(1e-6, 5e-5, 0.05, 0.5), param="gas_volume"),
    Field("polytropic_index", "-", "polytropic index n of the gas (1 isothermal, 1.4 adiabatic)",
          "nitrogen: 1.4 adiabatic (Simscape's default specific heat ratio), 1.0 for slow cycles", default=1.4,
          lo=1.0, hi=1.4, ranges=(1.0, 1.0, 1.4, 1.4), param="polytropic_index"),
    Field("conductance_m3_s_per_pa", "m^3/(s*Pa)", "laminar conductance G of the inlet",
          "Wolfram GasChargedAccumulator's default 1e-8", lo_open=True, ranges=(1e-15, 1e-13, 1e-4, 1e-2),
          param="conductance"),
    Field("closing_fraction", "-", "fraction of V0 over which the poppet closes as the accumulator empties",
          "[A] a bladder's anti-extrusion poppet closes over the last ~1 % of the shell", default=0.01, lo_open=True, hi=0.5, ranges=(1e-5, 1e-3, 0.05, 0.5), param="closing_fraction"),
    Field("initial_liquid_volume_m3", "m^3", "start liquid volume (default: the circuit's steady state)",
          "a start the steady state keeps", default=None, ranges=(0.0, 0.0, 0.05, 0.5), start="liquid_volume"),
)


def _below_capacity(where: str, table: dict) -> None:
    v = table.get("initial_liquid_volume_m3")
    if v is not None and v >= table["gas_volume_m3"]:
        raise ConfigError(f"{where}.initial_liquid_volume_m3 = {v!r}: must be below gas_volume_m3 = "
                          f"{table['gas_volume_m3']!r} (the gas cannot be compressed to nothing); lower it")


LAYOUT = Layout("accumulator", states=(Var("liquid_volume", "m^3", atol=LIQUID_VOLUME_ATOL_M3, lo=0.0),),
                inputs=(Var("p_a", "Pa"),),
                outputs=(Var("flow", "m^3/s"), Var("into_a", "m^3/s"), Var("gas_pressure", "Pa"),
                         Var("liquid_volume", "m^3")),
                params=block_params(FIELDS))
X, U, Y, P = LAYOUT.indices()


@kernel
def accumulator_out(t, x, u, p, y):
    v0 = p[P.gas_volume]
    q = accumulator_flow(u[U.p_a], x[X.liquid_volume], p[P.precharge], v0, p[P.polytropic_index],
                         p[P.conductance], p[P.closing_fraction] * v0)
    y[Y.flow] = q
    y[Y.into_a] = -q
    y[Y.gas_pressure] = gas_pressure(x[X.liquid_volume], p[P.precharge], v0, p[P.polytropic_index])
    y[Y.liquid_volume] = x[X.liquid_volume]


@kernel
def accumulator_rhs(t, x, u, p, y, dx):
    dx[X.liquid_volume] = y[Y.flow]


@kernel
def accumulator_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """``∂q/∂V_l``, ``∂q/∂p_a`` (:func:`~swashplate.physics.accumulator.accumulator_flow_slopes`); the outputs'
    rows ``(q, -q, p_gas, V_l)``."""
    v0 = p[P.gas_volume]
    _, dq_dp, dq_dv, _, dpg = accumulator_flow_slopes(u[U.p_a], x[X.liquid_volume], p[P.precharge], v0,
                                                      p[P.polytropic_index], p[P.conductance],
                                                      p[P.closing_fraction] * v0)
    dfdx[0, 0] = dq_dv
    dfdu[0, 0] = dq_dp
    dydx[Y.flow, 0] = dq_dv
    dydx[Y.into_a, 0] = -dq_dv
    dydx[Y.gas_pressure, 0] = dpg
    dydx[Y.liquid_volume, 0] = 1.0
    dydu[Y.flow, 0] = dq_dp
    dydu[Y.into_a, 0] = -dq_dp


ACCUMULATOR = LAYOUT.spec(accumulator_out, accumulator_rhs, doc=__doc__, jacobian=accumulator_jacobian)

ELEMENT = Element("accumulator", "gas-charged: dV/dt = G (p_a - p0 (V0/(V0 - V))^n), empty below p0", FIELDS,
                  ACCUMULATOR, ports=("a",), rule=_below_capacity,
                  traces=(("gas_pressure_pa", "gas_pressure"), ("liquid_volume_m3", "liquid_volume")))
