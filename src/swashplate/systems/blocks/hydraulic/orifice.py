"""``orifice``: turbulent, ``q = C_d A sqrt(2/rho) Δp / (Δp² + Δp_t²)^{1/4}``.

:func:`~swashplate.physics.fluid.orifice_flow`: ``sign(Δp) K_v sqrt|Δp|`` with ``K_v = C_d A sqrt(2/ρ)`` for
``|Δp| >> Δp_t`` and laminar below the stated width ``Δp_t`` (Merritt, *Hydraulic Control Systems*, 1967, §3.2;
Hopsan's ``HydraulicTurbulentOrifice``). The table gives one of ``kv_m3_s_per_sqrt_pa``, ``cd_area_m2`` or
``area_m2`` with ``discharge_coefficient``; the block takes ``C_d A``.
"""

from __future__ import annotations

import math

from ....compile import kernel
from ....errors import ConfigError
from ....physics.fluid import orifice_flow, orifice_flow_slopes
from ...block import Layout, Param, from_section
from ._element import Element, Field, block_params
from ._ports import FLOW, PORTS_IN, set_flow, set_slopes

__all__ = ["FIELDS", "ELEMENT", "ORIFICE"]

_POS = {"lo_open": True}
FIELDS = (
    Field("kv_m3_s_per_sqrt_pa", "m^3/(s*Pa^0.5)", "flow coefficient K_v", "K_v = C_d A sqrt(2/rho)",
          default=None, ranges=(1e-11, 1e-9, 1e-5, 1e-3), **_POS),
    Field("cd_area_m2", "m^2", "C_d A", "the restriction's effective area", default=None, ranges=(1e-12, 1e-9, 1e-3, 0.1), **_POS),
    Field("area_m2", "m^2", "area A (with discharge_coefficient)", "the restriction's geometric area", default=None, ranges=(1e-12, 1e-9, 1e-3, 0.1),
          **_POS),
    Field("discharge_coefficient", "-", "C_d (with area_m2)", "sharp-edged: 0.6-0.7 (Merritt 1967, §3.2)",
          default=None, hi=1.0, ranges=(0.05, 0.5, 0.9, 1.0), **_POS),
    Field("transition_pa", "Pa",
          "square root regularised (laminar) below this drop (default fluid.orifice_transition_pa)",
          default="fluid.orifice_transition_pa", ranges=(1e-3, 1.0, 1e6, 1e7), param="transition", **_POS),
)

_ORIFICE = Layout("orifice", inputs=PORTS_IN, outputs=FLOW,
                  params=(Param("cd_area", "m^2"), *from_section("fluid", density="density_kg_m3"),
                          *block_params(FIELDS)))


def _one_description(where: str, table: dict) -> None:
    given = [g for g in (("kv_m3_s_per_sqrt_pa",), ("cd_area_m2",), ("area_m2", "discharge_coefficient"))
             if any(key in table for key in g)]
    if len(given) != 1 or not all(key in table for key in given[0]):
        raise ConfigError(f"{where}: an orifice needs exactly one of kv_m3_s_per_sqrt_pa, cd_area_m2, or "
                          "area_m2 with discharge_coefficient")


def _cd_area(table: dict, params) -> dict:
    if "kv_m3_s_per_sqrt_pa" in table:
        cda = table["kv_m3_s_per_sqrt_pa"] / math.sqrt(2.0 / params.fluid.density_kg_m3)  # K_v = C_d A sqrt(2/rho)
    elif "cd_area_m2" in table:
        cda = table["cd_area_m2"]
    else:
        cda = table["area_m2"] * table["discharge_coefficient"]
    return {"cd_area": cda}


@kernel
def orifice_out(t, x, u, p, y):
    set_flow(y, orifice_flow(u[0] - u[1], p[0], p[1], p[2]))


@kernel
def orifice_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """The orifice's ``∂Q/∂Δp`` (:func:`~swashplate.physics.fluid.orifice_flow_slopes`)."""
    g = orifice_flow_slopes(u[0] - u[1], p[0], p[1], p[2])[0]
    set_slopes(dydu, g, -g)


ORIFICE = _ORIFICE.spec(orifice_out, doc=__doc__, jacobian=orifice_jacobian)

ELEMENT = Element("orifice", "turbulent: q = K_v sqrt|p_a - p_b|, K_v = C_d A sqrt(2/rho) (give kv, cd_area or "
                  "area + C_d)", FIELDS, ORIFICE, ports=("a", "b"), derive=_cd_area, rule=_one_description)
