"""``relief_valve``: ``q = G r(Δp - p_set, w)``, a ``bidirectional`` one relieving b -> a too.

The law of the check valve (:func:`~swashplate.physics.fluid.smooth_valve_flow`, Merritt, *Hydraulic Control
Systems*, 1967, §3.5) at the setting; bidirectional: a pair of cross-port reliefs,
``q = G [r(Δp - p_set, w) - r(-Δp - p_set, w)]``. Hopsan's ``HydraulicPressureReliefValve``.
"""

from __future__ import annotations

from ....compile import kernel
from ....physics.fluid import smooth_ramp_slope, smooth_valve_flow
from ...block import Layout, from_section
from ._element import Element, Field, block_params
from ._ports import FLOW, PORTS_IN, set_flow, set_slopes

__all__ = ["FIELDS", "ELEMENT", "RELIEF_VALVE"]

FIELDS = (
    Field("setting_pa", "Pa", "cracking pressure difference a -> b", "the valve's set pressure", lo_open=True, ranges=(1e3, 1e5, 6e7, 1.5e8),
          param="cracking", setting=True),
    Field("gain_m3_s_per_pa", "m^3/(s*Pa)", "pressure-flow gradient G", "rated flow over the override pressure",
          lo_open=True, ranges=(1e-14, 1e-11, 1e-6, 1e-4), param="gain", regularise=True),
    Field("bidirectional", "-", "relieves b -> a too (a pair of cross-port reliefs)",
          "the cross-port reliefs of closed circuits", default=False, boolean=True,
          param="bidirectional"),
)

_CRACKING, _GAIN, _BIDIRECTIONAL = block_params(FIELDS)
_RELIEF = Layout("relief_valve", inputs=PORTS_IN, outputs=FLOW,
                 params=(_CRACKING, _GAIN, *from_section("circuit", width="valve_smoothing_pa"), _BIDIRECTIONAL))


@kernel
def relief_out(t, x, u, p, y):
    dp = u[0] - u[1]
    q = smooth_valve_flow(dp, p[0], p[1], p[2])
    if p[3] != 0.0:
        q = q - smooth_valve_flow(-dp, p[0], p[1], p[2])
    set_flow(y, q)


@kernel
def relief_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """``G r'(Δp - p_crack, w)`` (``+ G r'(-Δp - p_crack, w)`` when bidirectional)."""
    dp = u[0] - u[1]
    g = p[1] * smooth_ramp_slope(dp - p[0], p[2])
    if p[3] != 0.0:
        g += p[1] * smooth_ramp_slope(-dp - p[0], p[2])
    set_slopes(dydu, g, -g)


RELIEF_VALVE = _RELIEF.spec(relief_out, doc=__doc__, jacobian=relief_jacobian)

ELEMENT = Element("relief_valve", "q = G r(p_a - p_b - p_set): zero when closed, opens over "
                  "circuit.valve_smoothing_pa", FIELDS, RELIEF_VALVE, ports=("a", "b"))
