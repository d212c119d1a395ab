"""The electromechanical mechanism as a composition of blocks (model-spec §1).

    command -> position PID -> speed PI -> current PI -> motor + coupling + screw (drive)
            -> ball screw chain + double nut (screw) -> nut + swash plate (plate) <- moments (load, pump, lumped)
                                                       nut friction (nut) on the plate's nut velocity

:func:`mechanism_blocks` gives the blocks and :data:`CONNECTIONS` the wiring; a variant is the same list with one
block swapped (``friction=dahl_nut(params)``, another controller) or a connection opened
(:meth:`~swashplate.systems.compose.System.opened`). :func:`equilibrium_state` is the static equilibrium at a swash
angle under a moment and a piezo force.

A signal has two names: its block-qualified name in the composed system (``plate.angle``, ``drive.current``), which
the wiring, the states and the start values use, and one unit-suffixed name for the user (``swash_angle_deg``,
``motor_current_a``), which experiments, traces, reports and the FMU read. :data:`MECHANISM_SIGNALS` maps the second
to the first; :func:`mechanism_signals` gives the table for a system's controller and feedback.
"""

from __future__ import annotations

import math

from scipy.optimize import brentq

from ...errors import ConfigError
from ...physics.ball_screw import chain_force
from ...physics.swash_plate import angle_derivatives, angle_from_nut, nut_from_angle
from ..block import Block, aliases
from ..blocks.ball_screw import ball_screw, linear_chain
from ..blocks.current_pi import current_pi
from ..blocks.drive import motor_drive
from ..blocks.lugre_nut import lugre_nut
from ..blocks.lumped_pump import lumped_pump
from ..blocks.moment_sum import moment_sum
from ..blocks.position_pid import position_pid, single_pid
from ..blocks.sensors import motor_encoder
from ..blocks.sources import signal_source
from ..blocks.speed_pi import speed_pi
from ..blocks.swash_plate import swash_plate
from ..blocks.swash_plate_backlash import SWASH_PLATE_BACKLASH, swash_plate_backlash
from ..blocks.swash_plate_backlash import initial_state as backlash_initial_state
from ..compose import System, compose
from ..signals import Signal

__all__ = ["CONNECTIONS", "CONTROLLER_CONNECTIONS", "FEEDBACK_CONNECTIONS", "PLANT_CONNECTIONS", "mechanism_blocks",
           "mechanism_system", "equilibrium_state", "MECHANISM_SIGNALS", "SWASH_SIGNALS", "LUMPED_CONNECTIONS",
           "mechanism_signals", "drive_current_limit"]

#: The plant's wiring (drive, screw, nut, plate, moments), whatever the controller.
PLANT_CONNECTIONS = (
    "screw.drive_force -> drive.axial_force",
    "screw.preload -> drive.preload",
    "drive.screw_speed -> screw.screw_speed",
    "plate.nut_position -> screw.nut_position",
    "plate.nut_velocity -> screw.nut_velocity",
    "piezo.value -> screw.piezo_force",
    "plate.nut_velocity -> nut.velocity",
    "screw.drive_force -> plate.drive_force",
    "nut.force -> plate.friction_force",
    "moments.moment -> plate.moment",
    "load.value -> moments.external",
    "plate.lever_gain -> moments.lever_gain",
)
#: The controller's wiring per ``controller.architecture`` (the measured angle is wired by the feedback choice).
CONTROLLER_CONNECTIONS = {
    "cascade": (
        "command.value -> position.angle_cmd",
        "position.speed_cmd -> speed.speed_cmd",
        "drive.motor_speed -> speed.speed",
        "speed.current_cmd -> current.current_cmd",
        "drive.current -> current.current",
        "drive.motor_speed -> current.speed",
        "current.voltage -> drive.voltage",
    ),
    "pid_current": (
        "command.value -> position.angle_cmd",
        "position.command -> current.current_cmd",
        "drive.current -> current.current",
        "drive.motor_speed -> current.speed",
        "current.voltage -> drive.voltage",
    ),
    "pid_voltage": (
        "command.value -> position.angle_cmd",
        "position.command -> drive.voltage",
    ),
}
FEEDBACK_CONNECTIONS = {
    "swash_angle": ("plate.angle -> position.angle",),
    "motor_encoder": (
        "plate.nut_position -> encoder.nut_position",
        "screw.chain_deflection -> encoder.chain_deflection",
        "drive.coupling_twist -> encoder.coupling_twist",
        "encoder.angle -> position.angle",
    ),
}
#: The default (cascade, swash-angle feedback) wiring.
CONNECTIONS = CONTROLLER_CONNECTIONS["cascade"] + FEEDBACK_CONNECTIONS["swash_angle"] + PLANT_CONNECTIONS
LUMPED_CONNECTIONS = ("plate.angle -> lumped.angle", "lumped.moment -> moments.lumped")

#: The command and the swash plate's angle under their user-facing names (every mechanism: this one, the valve's):
#: name -> (block output, scale).
SWASH_SIGNALS = {"command_deg": ("command.value", 180.0 / math.pi),
                 **aliases(swash_angle_deg="plate.angle_deg", swash_angle_rad="plate.angle")}
#: The mechanism's signals under their user-facing names (what experiments, traces, reports and the FMU read):
#: name -> (block output, scale).
MECHANISM_SIGNALS = {**SWASH_SIGNALS, **aliases(
    nut_position_m="plate.nut_position", nut_velocity_m_s="plate.nut_velocity", motor_speed_rad_s="drive.motor_speed",
    screw_speed_rad_s="drive.screw_speed", motor_current_a="drive.current", motor_voltage_v="current.voltage",
    motor_torque_nm="drive.motor_torque", current_command_a="speed.current_cmd",
    speed_command_rad_s="position.speed_cmd", drive_force_n="screw.drive_force", friction_force_n="nut.force",
    load_moment_nm="moments.moment", load_force_n="moments.force", stiffness_n_per_m="screw.stiffness",
    nut_deflection_m="screw.nut_deflection", chain_deflection_m="screw.chain_deflection", preload_n="screw.preload",
    piezo_force_n="screw.piezo_force", coupling_torque_nm="drive.coupling_torque")}


def mechanism_signals(system: System) -> dict[str, tuple[str, float]]:
    """:data:`MECHANISM_SIGNALS` for this system's controller and feedback: the single PID's output is the current
    command (``pid_current``) or the voltage (``pid_voltage``); signals of absent loops are left out; the motor
    encoder's angle and the two-body plate's joint are added where the system has them."""
    names = set(system.output_names)
    out = {k: v for k, v in MECHANISM_SIGNALS.items() if v[0] in names}
    if "position.command" in names:
        out["current_command_a" if "current.voltage" in names else "motor_voltage_v"] = ("position.command", 1.0)
    if "encoder.angle" in names:
        out["measured_angle_deg"] = ("encoder.angle", 180.0 / math.pi)
    if "plate.joint_force" in names:  # the two-body plate (joint backlash)
        out["joint_force_n"] = ("plate.joint_force", 1.0)
        out["joint_deflection_m"] = ("plate.joint_deflection", 1.0)
    return out


def mechanism_blocks(params, *, command: Signal, load: Signal, piezo: Signal | None = None, friction=True,
                     lumped=None, pump_speed_rad_s: float = 0.0) -> list[Block]:
    """The mechanism's blocks. ``friction``: True/False (LuGre on/off) or a friction block named ``nut``;
    ``piezo=None`` leaves the screw's piezo force input open (driven by a piezo block); ``lumped``: a
    ``LumpedMoment`` fit adding the pump's cheap moment."""
    nut = friction if isinstance(friction, Block) else lugre_nut(params, enabled=bool(friction))
    blocks = [
        signal_source("command", command, "rad"),
        signal_source("load", load, "N*m"),
    ]
    if piezo is not None:
        blocks.append(signal_source("piezo", piezo, "N"))
    blocks += [motor_drive(params), ball_screw(params), swash_plate(params), nut]
    arch = params.controller.architecture
    if arch == "cascade":
        blocks += [position_pid(params), speed_pi(params), current_pi(params)]
    elif arch == "pid_current":
        blocks += [single_pid(params, arch), current_pi(params)]
    else:
        blocks.append(single_pid(params, arch))
    if params.controller.position_feedback == "motor_encoder":
        blocks.append(motor_encoder(params))
    blocks.append(moment_sum())
    if lumped is not None:
        blocks.append(lumped_pump(lumped, pump_speed_rad_s))
    return blocks


def mechanism_system(params, *, command: Signal, load: Signal, piezo: Signal | None = None, friction=True,
                     lumped=None, pump_speed_rad_s: float = 0.0, extra_blocks=(), extra_connections=(),
                     name: str = "electromechanical") -> System:
    blocks = mechanism_blocks(params, command=command, load=load, piezo=piezo, friction=friction, lumped=lumped,
                              pump_speed_rad_s=pump_speed_rad_s)
    wiring = (CONTROLLER_CONNECTIONS[params.controller.architecture]
              + FEEDBACK_CONNECTIONS[params.controller.position_feedback] + PLANT_CONNECTIONS)
    conns = [c for c in wiring if piezo is not None or not c.startswith("piezo.")]
    if lumped is not None:
        conns += list(LUMPED_CONNECTIONS)
    system = compose(blocks + list(extra_blocks), conns + list(extra_connections), name=name)
    if params.swash_plate.backlash_m > 0.0:  # nut and plate as two bodies joined through the joint's dead band
        system = system.replaced(swash_plate_backlash(params))
    return system


def equilibrium_state(system: System, gamma0: float, m0: float, f_pzt0: float) -> dict[str, float]:
    """Static equilibrium at swash angle ``gamma0`` under moment ``m0`` and piezo force ``f_pzt0`` (bristles
    relaxed, loops settled): F_d = -gamma'(x0) m0, chain deflection from the series law, T_in = K1 F_d = K2 i."""
    plate, screw, drive = (system.block(n) for n in ("plate", "screw", "drive"))
    lever, kin = plate.param("lever"), int(plate.param("kinematics"))
    x0 = nut_from_angle(gamma0, lever, kin)
    g1, _ = angle_derivatives(x0, lever, kin)
    preload = screw.param("base_preload") + max(f_pzt0, 0.0)
    hertz = screw.param("hertz")
    f_d = -g1 * m0
    two_body = plate.spec is SWASH_PLATE_BACKLASH
    if two_body:  # the joint carries F_d: the nut sits b/2 + F_d/k beyond the plate's point of action
        joint = backlash_initial_state(plate, gamma0, f_d)
        x0 = joint["plate.nut_position"]
    k_lin = linear_chain(screw.p, x0)
    if f_d == 0.0:
        u0 = 0.0
    else:
        bound = 10.0 * abs(f_d) / k_lin + 1e-6
        while chain_force(math.copysign(bound, f_d), k_lin, preload, hertz)[0] * math.copysign(1, f_d) < abs(f_d):
            bound *= 2.0
        u0 = brentq(lambda uu: chain_force(uu, k_lin, preload, hertz)[0] - f_d, 0.0, math.copysign(bound, f_d),
                    xtol=1e-16, rtol=1e-12)
    t_in = drive.param("k1") * f_d
    i0 = t_in / drive.param("torque_constant")
    i_max = drive_current_limit(system)
    if abs(i0) > i_max:
        raise ConfigError(
            f"load.moment_nm = {m0:g}: holding it needs {abs(i0):.3g} A, above motor.peak_current_a = {i_max:g}; "
            "reduce the load or use a stronger motor / longer lever"
        )
    twist = t_in / drive.param("coupling_stiffness")
    state = {
        "drive.current": i0,
        "drive.coupling_twist": twist,
        "screw.chain_deflection": u0,
        "plate.nut_position": x0,
    }
    if two_body:
        state.update(joint)
    measured = angle_from_nut(nut_from_angle(gamma0, lever, kin), lever, kin)
    if "encoder" in system._by_name:  # it sees the motor, through the chain and the nut (the joint's play too)
        measured = angle_from_nut(x0 + u0 + drive.param("k1") * twist, lever, kin)
    state["position.filtered_angle"] = measured
    names = {b.name for b in system.blocks}
    if "speed" in names:  # cascade: the speed loop's integrator carries the holding current
        state["speed.integral"] = i0 if system.block("speed").param("ti") > 0 else 0.0
    elif system.block("position").param("ti") > 0:  # single PID: its integrator carries the holding command
        state["position.integral"] = i0 if "current" in names else drive.param("resistance") * i0
    if "current" in names:
        state["current.integral"] = drive.param("resistance") * i0
    return state


def drive_current_limit(system: System) -> float:
    """The current the controller can command: the speed loop's clamp (cascade) or the single PID's."""
    names = {b.name for b in system.blocks}
    if "speed" in names:
        return system.block("speed").param("limit")
    if "current" in names:
        return system.block("position").param("limit")
    drive = system.block("drive")
    return system.block("position").param("limit") / drive.param("resistance")
