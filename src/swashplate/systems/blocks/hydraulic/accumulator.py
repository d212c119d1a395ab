"""``accumulator``: a gas-charged accumulator on one port, the stored liquid volume its state.

``dV_l/dt = q = G (p_a - p_gas(V_l))`` with the polytropic gas ``p_gas = p0 (V0 / (V0 - V_l))^n`` and the
inlet's poppet closing as the last ``closing_fraction · V0`` of liquid leaves, so that below the precharge
pressure the accumulator is empty (its gas at ``p0`` filling ``V0``) and passes nothing back
(the laws below, with their smoothness and sources). At rest at a port pressure ``p > p0`` it holds
``V_l = V0 (1 - (p0/p)^(1/n))``; about that point its capacitance is ``C = dV_l/dp = V_g / (n p)``, charged through
``G`` with the time constant ``C / G``.

Outputs: ``flow`` (into the accumulator, from its port ``a``), ``into_a = -flow`` (the node's inflow),
``gas_pressure`` and ``liquid_volume``. The state starts at ``initial_liquid_volume_m3`` or, by default, at the
circuit's steady state (:func:`swashplate.systems.models.circuit.steady_state`: rest at the start pressure of its node).

The laws.

Gas-charged accumulator: a polytropic gas charge behind a separator, the liquid through a laminar inlet.

The shell holds the gas volume ``V0`` at the precharge pressure ``p0`` when it is empty of liquid. With ``V_l``
liquid in it the gas takes ``V_g = V0 - V_l`` and, compressed polytropically (``p V^n`` constant; ``n = 1``
isothermal, slow cycles, up to ``n = 1.4`` adiabatic, fast ones)::

    p_gas(V_l) = p0 (V0 / (V0 - V_l))^n                      (V_l >= 0)

The liquid enters through the inlet's laminar conductance ``G`` (port pressure ``p``)::

    q = dV_l/dt = G (p - p_gas)                              (p >= p_gas: charging)
    q = dV_l/dt = G (p - p_gas) s(V_l / V_c)                 (p <  p_gas: discharging)

with the C¹ step ``s`` (:func:`~swashplate.physics.fluid.smooth_step`): the separator (bladder or piston) closes
the inlet's poppet as the last ``V_c`` of liquid leaves, so below the precharge pressure the accumulator is empty,
its gas fills ``V0`` at ``p0`` and passes nothing back. ``q`` is continuous everywhere; ``dV_l/dt -> 0`` as
``V_l -> 0`` while discharging, so ``V_l`` stays ``>= 0`` (an integrator's overshoot below 0, within the state's
tolerance, reads the gas at ``p0``). The gas volume is floored at ``GAS_FLOOR V0`` (a pressure of
``1000^n p0``, far above any setting, so only a diverging trial step reaches it).

Sources: MathWorks Simscape Fluids, *Gas-Charged Accumulator (IL)* (polytropic gas charge; below the precharge
pressure the liquid chamber is empty and the gas stays at the precharge pressure); Wolfram System Modeler,
``Hydraulic.LiquidContainers.GasChargedAccumulator`` (a laminar restriction at the inlet, closed below the
preload pressure).
"""

from __future__ import annotations

from ....compile import compiled_only, kernel
from ....errors import ConfigError
from ....physics.fluid import smooth_step, smooth_step_slope
from ...block import Layout, Var
from ._element import Element, Field, block_params

__all__ = ["FIELDS", "ELEMENT", "ACCUMULATOR", "LIQUID_VOLUME_ATOL_M3", "GAS_FLOOR", "gas_pressure", "gas_pressure_slope", "accumulator_flow", "accumulator_flow_slopes",
           "stored_volume"]

#: Smallest gas volume, as a fraction of the precharge volume V0.
GAS_FLOOR = 1e-3


@compiled_only
def gas_pressure_slope(v_liquid: float, p0: float, v0: float, n: float) -> tuple[float, float]:
    """``(p_gas, dp_gas/dV_l)``: ``p0 (V0 / V_g)^n`` and ``n p_gas / V_g`` with ``V_g = V0 - max(V_l, 0)``
    (floored at ``GAS_FLOOR V0``, where the slope is 0; 0 for ``V_l < 0`` too)."""
    vg = v0 - max(v_liquid, 0.0)
    if vg < GAS_FLOOR * v0:
        return p0 * GAS_FLOOR ** -n, 0.0
    pg = p0 * (v0 / vg) ** n
    return pg, (n * pg / vg if v_liquid > 0.0 else 0.0)


@compiled_only
def gas_pressure(v_liquid: float, p0: float, v0: float, n: float) -> float:
    """``p_gas(V_l) = p0 (V0 / (V0 - V_l))^n`` (module docstring), Pa."""
    return gas_pressure_slope(v_liquid, p0, v0, n)[0]


@compiled_only
def accumulator_flow(p: float, v_liquid: float, p0: float, v0: float, n: float, g: float, v_close: float) -> float:
    """Liquid flow into the accumulator, m^3/s: ``G (p - p_gas)``, times ``s(V_l / V_c)`` while discharging."""
    dp = p - gas_pressure(v_liquid, p0, v0, n)
    if dp >= 0.0:
        return g * dp
    return g * dp * smooth_step(v_liquid, v_close)


@compiled_only
def accumulator_flow_slopes(p: float, v_liquid: float, p0: float, v0: float, n: float, g: float,
                            v_close: float) -> tuple[float, float, float, float, float]:
    """``(q, ∂q/∂p, ∂q/∂V_l, p_gas, dp_gas/dV_l)`` of :func:`accumulator_flow` (the last two for the outputs):
    charging ``G`` and ``-G p_gas'``; discharging ``G s`` and ``-G p_gas' s + G (p - p_gas) s' ``."""
    pg, dpg = gas_pressure_slope(v_liquid, p0, v0, n)
    dp = p - pg
    if dp >= 0.0:
        return g * dp, g, -g * dpg, pg, dpg
    s = smooth_step(v_liquid, v_close)
    return g * dp * s, g * s, -g * dpg * s + g * dp * smooth_step_slope(v_liquid, v_close), pg, dpg


def stored_volume(p: float, p0: float, v0: float, n: float) -> float:
    """The liquid volume at rest at port pressure ``p`` (``p_gas = p``): ``V0 (1 - (p0 / p)^(1/n))`` above the
    precharge, 0 at or below it, m^3."""
    return v0 * (1.0 - (p0 / p) ** (1.0 / n)) if p > p0 else 0.0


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
    """``∂q/∂V_l``, ``∂q/∂p_a`` (:func:`accumulator_flow_slopes`); the outputs'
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
