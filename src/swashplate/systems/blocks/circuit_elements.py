"""Hydraulic circuit elements as blocks: nodes (line volume, tank) and the elements between them.

A circuit is a set of **nodes**, whose pressures are known from their states or settings, and **elements** that
pass flow between nodes from those pressures (the C / Q alternation of transmission-line simulators such as
Hopsan). Every element port joins one node; the composition (:mod:`swashplate.systems.compose`) wires a node's
pressure to the ports on it and the ports' flows into the node, so a circuit never has an algebraic loop.

Nodes (no feedthrough: their outputs come from their states or parameters):

* ``volume`` -- a lumped line volume ``V`` with the fluid's bulk modulus and cavitation clamp
  (:func:`~swashplate.physics.fluid.volume_pressure_rate`): ``(V / K(p)) dp/dt = sum of the inflows q_k``,
  one input ``q_k`` per port connected to it (:func:`volume_spec`);
* ``tank`` -- a constant pressure (any flow in or out).

Elements (inputs: the pressures ``p_a``, ``p_b`` of the nodes on their ports; outputs: ``flow`` from port a to
port b and the inflows ``into_a = -flow``, ``into_b = flow`` of the two nodes):

* ``laminar_orifice`` -- ``q = G (p_a - p_b)`` (HydraulicLaminarOrifice);
* ``orifice`` -- turbulent, ``q = C_d A sqrt(2/rho) Δp / (Δp² + Δp_t²)^{1/4}``
  (:func:`~swashplate.physics.fluid.orifice_flow`): ``sign(Δp) K_v sqrt|Δp|`` with ``K_v = C_d A sqrt(2/ρ)``
  for ``|Δp| >> Δp_t`` and laminar below the stated width ``Δp_t``;
* ``check_valve`` and ``relief_valve`` -- ``q = G r(Δp - p_crack, w)`` (:func:`~swashplate.physics.fluid.
  smooth_valve_flow`): exactly zero at or below the cracking pressure (reverse bias included), opening over the
  stated band ``w`` (``circuit.valve_smoothing_pa``); a ``bidirectional`` relief also relieves b -> a;
* ``charge_pump`` -- a fixed-displacement pump on the shaft: ``q = D ω / 2π`` from a (inlet) to b (input
  ``speed``, rad/s);
* ``flushing_valve`` -- a shuttle joining the lower-pressure line of ``a`` and ``b`` to ``out`` through a
  laminar conductance: ``q_out = G [s(p_b - p_a)(p_a - p_out) + s(p_a - p_b)(p_b - p_out)]`` with the C¹
  smooth step ``s(x) = 3u² - 2u³``, ``u = clip(x / Δp_shift, 0, 1)``: closed (exactly zero flow) while the
  lines differ by nothing, fully shifted at ``Δp_shift``.
"""

from __future__ import annotations

import dataclasses
import math
from functools import cache

from ...compile import kernel
from ...physics.fluid import (
    cavitation_factor_slope,
    effective_bulk_modulus_slope,
    orifice_flow,
    orifice_flow_slopes,
    smooth_ramp_slope,
    smooth_valve_flow,
    volume_pressure_rate,
)
from ..block import Block, Layout, Param, Var, from_section
from .pump_chambers import FLUID_PARAMS, PRESSURE_ATOL_PA

__all__ = ["volume_spec", "TANK", "ELEMENT_SPECS", "circuit_block", "smooth_step"]

_FLOW = (Var("flow", "m^3/s"), Var("into_a", "m^3/s"), Var("into_b", "m^3/s"))
_PORTS_IN = (Var("p_a", "Pa"), Var("p_b", "Pa"))


# ---------------------------------------------------------------------------------------------------- nodes
VOLUME = Layout("line_volume", states=(Var("pressure", "Pa", atol=PRESSURE_ATOL_PA),),
                outputs=(Var("pressure", "Pa"),), params=(Param("volume", "m^3"), *FLUID_PARAMS))
VX, _, _, VP = VOLUME.indices()


@kernel
def volume_out(t, x, u, p, y):
    y[0] = x[0]


@kernel
def volume_rhs(t, x, u, p, y, dx):
    net = 0.0
    for k in range(u.shape[0]):
        net += u[k]
    dx[0] = volume_pressure_rate(x[0], net, p[VP.volume], p[VP.bulk_modulus], p[VP.air_fraction],
                                 p[VP.air_reference_pressure], p[VP.polytropic_index], p[VP.cavitation_pressure])[0]


@cache
def volume_spec(n_ports: int):
    """A line volume with ``n_ports`` inflow inputs ``q_1 .. q_n`` (m^3/s, positive into the volume)."""
    layout = Layout(VOLUME.kind, states=VOLUME.states, inputs=tuple(Var(f"q_{k + 1}", "m^3/s") for k in range(n_ports)),
                    outputs=VOLUME.outputs, params=VOLUME.params)
    return layout.spec(volume_out, volume_rhs, feedthrough=False, doc=__doc__, jacobian=volume_jacobian)


_TANK = Layout("tank", outputs=(Var("pressure", "Pa"),), params=(Param("pressure", "Pa"),))


@kernel
def tank_out(t, x, u, p, y):
    y[0] = p[0]


TANK = _TANK.spec(tank_out, feedthrough=False, doc=__doc__)


# ---------------------------------------------------------------------------------------------------- elements
@kernel
def smooth_step(x: float, width: float) -> float:
    """C¹ step: 0 for ``x <= 0``, ``3u² - 2u³`` with ``u = x / width`` on (0, 1), 1 beyond."""
    if x <= 0.0:
        return 0.0
    if x >= width:
        return 1.0
    v = x / width
    return v * v * (3.0 - 2.0 * v)


@kernel
def _set(y, q):
    y[0] = q
    y[1] = -q
    y[2] = q


_LAMINAR = Layout("laminar_orifice", inputs=_PORTS_IN, outputs=_FLOW, params=(Param("conductance", "m^3/(s*Pa)"),))


@kernel
def laminar_out(t, x, u, p, y):
    _set(y, p[0] * (u[0] - u[1]))


_ORIFICE = Layout("orifice", inputs=_PORTS_IN, outputs=_FLOW,
                  params=(Param("cd_area", "m^2"), *from_section("fluid", density="density_kg_m3"),
                          Param("transition", "Pa")))


@kernel
def orifice_out(t, x, u, p, y):
    _set(y, orifice_flow(u[0] - u[1], p[0], p[1], p[2]))


_VALVE_PARAMS = (Param("cracking", "Pa"), Param("gain", "m^3/(s*Pa)"),
                 *from_section("circuit", width="valve_smoothing_pa"))
_CHECK = Layout("check_valve", inputs=_PORTS_IN, outputs=_FLOW, params=_VALVE_PARAMS)


@kernel
def check_out(t, x, u, p, y):
    _set(y, smooth_valve_flow(u[0] - u[1], p[0], p[1], p[2]))


_RELIEF = Layout("relief_valve", inputs=_PORTS_IN, outputs=_FLOW, params=(*_VALVE_PARAMS, Param("bidirectional", "1")))


@kernel
def relief_out(t, x, u, p, y):
    dp = u[0] - u[1]
    q = smooth_valve_flow(dp, p[0], p[1], p[2])
    if p[3] != 0.0:
        q = q - smooth_valve_flow(-dp, p[0], p[1], p[2])
    _set(y, q)


_CHARGE = Layout("charge_pump", inputs=(*_PORTS_IN, Var("speed", "rad/s")), outputs=_FLOW,
                 params=(Param("displacement", "m^3"),))


@kernel
def charge_out(t, x, u, p, y):
    _set(y, p[0] * u[2] / (2.0 * math.pi))


_FLUSHING = Layout("flushing_valve", inputs=(*_PORTS_IN, Var("p_out", "Pa")),
                   outputs=(*_FLOW, Var("into_out", "m^3/s")),
                   params=(Param("conductance", "m^3/(s*Pa)"), Param("shift", "Pa")))


@kernel
def flushing_out(t, x, u, p, y):
    g, w = p[0], p[1]
    qa = g * smooth_step(u[1] - u[0], w) * (u[0] - u[2])  # a is the low line: a -> out
    qb = g * smooth_step(u[0] - u[1], w) * (u[1] - u[2])
    y[0] = qa + qb
    y[1] = -qa
    y[2] = -qb
    y[3] = qa + qb


#: Element kind -> its block spec (nodes: ``volume_spec(n)`` and ``TANK``).
ELEMENT_SPECS = {
    "laminar_orifice": _LAMINAR.spec(laminar_out, doc=__doc__),
    "orifice": _ORIFICE.spec(orifice_out, doc=__doc__),
    "check_valve": _CHECK.spec(check_out, doc=__doc__),
    "relief_valve": _RELIEF.spec(relief_out, doc=__doc__),
    "charge_pump": _CHARGE.spec(charge_out, doc=__doc__),
    "flushing_valve": _FLUSHING.spec(flushing_out, doc=__doc__),
}


def circuit_block(name: str, spec, params, x0=None, **values) -> Block:
    """A circuit block named ``name`` of ``spec`` with its parameters from ``values`` (and ``params``)."""
    return Block(name, spec, spec.layout.pack(params, **values), x0)


# ---------------------------------------------------------------------------------------------------- Jacobians
# Hand-derived from the kernels above (tests/test_jacobians.py checks them against finite differences); the
# composition (swashplate.systems.jacobian) chains them with the chambers' through the node pressures.


@kernel
def volume_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """``d/dp [K(p)/V · Q c(p, Q)] = (K'/V) Q c + (K/V) Q c'``, ``d/dq_k = (K/V) c`` (``Q = Σ q_k``)."""
    net = 0.0
    for k in range(u.shape[0]):
        net += u[k]
    k_eff, dk = effective_bulk_modulus_slope(x[0], p[VP.bulk_modulus], p[VP.air_fraction], p[VP.air_reference_pressure],
                                             p[VP.polytropic_index], p[VP.cavitation_pressure])
    c, dc = cavitation_factor_slope(x[0], net, p[VP.cavitation_pressure])
    v = p[VP.volume]
    dfdx[0, 0] = dk / v * net * c + k_eff / v * net * dc
    for k in range(u.shape[0]):
        dfdu[0, k] = k_eff / v * c
    dydx[0, 0] = 1.0


@kernel
def _set_slopes(dydu, g_a, g_b):
    """Rows of ``(flow, into_a, into_b) = (q, -q, q)`` for ``∂q/∂p_a = g_a``, ``∂q/∂p_b = g_b``."""
    dydu[0, 0] = g_a
    dydu[0, 1] = g_b
    dydu[1, 0] = -g_a
    dydu[1, 1] = -g_b
    dydu[2, 0] = g_a
    dydu[2, 1] = g_b


@kernel
def laminar_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """``∂q/∂p_a = G = -∂q/∂p_b``."""
    _set_slopes(dydu, p[0], -p[0])


@kernel
def orifice_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """The orifice's ``∂Q/∂Δp`` (:func:`~swashplate.physics.fluid.orifice_flow_slopes`)."""
    g = orifice_flow_slopes(u[0] - u[1], p[0], p[1], p[2])[0]
    _set_slopes(dydu, g, -g)


@kernel
def check_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """``G r'(Δp - p_crack, w)``."""
    g = p[1] * smooth_ramp_slope(u[0] - u[1] - p[0], p[2])
    _set_slopes(dydu, g, -g)


@kernel
def relief_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """``G r'(Δp - p_crack, w)`` (``+ G r'(-Δp - p_crack, w)`` when bidirectional)."""
    dp = u[0] - u[1]
    g = p[1] * smooth_ramp_slope(dp - p[0], p[2])
    if p[3] != 0.0:
        g += p[1] * smooth_ramp_slope(-dp - p[0], p[2])
    _set_slopes(dydu, g, -g)


@kernel
def charge_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """``∂q/∂ω = D / 2π``."""
    g = p[0] / (2.0 * math.pi)
    dydu[0, 2] = g
    dydu[1, 2] = -g
    dydu[2, 2] = g


@kernel
def _step_slope(x, width):
    if x <= 0.0 or x >= width:
        return 0.0
    v = x / width
    return 6.0 * v * (1.0 - v) / width


@kernel
def flushing_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """``q_a = G s(p_b - p_a)(p_a - p_out)``, ``q_b = G s(p_a - p_b)(p_b - p_out)`` differentiated (``s'`` of the
    smooth step); rows ``(q_a + q_b, -q_a, -q_b, q_a + q_b)``."""
    g, w = p[0], p[1]
    sa, dsa = smooth_step(u[1] - u[0], w), _step_slope(u[1] - u[0], w)
    sb, dsb = smooth_step(u[0] - u[1], w), _step_slope(u[0] - u[1], w)
    da = (g * (sa - dsa * (u[0] - u[2])), g * dsa * (u[0] - u[2]), -g * sa)  # d q_a / d(p_a, p_b, p_out)
    db = (g * dsb * (u[1] - u[2]), g * (sb - dsb * (u[1] - u[2])), -g * sb)
    for j in range(3):
        dydu[0, j] = da[j] + db[j]
        dydu[1, j] = -da[j]
        dydu[2, j] = -db[j]
        dydu[3, j] = da[j] + db[j]


for _kind, _jac in (("laminar_orifice", laminar_jacobian), ("orifice", orifice_jacobian),
                    ("check_valve", check_jacobian), ("relief_valve", relief_jacobian),
                    ("charge_pump", charge_jacobian), ("flushing_valve", flushing_jacobian)):
    ELEMENT_SPECS[_kind] = dataclasses.replace(ELEMENT_SPECS[_kind], jacobian_kernel=_jac)
