"""Parameter sections of the axial piston pump and its circuit (model-spec §3).

The values live in ``paper.toml`` (tables ``[pump]``, ``[valve_plate]``, ``[fluid]``, ``[circuit]``) with their
sources. The maximum swash angle is not repeated here: it is ``swash_plate.max_angle_rad`` (Table 3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ConfigError
from . import circuit as _circuit
from ._schema import spec

__all__ = ["PumpParams", "ValvePlateParams", "FluidParams", "CircuitParams", "SECTIONS", "cross_check"]


@dataclass(frozen=True)
class PumpParams:
    """Rotating group: pistons, slippers, leakage gaps (Table 3 geometry)."""

    piston_count: int = spec("-", "number of pistons z (>= 5)", lo=5, hi=15)
    piston_diameter_m: float = spec("m", "piston diameter d", lo=0, lo_open=True, hi=0.2)
    pitch_radius_m: float = spec("m", "pitch circle radius R of the pistons", lo=0, lo_open=True, hi=0.5)
    dead_volume_m3: float = spec("m^3", "smallest chamber volume (inner dead centre at full displacement)", lo=0, lo_open=True)
    piston_mass_kg: float = spec("kg", "piston + slipper mass m", lo=0)
    slipper_friction_coefficient: float = spec("-", "slipper/plate friction coefficient mu (on the piston force)", lo=0, hi=0.5)
    slipper_viscous_n_s_per_m: float = spec("N*s/m", "slipper viscous drag c_s per slipper", lo=0)
    pivot_offset_m: float = spec("m", "offset e of the swash pivot behind the slipper plane (friction moment arm)", lo=-0.1, hi=0.1)
    shaft_viscous_nm_s_per_rad: float = spec("N*m*s/rad", "shaft viscous loss (bearings, churning)", lo=0)
    leakage_model: str = spec("-", "chamber leakage to the case", choices=("lumped", "laminar", "off"))
    chamber_leakage_m3_s_per_pa: float = spec("m^3/(s*Pa)", "lumped leakage conductance per chamber", lo=0)
    piston_clearance_m: float = spec("m", "radial piston-bore clearance h (laminar model)", lo=0, lo_open=True, hi=1e-4)
    piston_gap_length_m: float = spec("m", "piston-bore sealing length (laminar model)", lo=0, lo_open=True)
    piston_eccentricity: float = spec("-", "relative piston eccentricity in its bore (laminar model)", lo=0, hi=1)
    slipper_gap_m: float = spec("m", "slipper film thickness (laminar model)", lo=0, hi=1e-4)
    slipper_inner_radius_m: float = spec("m", "slipper pocket radius (laminar model)", lo=0, lo_open=True)
    slipper_outer_radius_m: float = spec("m", "slipper land outer radius (laminar model)", lo=0, lo_open=True)


@dataclass(frozen=True)
class ValvePlateParams:
    """Valve plate: kidney ports, dead-centre bridges, triangular relief grooves, or a user's area table."""

    kind: str = spec("-", "opening-area model", choices=("geometric", "table"))
    port_angle_rad: float = spec("rad", "angular length L_p of each kidney port", lo=0, lo_open=True, hi=math.pi)
    window_angle_rad: float = spec("rad", "angular length w of the cylinder kidney (window)", lo=0, lo_open=True, hi=math.pi)
    window_area_m2: float = spec("m^2", "full opening area of the cylinder kidney", lo=0, lo_open=True)
    groove_angle_rad: float = spec("rad", "length of the triangular relief groove before each opening edge", lo=0, hi=0.5)
    groove_area_m2: float = spec("m^2", "groove flow area at the port edge (0 = no grooves)", lo=0)
    timing_offset_rad: float = spec("rad", "valve-plate indexing, + in the direction of rotation (carry-over)", lo=-0.5, hi=0.5)
    smoothing_rad: float = spec("rad", "port-edge smoothing width eps (softplus)", lo=0, lo_open=True, hi=0.05)
    discharge_coefficient: float = spec("-", "orifice discharge coefficient C_d of the ports", lo=0, lo_open=True, hi=1)
    table_csv: str = spec("-", "kind = 'table': CSV angle_deg, area_suction_m2, area_delivery_m2 (relative to this file)")


@dataclass(frozen=True)
class FluidParams:
    """Hydraulic oil (ISO VG46 near 45 °C) with entrained air."""

    density_kg_m3: float = spec("kg/m^3", "density rho", lo=500, hi=2000)
    viscosity_pa_s: float = spec("Pa*s", "dynamic viscosity mu", lo=0, lo_open=True, hi=10)
    bulk_modulus_pa: float = spec("Pa", "liquid bulk modulus K_l", lo=1e7, hi=1e13)
    air_fraction: float = spec("-", "free air volume fraction at air_reference_pressure_pa (0 = none)", lo=0, hi=0.2)
    air_reference_pressure_pa: float = spec("Pa", "pressure at which air_fraction is given", lo=0, lo_open=True)
    polytropic_index: float = spec("-", "polytropic index n of the air (1 isothermal, 1.4 adiabatic)", lo=1, hi=1.4)
    cavitation_pressure_pa: float = spec("Pa", "width p_cav of the clamp that keeps absolute pressure >= 0", lo=0, lo_open=True)
    orifice_transition_pa: float = spec("Pa", "pressure drop below which orifice flow is linearised", lo=0, lo_open=True)


@dataclass(frozen=True)
class CircuitParams:
    """Closed circuit with two main lines A/B (over-centre pump), charge supply, load and relief valves."""

    shaft_speed_rad_s: float = spec("rad/s", "shaft speed (constant; CLI --speed-rpm overrides)", lo=0)
    speed_table_csv: str = spec("-", "optional CSV time_s, speed_rpm: shaft speed as a time series ('' = constant)")
    line_volume_m3: float = spec("m^3", "volume of each main line A and B", lo=0, lo_open=True)
    case_pressure_pa: float = spec("Pa", "case pressure (leakage sink, back of the pistons)", lo=0)
    charge_pressure_pa: float = spec("Pa", "charge / suction supply pressure feeding the low line", lo=0, lo_open=True)
    check_valve_gain_m3_s_per_pa: float = spec("m^3/(s*Pa)", "make-up check valve pressure-flow gradient", lo=0, lo_open=True)
    load_kind: str = spec("-", "load between lines A and B", choices=("orifice", "relief"))
    delivery_pressure_pa: float = spec("Pa", "working pressure (sizes the load orifice, or the load valve's setting)", lo=0, lo_open=True)
    load_valve_gain_m3_s_per_pa: float = spec("m^3/(s*Pa)", "load valve gradient (load_kind = 'relief')", lo=0, lo_open=True)
    relief_pressure_pa: float = spec("Pa", "cross-port relief valve setting (A->B and B->A)", lo=0, lo_open=True)
    relief_gain_m3_s_per_pa: float = spec("m^3/(s*Pa)", "relief valve pressure-flow gradient", lo=0, lo_open=True)
    valve_smoothing_pa: float = spec("Pa", "corner rounding of the valve characteristics", lo=0, lo_open=True)
    kind: str = spec("-", "'closed' (lines A/B, load, relief, check valves), 'open' (tank -> B, A -> orifice -> C -> K_v load -> 0 Pa): "
                     "presets of the fields here; 'elements': circuit.elements and circuit.connections",
                     choices=("closed", "open", "elements"))
    suction_conductance_m3_s_per_pa: float = spec("m^3/(s*Pa)", "kind = 'open': laminar conductance suction tank -> line B", lo=0, lo_open=True)
    line_conductance_m3_s_per_pa: float = spec("m^3/(s*Pa)", "kind = 'open': laminar orifice line A -> load node C", lo=0, lo_open=True)
    load_flow_coefficient_m3_s_per_sqrt_pa: float = spec("m^3/(s*Pa^0.5)", "kind = 'open': load orifice q = K_v sqrt(p_C)", lo=0, lo_open=True)
    connections: tuple[str, ...] = spec("-", "kind = 'elements': 'ELEMENT.PORT -> NODE' for every port (pump.A, pump.B too)",
                                        parse=_circuit.parse_connections, default=())
    elements: tuple[dict, ...] = spec("-", "kind = 'elements': [[circuit.elements]] tables (name, kind, parameters in SI)",
                                      parse=_circuit.parse_element_tables, default=())


#: TOML table name -> section, in file order.
SECTIONS: dict[str, type] = {
    "pump": PumpParams,
    "valve_plate": ValvePlateParams,
    "fluid": FluidParams,
    "circuit": CircuitParams,
}


def cross_check(p) -> None:
    """Checks across the pump's fields (raises :class:`ConfigError` naming the field and the fix)."""
    vp, pu, ci = p.valve_plate, p.pump, p.circuit
    if vp.kind == "geometric":
        closed = math.pi - vp.port_angle_rad - vp.window_angle_rad
        if closed < -0.5 * vp.window_angle_rad:
            raise ConfigError(
                f"valve_plate.port_angle_rad = {vp.port_angle_rad:.4g}: port + window ({vp.port_angle_rad + vp.window_angle_rad:.4g} rad) "
                f"exceed pi by more than half a window, so a chamber would connect A to B; shorten the ports"
            )
        if vp.smoothing_rad > 0.25 * vp.window_angle_rad:
            raise ConfigError(
                f"valve_plate.smoothing_rad = {vp.smoothing_rad:g}: must be at most a quarter of window_angle_rad "
                f"({vp.window_angle_rad:g}); try 0.0087 (0.5 deg)"
            )
    elif not vp.table_csv:
        raise ConfigError('valve_plate.table_csv is empty: kind = "table" needs a CSV angle_deg, area_suction_m2, area_delivery_m2')
    if pu.slipper_outer_radius_m <= pu.slipper_inner_radius_m:
        raise ConfigError(
            f"pump.slipper_outer_radius_m = {pu.slipper_outer_radius_m}: must exceed slipper_inner_radius_m = {pu.slipper_inner_radius_m}"
        )
    if pu.piston_diameter_m >= pu.pitch_radius_m * 2 * math.sin(math.pi / pu.piston_count):
        raise ConfigError(
            f"pump.piston_diameter_m = {pu.piston_diameter_m}: {pu.piston_count} pistons of this size do not fit on "
            f"pitch_radius_m = {pu.pitch_radius_m}; reduce the diameter or the piston count"
        )
    if ci.relief_pressure_pa <= ci.delivery_pressure_pa:
        raise ConfigError(
            f"circuit.relief_pressure_pa = {ci.relief_pressure_pa:g}: must exceed delivery_pressure_pa = "
            f"{ci.delivery_pressure_pa:g} (the relief valve protects the working pressure)"
        )
    if ci.kind == "elements":
        if not ci.elements:
            raise ConfigError('circuit.kind = "elements" but circuit.elements is empty; add [[circuit.elements]] tables '
                              '(or use a preset: kind = "closed" or "open")')
    elif ci.elements or ci.connections:
        raise ConfigError(f'circuit.elements / circuit.connections are given but circuit.kind = "{ci.kind}" (a preset); '
                          'set kind = "elements" to use them, or remove them')
    if ci.delivery_pressure_pa <= ci.charge_pressure_pa:
        raise ConfigError(
            f"circuit.delivery_pressure_pa = {ci.delivery_pressure_pa:g}: must exceed charge_pressure_pa = {ci.charge_pressure_pa:g}"
        )
