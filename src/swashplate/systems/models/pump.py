"""The axial piston pump in its circuit, as a composition of blocks.

    swash source (or the mechanism's plate) --angle, rate--> chambers (pump) <--node pressures-- circuit
    shaft speed source ------------------speed-------------> chambers --port flows--> circuit

The blocks: :mod:`~swashplate.systems.blocks.pump_chambers` (z chamber pressures + shaft angle, valve plate,
moments and shaft torque), the circuit's nodes and elements (:mod:`~swashplate.systems.models.circuit`: the preset
``circuit.kind = "closed"`` / ``"open"`` or the element list of ``kind = "elements"``),
:mod:`~swashplate.systems.blocks.swash_source` and :mod:`~swashplate.systems.blocks.shaft_speed`. :func:`pump_model` packs a parameter
set into those blocks (sizing a preset's load for the working pressure); :func:`pump_system` composes them into an
:class:`~swashplate.systems.ode_system.OdeSystem` with the signal names the experiments use
(:func:`pump_signals`); :mod:`swashplate.systems.models.coupled` puts the same chamber and circuit blocks under the
mechanism's swash plate. The lumped moment fit is in :mod:`swashplate.systems.models.pump_fit`, the input description in
:mod:`swashplate.systems.pump_inputs`, and the CSV tables are read by :mod:`swashplate.params.tables`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ...errors import ConfigError, SwashplateWarning
from ...physics.fluid import effective_bulk_modulus, laminar_annulus_conductance, slipper_conductance
from ...physics.pump import geometric_displacement, piston_area
from ..block import Block, aliases
from ..blocks.flow_volumes import CONNECTIONS as VOLUME_CONNECTIONS
from ..blocks.flow_volumes import flow_volumes
from ..blocks.pump_chambers import pump_chambers
from ..blocks.shaft_speed import shaft_speed
from ..blocks.swash_source import swash_source, swash_value
from ..compose import System, compose, to_ode_system
from ..ode_system import OdeSystem
from ..pump_inputs import SwashInput
from .circuit import CircuitModel, build_circuit, steady_state
from .circuit_network import element_network, network, preset_elements
from .pump_fit import LumpedMoment, lumped_moment_from_result

__all__ = [
    "SwashInput",
    "PumpModel",
    "pump_model",
    "pump_system",
    "pump_composition",
    "start_states",
    "PUMP_CONNECTIONS",
    "SHAFT_CONNECTIONS",
    "port_flow_estimate",
    "pump_signals",
    "line_signals",
    "pressure_check",
    "LumpedMoment",
    "lumped_moment_from_result",
]

#: The shaft speed source ``shaft`` drives the chambers ``pump`` (the circuit's connections come with its blocks:
#: :attr:`PumpModel.connections`).
SHAFT_CONNECTIONS = (
    "shaft.speed -> pump.speed",
    "shaft.acceleration -> pump.shaft_acceleration",
)
#: The pump alone: its swash source ``swash`` drives the chambers.
PUMP_CONNECTIONS = (
    "swash.angle -> pump.angle",
    "swash.rate -> pump.rate",
    "swash.acceleration -> pump.acceleration",
)
_RAD_TO_DEG = 180.0 / math.pi
#: The integrator ``method="auto"`` picks for every model with the per-chamber pump: the pump alone
#: (:func:`pump_system`, its ``jac_kernel`` the composed chain-rule Jacobian of the chambers' and circuit's
#: hand-derived ones) and the models under the mechanism (``coupled.py``, ``compensated.py``: the Rodas4 backend
#: takes their ``composed_jacobian``, every block on those paths hand-derived, :mod:`~swashplate.systems.jacobian`).
#: Rodas4 (order 4, a fresh Jacobian every step) works at the systems' own absolute tolerances, where ROS34PW2
#: needs atol / 100 on these models (``ROSW_ATOL_FACTOR``), so it takes far fewer steps, every golden number
#: within 1e-4 of the reference (README, "Benchmarks"). It also keeps the 9-piston ripple right on very stiff oil,
#: where ROS34PW2 overstates it (tests/test_pump_system.py). The mechanism alone takes Rodas4 at atol x 0.3
#: (``systems/electromechanical.MECHANISM_AUTO_METHOD``): at atol x 1 it misses the step's peak nut deflection by 2.2e-4.
PUMP_AUTO_METHOD = "Rodas4"


@dataclass(frozen=True)
class PumpModel:
    """A parameter set packed into the pump's blocks: the chamber set ``pump``, the ``circuit`` (its blocks and
    connections, :mod:`swashplate.systems.models.circuit`), the shaft speed source ``shaft`` and the swash source
    ``swash`` (used by the pump alone), with derived values."""

    z: int
    chambers: Block
    circuit: CircuitModel
    shaft: Block
    swash_block: Block
    displacement_m3: float
    swash: SwashInput
    accumulate: bool
    start_high_pa: float | None = None  # a preset's documented start of the delivering line (None: steady state)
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
        return [self.shaft, self.chambers, *self.circuit.blocks]

    @property
    def connections(self) -> tuple[str, ...]:
        """Shaft -> chambers <-> circuit (what a model with the mechanism adds besides the plate's links)."""
        return SHAFT_CONNECTIONS + self.circuit.connections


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
    leakage off; ``accumulate=True`` adds the integrated flows (``displaced_volume_m3``, ...). The circuit is the
    preset ``circuit.kind = "closed"`` / ``"open"`` (:func:`swashplate.systems.models.circuit_network.preset_elements`) or the
    element list of ``kind = "elements"`` (whose elements set the pressures: ``delivery_pressure_pa`` then only
    seeds the start). The closed preset's load orifice is sized so that the theoretical flow at the largest swash
    angle of the input drops ``delivery_pressure - charge_pressure`` across it (the actual flow is lower by the
    volumetric losses, and so is the pressure: about 32 MPa for 35 at 18 deg); the loading valve (``load_kind =
    "relief"``) holds the line at ``delivery_pressure`` (its setting is lowered by the override at that flow).
    """
    from ...params.files import referenced_files
    from ...params.tables import read_speed_table, read_valve_plate_table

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
    if ci.kind == "elements":
        net, start_high = element_network(ci), None
        if delivery_pressure_pa is not None and abs(p_set - ci.delivery_pressure_pa) > 1e-9 * p_set:
            warnings.warn(SwashplateWarning(
                f"working pressure {p_set / 1e6:.4g} MPa: circuit.kind = \"elements\" sets its pressures by its "
                "elements; the value only seeds the start (change the load element to change the pressure)"),
                stacklevel=2)
    else:
        net = network(*preset_elements(ci, load_cd_area=load_cda, load_setting=load_setting, density=fl.density_kg_m3,
                                       transition=fl.orifice_transition_pa))
        # the presets' documented starts: the loading valve's setting, the open circuit's start value p_set;
        # an orifice load starts at its steady state (start_states)
        if ci.kind == "open":
            start_high = (p_set - ci.charge_pressure_pa) + ci.charge_pressure_pa
        else:
            start_high = load_setting + ci.charge_pressure_pa if ci.load_kind == "relief" else None
    circuit = build_circuit(params, net, preset=ci.kind)
    return PumpModel(
        z=z,
        chambers=chambers,
        circuit=circuit,
        shaft=shaft,
        swash_block=swash_source(swash),
        displacement_m3=disp,
        swash=swash,
        accumulate=accumulate,
        start_high_pa=start_high,
        metadata={
            "displacement_m3_per_rev": disp,
            "delivery_pressure_pa": p_set,
            "shaft_speed_rad_s": omega,
            "charge_pressure_pa": ci.charge_pressure_pa,
            "chamber_leakage_m3_s_per_pa": g_leak,
            "load_orifice_cd_area_m2": load_cda,
            "port_smoothing_rad": vp.smoothing_rad,
            "circuit": ci.kind,
        },
    )


def port_flow_estimate(model: PumpModel, gamma: float, p_high: float, p_low: float, omega: float) -> tuple[float, float]:
    """The mean flows (into the delivering line, out of the suction line) of the pump at swash angle ``gamma``
    between ``p_high`` and ``p_low``, m^3/s: per stroke a chamber delivers ``V_bdc (1 - ε) - V_tdc`` and draws
    ``V_bdc - V_tdc (1 + ε)``, with ``ε = ∫ dp / K(p)`` from ``p_low`` to ``p_high`` the oil's compression, less
    (delivering) and plus (suction) the leakage of the half of the chambers on each side."""
    ch = model.chambers
    n = abs(omega) / (2 * math.pi)
    stroke = ch.param("area") * ch.param("radius") * math.tan(abs(gamma))
    v_bdc, v_tdc = ch.param("v0") + stroke, ch.param("v0") - stroke
    ps = np.linspace(min(p_low, p_high), max(p_low, p_high), 65)
    k = np.array([effective_bulk_modulus(float(q), ch.param("bulk_modulus"), ch.param("air_fraction"),
                                         ch.param("air_reference_pressure"), ch.param("polytropic_index"),
                                         ch.param("cavitation_pressure")) for q in ps])
    eps = float(np.trapezoid(1.0 / k, ps))
    g, pc, z = ch.param("leakage"), ch.param("case_pressure"), model.z
    q_del = n * z * (v_bdc * (1 - eps) - v_tdc) - 0.5 * z * g * (p_high - pc)
    q_suc = n * z * (v_bdc - v_tdc * (1 + eps)) + 0.5 * z * g * (p_low - pc)
    return q_del, q_suc


def start_states(model: PumpModel, gamma: float, shaft_angle_rad: float = 0.0) -> tuple[Block, CircuitModel]:
    """A start near the periodic regime at swash angle ``gamma``: the circuit at its steady state for the pump's
    mean port flows (:func:`port_flow_estimate`, the delivering line at the load's pressure; the presets with a
    loading valve or the open circuit keep their documented start: the valve's setting, ``delivery_pressure_pa``),
    each chamber at the pressure of the port it faces (nearest port inside a bridge). Returns the chamber
    block with its start states and the circuit with its start pressures."""
    cm = model.circuit
    p_lo = model.metadata["charge_pressure_pa"]
    omega = model.metadata["shaft_speed_rad_s"]
    if model.start_high_pa is not None:
        p_hi = model.start_high_pa
        p_a, p_b = (p_hi, p_lo) if gamma > 0 else ((p_lo, p_hi) if gamma < 0 else (p_lo, p_lo))
        pressures = {cm.node_a: p_a, cm.node_b: p_b}
        if "node_c" in cm.volume_nodes():  # open circuit: load node C just below the delivery line
            pressures["node_c"] = p_a - 0.004 * (p_a - p_lo)
    else:
        deliver, suction = ("A", "B") if gamma >= 0 else ("B", "A")
        node_of = {"A": cm.node_a, "B": cm.node_b}
        pressures = {n: p_lo for n in cm.volume_nodes()}
        pressures[node_of[deliver]] = model.metadata["delivery_pressure_pa"]
        for _ in range(3):  # the flows depend on the pressures they set (compression, leakage)
            q_del, q_suc = port_flow_estimate(model, gamma, pressures[node_of[deliver]], pressures[node_of[suction]],
                                              omega)
            if q_del <= 0.0:  # no net delivery (zero or a small angle): nothing loads the line
                pressures[node_of[deliver]] = pressures[node_of[suction]]
                q_del, q_suc = port_flow_estimate(model, gamma, pressures[node_of[deliver]],
                                                  pressures[node_of[suction]], omega)
            pressures = steady_state(cm, {deliver: q_del, suction: -q_suc}, omega, pressures)
    timing = model.chambers.param("timing")
    p_a, p_b = pressures[cm.node_a], pressures[cm.node_b]
    start = {"shaft_angle": shaft_angle_rad}
    for i in range(model.z):
        phii = (shaft_angle_rad + 2 * math.pi * i / model.z - timing) % (2 * math.pi)
        start[f"pressure_{i + 1}"] = p_a if phii < math.pi else p_b
    return model.chambers.with_x0(**start), cm.with_start(pressures)


def pump_signals(model: PumpModel, *, swash: str | None = "swash") -> dict[str, tuple[str, float]]:
    """The pump's signals under their user-facing names (``swash``: the block giving angle and rate), name ->
    (block output, scale): the ports' flows, the moments, the chambers; the circuit's ``<node>_pressure_pa`` and
    ``<element>_flow_m3_s`` beside them (the lines on ports A and B: :func:`line_signals`)."""
    cm = model.circuit
    a = aliases(
        shaft_angle_rad="pump.shaft_angle",
        swash_moment_nm="pump.moment", port_a_flow_m3_s="pump.port_a_flow", port_b_flow_m3_s="pump.port_b_flow",
        leakage_flow_m3_s="pump.leakage_flow", displacement_flow_m3_s="pump.displacement_flow",
        swash_moment_pressure_nm="pump.moment_pressure", swash_moment_inertia_nm="pump.moment_inertia",
        swash_moment_friction_nm="pump.moment_friction", shaft_torque_nm="pump.shaft_torque",
        piston_inertia_at_pivot_kg_m2="pump.reflected_inertia", compression_flow_m3_s="pump.compression_flow",
        shaft_speed_rad_s="shaft.speed")
    if swash is not None:
        a["swash_angle_rad"] = (f"{swash}.angle", 1.0)
        a["swash_angle_deg"] = (f"{swash}.angle", _RAD_TO_DEG)
        a["swash_rate_rad_s"] = (f"{swash}.rate", 1.0)
    a.update({f"chamber_pressure_{i + 1}_pa": (f"pump.pressure_{i + 1}", 1.0) for i in range(model.z)})
    if model.accumulate:
        a.update({f"{n}_volume_m3": (f"volumes.{n}", 1.0) for n in ("displaced", "port_a", "port_b", "leakage")})
    return {**cm.aliases(), **a}


def line_signals(model: PumpModel) -> tuple[str, str]:
    """The user-facing names of the pressures on ports A and B: the circuit's ``<node>_pressure_pa`` of the nodes
    the ports connect to (``line_a_pressure_pa`` and ``line_b_pressure_pa`` in the presets)."""
    cm = model.circuit
    name = {q: n for n, (q, _) in cm.aliases().items()}
    return name[cm.pressure_signal(cm.node_a)], name[cm.pressure_signal(cm.node_b)]


def pressure_check(model: PumpModel, system: System):
    """A guard on sampled states: a chamber or line pressure far above the highest setting (diverged)."""
    idx = [system.state_index(f"pump.pressure_{i + 1}") for i in range(model.z)]
    idx += [system.state_index(model.circuit.pressure_signal(n)) for n in model.circuit.volume_nodes()]
    limit = 5.0 * max(model.circuit.highest_setting_pa(), model.metadata["delivery_pressure_pa"]) + 1e8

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
    chambers, circuit = start_states(model, gamma)
    blocks = [model.swash_block, model.shaft, chambers, *circuit.blocks]
    conns = list(PUMP_CONNECTIONS) + list(SHAFT_CONNECTIONS) + list(circuit.connections)
    if model.accumulate:
        blocks.append(flow_volumes())
        conns += list(VOLUME_CONNECTIONS)
    return compose(blocks, conns, name=name)


def pump_system(model: PumpModel, y0: np.ndarray | None = None, name: str = "pump",
                jacobian: str = "fd") -> OdeSystem:
    """The pump + circuit as an :class:`OdeSystem` (one generated, compiled kernel; named outputs
    :func:`pump_signals`). ``OdeSystem.jac``: ``jacobian="fd"`` the compiled forward-difference Jacobian (what
    the golden cases' LSODA runs use), ``"analytic"`` the composed one (chambers and circuit elements
    hand-derived, :mod:`swashplate.systems.jacobian`). The compiled integrators always get the composed one
    (``OdeSystem.jac_kernel``), and ``method="auto"`` is :data:`PUMP_AUTO_METHOD`."""
    if jacobian not in ("fd", "analytic"):
        raise ValueError(f"pump_system: jacobian={jacobian!r}, allowed 'fd', 'analytic'")
    system = pump_composition(model, name=name)
    return to_ode_system(
        system,
        y0=y0,
        aliases=pump_signals(model),
        breakpoints=model.swash.breakpoints(),
        check=pressure_check(model, system),
        metadata=dict(model.metadata),
        jacobian=jacobian == "analytic",
        fd_jacobian=jacobian == "fd",
        compiled_jacobian=True,
        auto_method=PUMP_AUTO_METHOD,
    )
