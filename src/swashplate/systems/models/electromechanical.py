"""The electromechanical variable displacement mechanism as an :class:`~swashplate.systems.ode_system.OdeSystem`.

Signal path (model-spec §1): swash angle command -> cascade controller -> armature voltage -> servo motor (J1)
-> coupling -> screw (J2) -> stiffness chain (torsion, axial shaft, preloaded double nut) -> nut + swash plate
as one body (LuGre friction on the guideway, cradle damping and friction) <- external moment on the plate.
The blocks and their wiring are in :mod:`swashplate.systems.models.mechanism`; this module adds the inputs, the initial
equilibrium and the divergence guard, and publishes the signals under their user-facing names
(:func:`~swashplate.systems.models.mechanism.mechanism_signals`: ``swash_angle_deg``, ``motor_current_a``, ...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import ConfigError
from ...io import read_csv_columns
from ..block import block_output
from ..compose import System, to_ode_system
from ..ode_system import OdeSystem
from ..signals import Signal
from .mechanism import equilibrium_state, mechanism_signals, mechanism_system

__all__ = ["MechanismInputs", "build_electromechanical", "load_moment_signal", "divergence_check", "check_initial_angle",
           "input_breakpoints"]


@dataclass(frozen=True)
class MechanismInputs:
    """The three inputs of the mechanism: swash angle command (rad), external moment (N*m), piezo force (N)."""

    command_rad: Signal
    load_moment_nm: Signal
    piezo_force_n: Signal


def load_moment_signal(params) -> Signal:
    """The external moment input described by ``params.load``."""
    ld = params.load
    if ld.kind == "constant":
        return Signal.constant(ld.moment_nm)
    if ld.kind == "sine":
        return Signal.sine(ld.moment_nm, ld.amplitude_nm, ld.frequency_hz)
    cols = read_csv_columns(ld.table_csv, ("time_s", "moment_nm"))
    t = cols["time_s"]
    if t.size < 2 or np.any(np.diff(t) <= 0):
        raise ConfigError(f"load.table_csv = {ld.table_csv}: time_s must increase strictly from row to row")
    return Signal.table(t, cols["moment_nm"])


def divergence_check(params, system: System):
    """A guard on sampled states: the nut far outside its travel or the motor far beyond its speed limit."""
    x_lim = 3.0 * params.swash_plate.lever_m * math.tan(params.swash_plate.max_angle_rad)
    w_lim = 3.0 * params.motor.max_speed_rad_s
    ix, iw = system.state_index("plate.nut_position"), system.state_index("drive.motor_speed")

    def check(ts, ys):
        bad = np.flatnonzero((np.abs(ys[ix]) > x_lim) | (np.abs(ys[iw]) > w_lim))
        if bad.size:
            k = bad[0]
            return (
                f"diverged at t = {ts[k]:.6g} s (nut at {ys[ix, k] * 1e3:.4g} mm, motor at {ys[iw, k]:.4g} rad/s, "
                "far outside the mechanism's travel and speed); check the controller gains and the load"
            )
        return None

    return check


def check_initial_angle(params, initial_angle_rad: float) -> None:
    gmax = params.swash_plate.max_angle_rad
    if abs(initial_angle_rad) > gmax * (1 + 1e-9):
        raise ConfigError(
            f"initial swash angle {math.degrees(initial_angle_rad):.4g} deg: outside +-{math.degrees(gmax):.4g} deg "
            "(swash_plate.max_angle_rad)"
        )


#: ``auto`` on the mechanism alone: Rodas4 with the composed Jacobian at every absolute tolerance x 0.3. At the
#: states' own atol its step's peak nut deflection (4 um) is atol-limited, 2.2e-4 off the rtol-1e-10 reference (rtol
#: barely moves it): the deflection's atol, 1e-10 m, is 2.5e-5 of that peak. At x 0.3 (3e-11 m, 7.5e-6 of the peak)
#: it is within 1.5e-5 of the reference, 0.15 of the golden tolerance (1e-4); a smaller scale buys accuracy the
#: goldens do not need with more steps, a larger one comes closer to the tolerance.
MECHANISM_AUTO_METHOD = "Rodas4"
MECHANISM_AUTO_ATOL_SCALE = 0.3


def input_breakpoints(*signals: Signal) -> tuple[float, ...]:
    return tuple(sorted(set().union(*(s.breakpoints for s in signals))))


def build_electromechanical(
    params,
    inputs: MechanismInputs,
    *,
    initial_angle_rad: float = 0.0,
    friction=True,
    t0: float = 0.0,
    name: str = "electromechanical",
    lumped_pump=None,
    pump_speed_rad_s: float = 0.0,
) -> OdeSystem:
    """Compose the mechanism with its inputs into an :class:`OdeSystem` (one generated, compiled kernel), starting
    from static equilibrium at ``initial_angle_rad``.

    ``friction``: LuGre on (True) / off (False), or a friction block named ``nut`` (e.g. ``dahl_nut(params)``).
    ``lumped_pump``: an optional ``systems.pump.LumpedMoment`` whose moment (mean + ripple at shaft speed
    ``pump_speed_rad_s``, sign flipping with the angle) adds to the load input: the cheap pump for long studies.
    """
    check_initial_angle(params, initial_angle_rad)
    system = mechanism_system(params, command=inputs.command_rad, load=inputs.load_moment_nm,
                              piezo=inputs.piezo_force_n, friction=friction, lumped=lumped_pump,
                              pump_speed_rad_s=pump_speed_rad_s, name=name)
    m0 = float(inputs.load_moment_nm(t0)[0])
    if lumped_pump is not None:
        m0 += block_output(system.block("lumped"), t0, {"angle": initial_angle_rad})["moment"]
    system = system.with_x0(equilibrium_state(system, initial_angle_rad, m0, float(inputs.piezo_force_n(t0)[0])))
    return to_ode_system(
        system,
        aliases=mechanism_signals(system),
        breakpoints=input_breakpoints(inputs.command_rad, inputs.load_moment_nm, inputs.piezo_force_n),
        check=divergence_check(params, system),
        metadata={"friction": friction if isinstance(friction, bool) else friction.spec.kind},
        auto_method=MECHANISM_AUTO_METHOD,
        auto_atol_scale=MECHANISM_AUTO_ATOL_SCALE,
    )

