"""The axial piston pump in its closed circuit, as a composition of blocks.

    swash source (or the mechanism's plate) --angle, rate--> chambers (pump) <--line pressures-- circuit
    shaft speed source ------------------speed-------------> chambers --port flows--> circuit

The blocks: :mod:`~swashplate.systems.blocks.pump_chambers` (z chamber pressures + shaft angle, valve plate,
moments and shaft torque), :mod:`~swashplate.systems.blocks.pump_circuit` (lines A and B, load, relief and check
valves), :mod:`~swashplate.systems.blocks.pump_sources` (swash angle, shaft speed). :func:`pump_model` packs a
parameter set into those blocks (sizing the load for the working pressure); :func:`pump_system` composes them
into an :class:`~swashplate.systems.ode_system.OdeSystem` with the signal names the experiments use
(:data:`PUMP_ALIASES`); :mod:`swashplate.systems.coupled` puts the same chamber and circuit blocks under the
mechanism's swash plate. The lumped moment fit is in :mod:`swashplate.systems.pump_fit`, the input description in
:mod:`swashplate.systems.pump_inputs`, and the CSV tables are read by :mod:`swashplate.params.tables`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from ..physics.fluid import laminar_annulus_conductance, slipper_conductance
from ..physics.pump import geometric_displacement, piston_area
from .block import Block, aliases
from .blocks.flow_volumes import CONNECTIONS as VOLUME_CONNECTIONS
from .blocks.flow_volumes import flow_volumes
from .blocks.open_circuit import OPEN_CIRCUIT, open_circuit
from .blocks.pump_chambers import pump_chambers
from .blocks.pump_circuit import pump_circuit
from .blocks.pump_sources import shaft_speed, swash_source, swash_value
from .compose import System, compose, to_ode_system
from .ode_system import OdeSystem
from .pump_fit import LumpedMoment, lumped_moment_from_result
from .pump_inputs import SwashInput

__all__ = [
    "SwashInput",
    "PumpModel",
    "pump_model",
    "pump_system",
    "pump_composition",
    "start_states",
    "PUMP_CONNECTIONS",
    "pump_aliases",
    "pressure_check",
    "LumpedMoment",
    "lumped_moment_from_result",
]

#: The chambers and circuit wired to each other (block names ``pump`` and ``circuit``).
CIRCUIT_CONNECTIONS = (
    "circuit.line_a -> pump.line_a",
    "circuit.line_b -> pump.line_b",
    "pump.port_a_flow -> circuit.port_a",
    "pump.port_b_flow -> circuit.port_b",
    "shaft.speed -> pump.speed",
    "shaft.acceleration -> pump.shaft_acceleration",
)
#: The pump alone: its swash source ``swash`` drives the chambers.
PUMP_CONNECTIONS = CIRCUIT_CONNECTIONS + (
    "swash.angle -> pump.angle",
    "swash.rate -> pump.rate",
    "swash.acceleration -> pump.acceleration",
)
_RAD_TO_DEG = 180.0 / math.pi


@dataclass(frozen=True)
class PumpModel:
    """A parameter set packed into the pump's blocks: the chamber set ``pump``, the ``circuit``, the shaft speed
    source ``shaft`` and the swash source ``swash`` (used by the pump alone), with derived values."""

    z: int
    chambers: Block
    circuit: Block
    shaft: Block
    swash_block: Block
    displacement_m3: float
    swash: SwashInput
    accumulate: bool
    metadata: dict = field(default_factory=dict)

    @property
    def piston_area_m2(self) -> float:
        return self.chambers.param("area")

    @property
    def pitch_radius_m(self) -> float:
        return self.chambers.param("radius")

    @property
    def blocks(self) -> list[Block]:
        """The blocks a model with the mechanism adds (shaft speed, chambers, circuit)."""
        return [self.shaft, self.chambers, self.circuit]


def _leakage(params, leakage: bool | None) -> float:
    pu, fl = params.pump, params.fluid
    if leakage is False or pu.leakage_model == "off":
        return 0.0
    if pu.leakage_model == "lumped":
        return pu.chamber_leakage_m3_s_per_pa
    g = laminar_annulus_conductance(pu.piston_diameter_m, pu.piston_clearance_m, pu.piston_gap_length_m,
                                    fl.viscosity_pa_s, pu.piston_eccentricity)
    if pu.slipper_gap_m > 0:
        g += slipper_conductance(pu.slipper_gap_m, pu.slipper_inner_radius_m, pu.slipper_outer_radius_m,
                                 fl.viscosity_pa_s)
    return g


def pump_model(
    params,
    *,
    swash: SwashInput | float | None = None,
    speed_rad_s: float | None = None,
    delivery_pressure_pa: float | None = None,
    accumulate: bool = False,
    leakage: bool | None = None,
) -> PumpModel:
    """Pack the pump, valve plate, fluid and circuit sections of ``params`` into the pump's blocks.

    ``swash``: a :class:`SwashInput` or a constant angle in rad (default: ``swash_plate.max_angle_rad``).
    ``speed_rad_s`` and ``delivery_pressure_pa`` override the circuit section; ``leakage=False`` turns
    leakage off; ``accumulate=True`` adds the integrated flows (``displaced_volume_m3``, ...). The load orifice
    is sized so that the theoretical flow at the largest swash angle of the input drops ``delivery_pressure -
    charge_pressure`` across it (the actual flow is lower by the volumetric losses, and so is the pressure: about
    32 MPa for 35 at 18 deg); the loading valve (``load_kind = "relief"``) holds the line at ``delivery_pressure``
    (its setting is lowered by the override at that flow).
    """
    from ..params.files import referenced_files
    from ..params.tables import read_speed_table, read_valve_plate_table

    pu, vp, fl, ci = params.pump, params.valve_plate, params.fluid, params.circuit
    gmax = params.swash_plate.max_angle_rad
    if swash is None:
        swash = SwashInput.constant(gmax)
    elif not isinstance(swash, SwashInput):
        swash = SwashInput.constant(float(swash))
    if swash.max_abs_angle() > gmax + 1e-9:
        raise ConfigError(
            f"swash angle {math.degrees(swash.max_abs_angle()):.4g} deg: beyond swash_plate.max_angle_rad = "
            f"{math.degrees(gmax):.4g} deg; command at most that"
        )
    omega = ci.shaft_speed_rad_s if speed_rad_s is None else float(speed_rad_s)
    if not (math.isfinite(omega) and omega >= 0):
        raise ConfigError(f"shaft speed {omega!r} rad/s: must be a finite number >= 0")
    p_set = ci.delivery_pressure_pa if delivery_pressure_pa is None else float(delivery_pressure_pa)
    if not (math.isfinite(p_set) and ci.charge_pressure_pa < p_set < ci.relief_pressure_pa):
        raise ConfigError(
            f"delivery pressure {p_set / 1e6:.4g} MPa: must lie between circuit.charge_pressure_pa "
            f"({ci.charge_pressure_pa / 1e6:g} MPa) and circuit.relief_pressure_pa ({ci.relief_pressure_pa / 1e6:g} MPa)"
        )
    z = pu.piston_count
    area = piston_area(pu.piston_diameter_m)
    R = pu.pitch_radius_m
    disp = geometric_displacement(z, pu.piston_diameter_m, R, gmax)
    g_leak = _leakage(params, leakage)
    files = referenced_files(params)
    table = read_valve_plate_table(files["valve_plate.table_csv"]) if vp.kind == "table" else None
    if ci.speed_table_csv and speed_rad_s is None:
        shaft = shaft_speed(omega, *read_speed_table(files["circuit.speed_table_csv"]))
    else:
        shaft = shaft_speed(omega)

    g_size = swash.max_abs_angle()
    q_size = z * area * 2 * R * math.tan(g_size) * omega / (2 * math.pi)
    load_cda = q_size / math.sqrt(2 * (p_set - ci.charge_pressure_pa) / fl.density_kg_m3)
    # loading valve: its setting is lowered by the override at the sizing flow, so the line sits at p_set
    load_setting = max(p_set - ci.charge_pressure_pa - q_size / ci.load_valve_gain_m3_s_per_pa, 0.0)
    chambers = pump_chambers(params, area=area, v0=pu.dead_volume_m3 + area * R * math.tan(gmax), leakage=g_leak,
                             table=table)
    if ci.kind == "open":
        circuit = open_circuit(params, load_setting=p_set - ci.charge_pressure_pa)
    else:
        circuit = pump_circuit(params, load_cd_area=load_cda, load_setting=load_setting)
    return PumpModel(
        z=z,
        chambers=chambers,
        circuit=circuit,
        shaft=shaft,
        swash_block=swash_source(swash),
        displacement_m3=disp,
        swash=swash,
        accumulate=accumulate,
        metadata={
            "displacement_m3_per_rev": disp,
            "delivery_pressure_pa": p_set,
            "shaft_speed_rad_s": omega,
            "charge_pressure_pa": ci.charge_pressure_pa,
            "chamber_leakage_m3_s_per_pa": g_leak,
            "load_orifice_cd_area_m2": load_cda,
            "port_smoothing_rad": vp.smoothing_rad,
        },
    )


def start_states(model: PumpModel, gamma: float, shaft_angle_rad: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """A start near the periodic regime at swash angle ``gamma``: the delivering line at the working pressure,
    the other at charge pressure, each chamber at the pressure of the port it faces (nearest port inside a
    bridge). Returns the chamber block's and the circuit block's initial states."""
    ci = model.circuit
    p_lo = ci.param("charge_pressure")
    p_hi = ci.param("load_setting") + p_lo
    p_a, p_b = (p_hi, p_lo) if gamma > 0 else ((p_lo, p_hi) if gamma < 0 else (p_lo, p_lo))
    timing = model.chambers.param("timing")
    x_ch = np.zeros(1 + model.z)
    x_ch[0] = shaft_angle_rad
    for i in range(model.z):
        phii = (shaft_angle_rad + 2 * math.pi * i / model.z - timing) % (2 * math.pi)
        x_ch[1 + i] = p_a if phii < math.pi else p_b
    if model.circuit.spec is OPEN_CIRCUIT:  # load node C just below the delivery line
        return x_ch, np.array([p_a, p_b, p_a - 0.004 * (p_a - p_lo)])
    return x_ch, np.array([p_a, p_b])


def pump_aliases(model: PumpModel, *, swash: str | None = "swash") -> dict[str, tuple[str, float]]:
    """The pump's signals under the names of traces and reports (``swash``: the block giving angle and rate)."""
    a = aliases(
        shaft_angle_rad="pump.shaft_angle", delivery_flow_m3_s="pump.port_a_flow",
        delivery_pressure_pa="circuit.line_a", line_a_pressure_pa="circuit.line_a", line_b_pressure_pa="circuit.line_b",
        swash_moment_nm="pump.moment", port_a_flow_m3_s="pump.port_a_flow", port_b_flow_m3_s="pump.port_b_flow",
        leakage_flow_m3_s="pump.leakage_flow", displacement_flow_m3_s="pump.displacement_flow",
        swash_moment_pressure_nm="pump.moment_pressure", swash_moment_inertia_nm="pump.moment_inertia",
        swash_moment_friction_nm="pump.moment_friction", shaft_torque_nm="pump.shaft_torque",
        piston_inertia_at_pivot_kg_m2="pump.reflected_inertia", compression_flow_m3_s="pump.compression_flow",
        load_flow_m3_s="circuit.load_flow", relief_flow_m3_s="circuit.relief_flow",
        check_flow_a_m3_s="circuit.check_flow_a", check_flow_b_m3_s="circuit.check_flow_b",
        shaft_speed_rad_s="shaft.speed")
    if swash is not None:
        a["swash_angle_rad"] = (f"{swash}.angle", 1.0)
        a["swash_angle_deg"] = (f"{swash}.angle", _RAD_TO_DEG)
        a["swash_rate_rad_s"] = (f"{swash}.rate", 1.0)
    a.update({f"chamber_pressure_{i + 1}_pa": (f"pump.pressure_{i + 1}", 1.0) for i in range(model.z)})
    if model.accumulate:
        a.update({f"{n}_volume_m3": (f"volumes.{n}", 1.0) for n in ("displaced", "port_a", "port_b", "leakage")})
    return a


def pressure_check(model: PumpModel, system: System):
    """A guard on sampled states: a chamber or line pressure far above the relief setting (diverged)."""
    idx = [system.state_index(f"pump.pressure_{i + 1}") for i in range(model.z)]
    idx += [system.state_index("circuit.line_a"), system.state_index("circuit.line_b")]
    limit = 5.0 * model.circuit.param("relief_setting") + 1e8

    def check(t, Y):
        pmax = float(np.max(Y[idx]))
        if pmax > limit:
            return f"a pressure reached {pmax / 1e6:.4g} MPa (far above the relief setting): the model diverged; try a tighter rtol"
        return None

    return check


def pump_composition(model: PumpModel, t0: float = 0.0, name: str = "pump") -> System:
    """The pump alone as a :class:`System` (swash source, shaft speed, chambers, circuit[, volumes]), starting
    near its periodic regime (:func:`start_states`) at the swash angle at ``t0``."""
    gamma = swash_value(t0, model.swash_block.p)[0]
    x_ch, x_ci = start_states(model, gamma)
    blocks = [model.swash_block, model.shaft, Block(model.chambers.name, model.chambers.spec, model.chambers.p, x_ch),
              Block(model.circuit.name, model.circuit.spec, model.circuit.p, x_ci)]
    conns = list(PUMP_CONNECTIONS)
    if model.accumulate:
        blocks.append(flow_volumes())
        conns += list(VOLUME_CONNECTIONS)
    return compose(blocks, conns, name=name)


def pump_system(model: PumpModel, y0: np.ndarray | None = None, name: str = "pump") -> OdeSystem:
    """The pump + circuit as an :class:`OdeSystem` (one generated, compiled kernel; its compiled finite-difference
    Jacobian on ``OdeSystem.jac``; named outputs :func:`pump_aliases`)."""
    system = pump_composition(model, name=name)
    return to_ode_system(
        system,
        y0=y0,
        aliases=pump_aliases(model),
        breakpoints=model.swash.breakpoints(),
        check=pressure_check(model, system),
        metadata=dict(model.metadata),
        fd_jacobian=True,
    )
