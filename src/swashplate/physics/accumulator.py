"""Gas-charged accumulator: a polytropic gas charge behind a separator, the liquid through a laminar inlet.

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

from ..compile import compiled_only
from .fluid import smooth_step, smooth_step_slope

__all__ = ["GAS_FLOOR", "gas_pressure", "gas_pressure_slope", "accumulator_flow", "accumulator_flow_slopes",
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
