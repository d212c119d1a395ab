"""``flushing_valve``: a shuttle joining the lower-pressure line of ``a`` and ``b`` to ``out`` through a laminar
conductance.

``q_out = G [s(p_b - p_a)(p_a - p_out) + s(p_a - p_b)(p_b - p_out)]`` with the C¹ smooth step
(:func:`~swashplate.physics.fluid.smooth_step`) ``s(x) = 3u² - 2u³``, ``u = clip(x / Δp_shift, 0, 1)``: closed
(exactly zero flow) while the lines differ by nothing, fully shifted at ``Δp_shift`` (the loop-flushing valve of
closed circuits: Ivantysyn & Ivantysynova, *Hydrostatic Pumps and Motors*, 2001, §9).
"""

from __future__ import annotations

from ....compile import kernel
from ....physics.fluid import smooth_step, smooth_step_slope
from ...block import Layout, Var
from ._element import Element, Field, block_params
from ._ports import FLOW, PORTS_IN

__all__ = ["FIELDS", "ELEMENT", "FLUSHING_VALVE"]

FIELDS = (
    Field("conductance_m3_s_per_pa", "m^3/(s*Pa)", "conductance G of the open shuttle",
          "the rated flushing flow over its pressure drop", lo_open=True,
          ranges=(1e-15, 1e-13, 1e-4, 1e-2), param="conductance", regularise=True),
    Field("shift_pa", "Pa", "line pressure difference at which the shuttle is fully open",
          "the shuttle spring's shift pressure (catalogues: 0.5-1 MPa)", lo_open=True,
          ranges=(1e2, 1e4, 5e6, 5e7), param="shift"),
)

_FLUSHING = Layout("flushing_valve", inputs=(*PORTS_IN, Var("p_out", "Pa")),
                   outputs=(*FLOW, Var("into_out", "m^3/s")), params=block_params(FIELDS))


@kernel
def flushing_out(t, x, u, p, y):
    g, w = p[0], p[1]
    qa = g * smooth_step(u[1] - u[0], w) * (u[0] - u[2])  # a is the low line: a -> out
    qb = g * smooth_step(u[0] - u[1], w) * (u[1] - u[2])
    y[0] = qa + qb
    y[1] = -qa
    y[2] = -qb
    y[3] = qa + qb


@kernel
def flushing_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """``q_a = G s(p_b - p_a)(p_a - p_out)``, ``q_b = G s(p_a - p_b)(p_b - p_out)`` differentiated (``s'`` of the
    smooth step); rows ``(q_a + q_b, -q_a, -q_b, q_a + q_b)``."""
    g, w = p[0], p[1]
    sa, dsa = smooth_step(u[1] - u[0], w), smooth_step_slope(u[1] - u[0], w)
    sb, dsb = smooth_step(u[0] - u[1], w), smooth_step_slope(u[0] - u[1], w)
    da = (g * (sa - dsa * (u[0] - u[2])), g * dsa * (u[0] - u[2]), -g * sa)  # d q_a / d(p_a, p_b, p_out)
    db = (g * dsb * (u[1] - u[2]), g * (sb - dsb * (u[1] - u[2])), -g * sb)
    for j in range(3):
        dydu[0, j] = da[j] + db[j]
        dydu[1, j] = -da[j]
        dydu[2, j] = -db[j]
        dydu[3, j] = da[j] + db[j]


FLUSHING_VALVE = _FLUSHING.spec(flushing_out, doc=__doc__, jacobian=flushing_jacobian)

ELEMENT = Element("flushing_valve", "shuttle: the lower of lines a, b to out through G, shifted over shift_pa",
                  FIELDS, FLUSHING_VALVE, ports=("a", "b", "out"))
