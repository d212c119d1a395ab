"""``check_valve``: ``q = G r(Δp - p_crack, w)`` (:func:`~swashplate.physics.fluid.smooth_valve_flow`).

Exactly zero at or below the cracking pressure (reverse bias included), opening over the stated band ``w``
(``circuit.valve_smoothing_pa``), then ``G (Δp - p_crack - w/2)`` (Merritt, *Hydraulic Control Systems*, 1967,
§3.5; Hopsan's ``HydraulicCheckValve``).
"""

from __future__ import annotations

from ....compile import kernel
from ....physics.fluid import smooth_ramp_slope, smooth_valve_flow
from ...block import Layout, from_section
from ._element import Element, Field, block_params
from ._ports import FLOW, PORTS_IN, set_flow, set_slopes

__all__ = ["FIELDS", "ELEMENT", "CHECK_VALVE"]

FIELDS = (
    Field("gain_m3_s_per_pa", "m^3/(s*Pa)", "pressure-flow gradient G", "rated flow over the override pressure",
          lo_open=True, ranges=(1e-14, 1e-11, 1e-6, 1e-4), param="gain", regularise=True),
    Field("cracking_pa", "Pa", "cracking pressure", "make-up checks crack at 0.03-0.1 MPa (catalogues); 0: ideal",
          default=0.0, ranges=(0.0, 0.0, 1e6, 1e7), param="cracking"),
)

_GAIN, _CRACKING = block_params(FIELDS)
_CHECK = Layout("check_valve", inputs=PORTS_IN, outputs=FLOW,
                params=(_CRACKING, _GAIN, *from_section("circuit", width="valve_smoothing_pa")))


@kernel
def check_out(t, x, u, p, y):
    set_flow(y, smooth_valve_flow(u[0] - u[1], p[0], p[1], p[2]))


@kernel
def check_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """``G r'(Δp - p_crack, w)``."""
    g = p[1] * smooth_ramp_slope(u[0] - u[1] - p[0], p[2])
    set_slopes(dydu, g, -g)


CHECK_VALVE = _CHECK.spec(check_out, doc=__doc__, jacobian=check_jacobian)

ELEMENT = Element("check_valve", "q = G r(p_a - p_b - p_crack): zero when closed, opens over "
                  "circuit.valve_smoothing_pa", FIELDS, CHECK_VALVE, ports=("a", "b"))
