"""The electromechanical mechanism driving the per-chamber pump: one composition, one generated kernel.

    mechanism (systems/models/mechanism.py) + shaft speed + chambers (pump) + circuit

Coupling (model-spec §1.4, §3): the pump's chambers see the plate's swash angle and rate; the plate sees the
pump's moment (pressure + piston inertia + slipper friction, positive increases gamma) through the moment sum,
beside any external moment input. The pistons' axial inertia enters through the reflected inertia ``J_add``
added to the plate's inertia, with the chambers' swash-acceleration input left at zero: no algebraic loop (see
:mod:`~swashplate.systems.blocks.pump_chambers`).
"""

from __future__ import annotations

from ..block import Block, block_output
from ..compose import System, to_ode_system
from ..ode_system import OdeSystem
from .electromechanical import MechanismInputs, check_initial_angle, divergence_check, input_breakpoints
from .mechanism import equilibrium_state, mechanism_signals, mechanism_system
from .pump import PUMP_AUTO_METHOD, PumpModel, pump_signals, start_states

__all__ = ["build_coupled", "coupled_system", "coupled_signals", "PLATE_CONNECTIONS", "pump_start"]

#: The plate and the pump's chambers joined.
PLATE_CONNECTIONS = (
    "plate.angle -> pump.angle",
    "plate.rate -> pump.rate",
    "pump.moment -> moments.pump",
    "pump.reflected_inertia -> plate.extra_inertia",
)


def pump_start(pump: PumpModel, angle_rad: float, t0: float) -> tuple[list[Block], float]:
    """The pump's blocks at their near-periodic start (at the pump model's own swash angle at ``t0``) and their
    moment on the plate at rest at ``angle_rad``."""
    from ..blocks.swash_source import swash_value

    # the kernel's Python body: one value, and the coupled system (the plate drives the pump) never compiles the
    # swash source, so its start does not compile it either (the same number as the compiled kernel's)
    python_body = getattr(swash_value, "py_func", swash_value)  # the function itself under NUMBA_DISABLE_JIT
    chambers, circuit = start_states(pump, float(python_body(t0, pump.swash_block.p)[0]))
    shaft = block_output(pump.shaft, t0)
    line = {ab: block_output(circuit.block(node), t0)["pressure"] for ab, node in (("a", circuit.node_a),
                                                                                    ("b", circuit.node_b))}
    m = block_output(chambers, t0, {"angle": angle_rad, "speed": shaft["speed"],
                                    "shaft_acceleration": shaft["acceleration"], "line_a": line["a"],
                                    "line_b": line["b"]})["moment"]
    return [pump.shaft, chambers, *circuit.blocks], m


def coupled_signals(system: System, pump: PumpModel) -> dict[str, tuple[str, float]]:
    """The mechanism's user-facing signal names plus the pump's (the plate gives the swash angle)."""
    return {**mechanism_signals(system), **pump_signals(pump, swash=None)}


def coupled_system(params, inputs: MechanismInputs, pump: PumpModel, *, initial_angle_rad: float = 0.0,
                   friction=True, t0: float = 0.0, piezo=True, extra_blocks=(), extra_connections=(),
                   name: str = "electromechanical+pump") -> System:
    """Mechanism + pump as a :class:`System` at its start: the pump near its periodic regime, the mechanism at
    static equilibrium under the pump's moment (and the load) at ``t0``. ``piezo=False`` leaves the screw's piezo
    force input to a block of ``extra_blocks`` (the piezo stack; it starts de-energised)."""
    check_initial_angle(params, initial_angle_rad)
    pump_blocks, m_pump0 = pump_start(pump, initial_angle_rad, t0)
    system = mechanism_system(
        params, command=inputs.command_rad, load=inputs.load_moment_nm,
        piezo=inputs.piezo_force_n if piezo else None, friction=friction,
        extra_blocks=pump_blocks + list(extra_blocks),
        extra_connections=list(PLATE_CONNECTIONS) + list(pump.connections) + list(extra_connections), name=name,
    )
    m0 = m_pump0 + float(inputs.load_moment_nm(t0)[0])
    f_pzt0 = float(inputs.piezo_force_n(t0)[0]) if piezo else 0.0
    return system.with_x0(equilibrium_state(system, initial_angle_rad, m0, f_pzt0))


def build_coupled(
    params,
    inputs: MechanismInputs,
    pump: PumpModel,
    *,
    initial_angle_rad: float = 0.0,
    friction: bool = True,
    t0: float = 0.0,
    name: str = "electromechanical+pump",
) -> OdeSystem:
    """Assemble mechanism + pump. The pump starts from its near-periodic initial state at ``initial_angle_rad``
    and the mechanism from static equilibrium under the pump's moment at that instant."""
    system = coupled_system(params, inputs, pump, initial_angle_rad=initial_angle_rad, friction=friction, t0=t0,
                            name=name)
    return to_ode_system(
        system,
        aliases=coupled_signals(system, pump),
        breakpoints=input_breakpoints(inputs.command_rad, inputs.load_moment_nm, inputs.piezo_force_n),
        check=divergence_check(params, system),
        auto_method=PUMP_AUTO_METHOD,  # Rodas4, with the composed Jacobian (OdeSystem.composed_jacobian)
        metadata={"friction": friction, "pump": pump.metadata},
    )
