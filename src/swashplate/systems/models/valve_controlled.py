"""The valve-controlled variable displacement mechanism (the paper's baseline) as a composition of blocks.

Signal path (model-spec §4): swash angle command -> position loop (P or PI with anti-windup, spool command
saturated) -> 4-way valve (second-order spool, turbulent edges) -> double-acting control cylinder (two
compressible chambers, cross-piston leakage) -> piston + swash plate as one body (centering spring, seal and
cradle damping, cradle friction) <- external moment on the plate. The blocks are in
:mod:`~swashplate.systems.blocks.servo_valve`, :mod:`~swashplate.systems.blocks.cylinder`, :mod:`~swashplate.systems.blocks.piston_force`, :mod:`~swashplate.systems.blocks.valve_position_loop`; the piston + plate body is the mechanism's swash plate block with the
piston's mass in place of the nut's (piston coordinate x = l tan(gamma), or l gamma)::

    (m_p + J gamma'^2) a + J gamma' gamma'' v^2 = A (p_A - p_B) - F_s(x) - c_p v
                                                  + gamma' (M_ext - c_sw gammadot - M_c sgn(gammadot))

Position loop (control/cascade.pi_loop, back-calculation anti-windup, as the electromechanical loops)::

    u = sat(K_p (gamma* - gamma) + I, +-u_max),   K_p = 2 pi f_c A l / Q_0    (per rad of swash angle)

with Q_0 = K_v sqrt((p_S - p_T)/2) the full-opening no-load flow: then the loop L(s) ~ 2 pi f_c / s below the
valve and hydraulic modes (piston speed Q_0 u / A, plate rate that over l).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import ConfigError
from ...physics.swash_plate import angle_derivatives, nut_from_angle
from ...physics.valve import centering_spring_force, flow_coefficient, four_way_valve_flows, no_load_flow, spool_opening
from ..block import Block, aliases, block_output
from ..blocks.cylinder import CYLINDER, CYLINDER_LAYOUT
from ..blocks.lumped_pump import lumped_pump
from ..blocks.moment_sum import moment_sum
from ..blocks.piston_force import PISTON_FORCE, PISTON_LAYOUT
from ..blocks.servo_valve import SERVO_VALVE, VALVE_LAYOUT
from ..blocks.sources import signal_source
from ..blocks.swash_plate import swash_plate
from ..blocks.valve_position_loop import LOOP_LAYOUT, VALVE_POSITION_LOOP
from ..compose import System, compose, to_ode_system
from ..ode_system import OdeSystem
from ..signals import Signal
from .electromechanical import check_initial_angle, input_breakpoints
from .mechanism import LUMPED_CONNECTIONS, SWASH_SIGNALS

__all__ = [
    "ValveInputs",
    "ValveGains",
    "valve_gains",
    "valve_blocks",
    "valve_composition",
    "VALVE_CONNECTIONS",
    "VALVE_SIGNALS",
    "build_valve_controlled",
    "piston_area",
]

#: The plant's wiring (valve, cylinder, piston force, plate, moments).
PLANT_CONNECTIONS = (
    "cylinder.pressure_a -> valve.pressure_a",
    "cylinder.pressure_b -> valve.pressure_b",
    "valve.flow_a -> cylinder.flow_a",
    "valve.flow_b -> cylinder.flow_b",
    "plate.nut_position -> cylinder.position",
    "plate.nut_velocity -> cylinder.velocity",
    "cylinder.hydraulic_force -> piston.hydraulic_force",
    "plate.nut_position -> piston.position",
    "plate.nut_velocity -> piston.velocity",
    "piston.force -> plate.drive_force",
    "moments.moment -> plate.moment",
    "load.value -> moments.external",
    "plate.lever_gain -> moments.lever_gain",
)
#: The position loop closed around the plant.
LOOP_CONNECTIONS = (
    "command.value -> position.angle_cmd",
    "plate.angle -> position.angle",
    "position.spool_cmd -> valve.spool_cmd",
)
VALVE_CONNECTIONS = PLANT_CONNECTIONS + LOOP_CONNECTIONS

#: The signals under their user-facing names (what experiments, traces and reports read): name -> (output, scale).
VALVE_SIGNALS = {**SWASH_SIGNALS, **aliases(
    piston_position_m="plate.nut_position", piston_velocity_m_s="plate.nut_velocity",
    pressure_a_pa="cylinder.pressure_a", pressure_b_pa="cylinder.pressure_b", load_pressure_pa="cylinder.load_pressure",
    spool_command="position.spool_cmd", spool_position="valve.spool_position", flow_a_m3_s="valve.flow_a",
    flow_b_m3_s="valve.flow_b", hydraulic_force_n="cylinder.hydraulic_force", spring_force_n="piston.spring_force",
    load_moment_nm="moments.moment", load_force_n="moments.force")}


def piston_area(params) -> float:
    """Effective piston area A = pi/4 (D^2 - d_rod^2), m^2 (equal on both sides)."""
    cy = params.valve_cylinder
    return math.pi / 4.0 * (cy.piston_diameter_m**2 - cy.rod_diameter_m**2)


@dataclass(frozen=True)
class ValveGains:
    kp_per_rad: float  # spool fraction per rad of swash-angle error
    ti_s: float
    max_command: float
    flow_coefficient: float  # K_v, m^3/(s*sqrt(Pa)) per edge
    no_load_flow_m3_s: float  # Q_0 at full opening
    max_plate_rate_rad_s: float  # Q_0 / (A l): no-load slew limit of the plate at zero angle


def valve_gains(params) -> ValveGains:
    """Position gain from the crossover (see the module docstring) and the valve's derived constants."""
    va, c, sw = params.valve, params.valve_controller, params.swash_plate
    kv = flow_coefficient(va.rated_flow_m3_s, va.rated_pressure_drop_pa)
    q0 = no_load_flow(kv, va.supply_pressure_pa, va.tank_pressure_pa)
    area = piston_area(params)
    kp = 2.0 * math.pi * c.crossover_hz * area * sw.lever_m / q0
    return ValveGains(kp, c.integral_time_s, c.max_command, kv, q0, q0 / (area * sw.lever_m))


@dataclass(frozen=True)
class ValveInputs:
    """The inputs of the valve-controlled mechanism: swash angle command (rad) and external moment (N*m)."""

    command_rad: Signal
    load_moment_nm: Signal


def valve_blocks(params, inputs: ValveInputs, *, lumped=None, pump_speed_rad_s: float = 0.0,
                 closed_loop: bool = True) -> list[Block]:
    """The baseline's blocks (``closed_loop=False``: without the position loop, the spool command left open)."""
    g = valve_gains(params)
    blocks = [
        signal_source("command", inputs.command_rad, "rad"),
        signal_source("load", inputs.load_moment_nm, "N*m"),
        swash_plate(params, nut_mass=params.valve_cylinder.piston_mass_kg),
        Block("cylinder", CYLINDER, CYLINDER_LAYOUT.pack(params, area=piston_area(params))),
        Block("valve", SERVO_VALVE, VALVE_LAYOUT.pack(
            params, natural_frequency=2.0 * math.pi * params.valve.natural_frequency_hz,
            flow_coefficient=g.flow_coefficient)),
    ]
    if closed_loop:
        blocks.append(Block("position", VALVE_POSITION_LOOP, LOOP_LAYOUT.pack(params, kp=g.kp_per_rad)))
    blocks += [Block("piston", PISTON_FORCE, PISTON_LAYOUT.pack(params)), moment_sum()]
    if lumped is not None:
        blocks.append(lumped_pump(lumped, pump_speed_rad_s))
    return blocks


def _equilibrium(system: System, command_rad: float, moment_nm: float) -> dict[str, float]:
    """The state at rest under a constant command and moment.

    At rest the force balance fixes the load pressure p_A - p_B = (F_s(x) - gamma' M) / A; the two chamber flow
    balances (valve flow = cross-piston leakage) then fix p_A and the spool opening x_v (nested monotone root
    finds). With integral action the angle equals the command and the integrator holds x_v; with P only the
    angle settles x_v / K_p short of the command (the opening that makes up the leakage): a fixed point.
    """
    from scipy.optimize import brentq

    plate, cyl, valve, piston = (system.block(n) for n in ("plate", "cylinder", "valve", "piston"))
    lever, kin = plate.param("lever"), int(plate.param("kinematics"))
    area, c_ip = cyl.param("area"), cyl.param("leakage")
    ps, pt = valve.param("supply_pressure"), valve.param("tank_pressure")
    kv, gn, dpt = valve.param("flow_coefficient"), valve.param("null_leakage"), valve.param("transition")
    ks, f0, ws = (piston.param(n) for n in ("spring_stiffness", "spring_preload", "spring_smoothing"))
    loop = system.block("position")
    integral = loop.param("ti") > 0.0
    umax = loop.param("limit")

    def flows(xv, pa, pb):
        return four_way_valve_flows(spool_opening(xv), pa, pb, ps, pt, kv, gn, dpt)

    def rest(dp):
        span = abs(dp) + 1e7
        lo, hi = pt - span, ps + span

        def p_a(xv):
            return brentq(lambda pa: flows(xv, pa, pa - dp)[0] - c_ip * dp, lo, hi, xtol=1e-6, rtol=1e-14)

        def resid_b(xv):
            pa = p_a(xv)
            return flows(xv, pa, pa - dp)[1] + c_ip * dp

        if resid_b(-umax) * resid_b(umax) > 0:
            return None
        xv = brentq(resid_b, -umax, umax, xtol=1e-15, rtol=1e-14)
        return xv, p_a(xv)

    gamma = command_rad
    for _ in range(50):
        x = nut_from_angle(gamma, lever, kin)
        g1, _ = angle_derivatives(x, lever, kin)
        dp = (centering_spring_force(x, ks, f0, ws) - g1 * moment_nm) / area
        sol = rest(dp)
        if sol is None:
            raise ConfigError(
                f"load.moment_nm = {moment_nm:g}: the valve-controlled mechanism cannot hold it at "
                f"{math.degrees(command_rad):.4g} deg (load pressure {dp / 1e6:.3g} MPa against a supply of "
                f"{(ps - pt) / 1e6:.3g} MPa); reduce the load or enlarge valve_cylinder.piston_diameter_m"
            )
        xv, pa = sol
        new_gamma = command_rad if integral else command_rad - xv / loop.param("kp")
        if abs(new_gamma - gamma) < 1e-13:
            gamma = new_gamma
            break
        gamma = new_gamma
    return {"plate.nut_position": nut_from_angle(gamma, lever, kin), "plate.nut_velocity": 0.0,
            "cylinder.pressure_a": pa, "cylinder.pressure_b": pa - dp, "valve.spool_position": xv,
            "valve.spool_velocity": 0.0, "position.integral": xv if integral else 0.0}


def valve_composition(params, inputs: ValveInputs, *, initial_angle_rad: float = 0.0, t0: float = 0.0,
                      lumped_pump=None, pump_speed_rad_s: float = 0.0, closed_loop: bool = True,
                      limit: float | None = None, name: str = "valve_controlled") -> System:
    """The baseline as a :class:`System` at rest where a constant command ``initial_angle_rad`` and the moment at
    ``t0`` leave it (``closed_loop=False``: no position loop, ``valve.spool_cmd`` an external input)."""
    check_initial_angle(params, initial_angle_rad)
    blocks = valve_blocks(params, inputs, lumped=lumped_pump, pump_speed_rad_s=pump_speed_rad_s,
                          closed_loop=closed_loop)
    conns = list(VALVE_CONNECTIONS if closed_loop else PLANT_CONNECTIONS)
    if lumped_pump is not None:
        conns += list(LUMPED_CONNECTIONS)
    system = compose(blocks, conns, name=name)
    m0 = float(inputs.load_moment_nm(t0)[0])
    if lumped_pump is not None:
        m0 += block_output(system.block("lumped"), t0, {"angle": initial_angle_rad})["moment"]
    if not closed_loop:
        loop = Block("position", VALVE_POSITION_LOOP, LOOP_LAYOUT.pack(params, kp=valve_gains(params).kp_per_rad))
        x_ref = _equilibrium(compose(blocks + [loop], conns + list(LOOP_CONNECTIONS)), initial_angle_rad, m0)
        x_ref.pop("position.integral")
        return system.with_x0(x_ref)
    return system.with_x0(_equilibrium(system, initial_angle_rad, m0))


def _divergence_check(params, system: System):
    x_lim = 1.5 * params.valve_cylinder.half_stroke_m
    p_lim = 10.0 * params.valve.supply_pressure_pa
    ix, ia, ib = (system.state_index(n) for n in ("plate.nut_position", "cylinder.pressure_a", "cylinder.pressure_b"))

    def check(ts, ys):
        bad = np.flatnonzero((np.abs(ys[ix]) > x_lim) | (np.abs(ys[ia]) > p_lim) | (np.abs(ys[ib]) > p_lim))
        if bad.size:
            k = bad[0]
            return (
                f"diverged at t = {ts[k]:.6g} s (piston at {ys[ix, k] * 1e3:.4g} mm, p_A {ys[ia, k] / 1e6:.4g} MPa, "
                f"p_B {ys[ib, k] / 1e6:.4g} MPa, far outside the cylinder's stroke and supply); check "
                "valve_controller.crossover_hz and the load"
            )
        return None

    return check


def build_valve_controlled(
    params,
    inputs: ValveInputs,
    *,
    initial_angle_rad: float = 0.0,
    t0: float = 0.0,
    name: str = "valve_controlled",
    lumped_pump=None,
    pump_speed_rad_s: float = 0.0,
) -> OdeSystem:
    """Assemble the valve-controlled mechanism with its inputs into an :class:`OdeSystem`.

    ``lumped_pump``: an optional ``systems.pump_fit.LumpedMoment`` (the pump's moment, mean + ripple at shaft
    speed ``pump_speed_rad_s``, sign over centre) added to the moment input, as in ``build_electromechanical``.
    It starts at rest where a constant command ``initial_angle_rad`` and the moment at ``t0`` leave it (with P
    only, a few thousandths of a degree short of the command).
    """
    system = valve_composition(params, inputs, initial_angle_rad=initial_angle_rad, t0=t0, lumped_pump=lumped_pump,
                               pump_speed_rad_s=pump_speed_rad_s, name=name)
    return to_ode_system(
        system,
        aliases=VALVE_SIGNALS,
        breakpoints=input_breakpoints(inputs.command_rad, inputs.load_moment_nm),
        check=_divergence_check(params, system),
        metadata={"gains": valve_gains(params)},
    )
