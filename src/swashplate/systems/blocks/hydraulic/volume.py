"""``volume``: a lumped line volume, a node whose pressure is its state.

``(V / K(p)) dp/dt = Σ q_k`` with the fluid's bulk modulus ``K(p)`` (entrained air) and the cavitation clamp
(:func:`~swashplate.physics.fluid.volume_pressure_rate`; Merritt, *Hydraulic Control Systems*, 1967, §2.5), one
input ``q_k`` per port on the node (:func:`volume_spec`). Hopsan's ``HydraulicVolume``.
"""

from __future__ import annotations

from functools import cache

from ....compile import kernel
from ....physics.fluid import cavitation_factor_slope, effective_bulk_modulus_slope, volume_pressure_rate
from ...block import Layout, Var
from ..pump_chambers import FLUID_PARAMS, PRESSURE_ATOL_PA
from ._element import Element, Field, block_params

__all__ = ["FIELDS", "ELEMENT", "volume_spec"]

FIELDS = (
    Field("volume_m3", "m^3", "volume", "the line's bore and length (or the lumped volume of a Hopsan model)",
          lo_open=True, ranges=(1e-8, 1e-6, 0.01, 0.1), param="volume"),
    Field("initial_pressure_pa", "Pa", "start pressure (default: the circuit's steady state)",
          "a start the steady state keeps", default=None,
          ranges=(0.0, 0.0, 5e7, 1e8), start="pressure"),
)

VOLUME = Layout("line_volume", states=(Var("pressure", "Pa", atol=PRESSURE_ATOL_PA),),
                outputs=(Var("pressure", "Pa"),), params=(*block_params(FIELDS), *FLUID_PARAMS))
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


@cache
def volume_spec(n_ports: int):
    """A line volume with ``n_ports`` inflow inputs ``q_1 .. q_n`` (m^3/s, positive into the volume)."""
    layout = Layout(VOLUME.kind, states=VOLUME.states, inputs=tuple(Var(f"q_{k + 1}", "m^3/s") for k in range(n_ports)),
                    outputs=VOLUME.outputs, params=VOLUME.params)
    return layout.spec(volume_out, volume_rhs, feedthrough=False, doc=__doc__, jacobian=volume_jacobian)


ELEMENT = Element("volume", "line volume V (a node): (V/K(p)) dp/dt = sum of inflows", FIELDS, volume_spec, node=True)
