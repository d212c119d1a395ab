"""Parameter sections of the valve-controlled baseline mechanism (model-spec §4, paper Figs 9-10).

Tables ``[valve]``, ``[valve_cylinder]``, ``[valve_controller]`` in ``paper.toml``. The swash plate (lever,
inertia, cradle damping and friction, maximum angle, kinematics) is shared with ``[swash_plate]``; the external
moment with ``[load]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ConfigError
from ._schema import spec

__all__ = ["ServoValveParams", "ControlCylinderParams", "ValveControllerParams", "SECTIONS", "cross_check", "check_baseline"]


@dataclass(frozen=True)
class ServoValveParams:
    """Servo/proportional 4-way valve: second-order spool, turbulent metering edges, null leakage, supply."""

    natural_frequency_hz: float = spec("Hz", "spool natural frequency (second-order model)", lo=0, lo_open=True)
    damping_ratio: float = spec("-", "spool damping ratio", lo=0, lo_open=True, hi=5)
    rated_flow_m3_s: float = spec("m^3/s", "rated flow at full opening and the rated valve drop", lo=0, lo_open=True)
    rated_pressure_drop_pa: float = spec("Pa", "rated total valve drop (two metering edges in series)", lo=0, lo_open=True)
    null_leakage_m3_s_per_pa: float = spec("m^3/(s*Pa)", "laminar null leakage per metering edge", lo=0)
    supply_pressure_pa: float = spec("Pa", "control (pilot) supply pressure p_S, absolute", lo=0, lo_open=True)
    tank_pressure_pa: float = spec("Pa", "return (tank/case) pressure p_T, absolute", lo=0)
    transition_pa: float = spec("Pa", "pressure drop below which the edge flow law is linearised", lo=0, lo_open=True)


@dataclass(frozen=True)
class ControlCylinderParams:
    """Double-acting, equal-area control cylinder acting on the swash plate at swash_plate.lever_m."""

    piston_diameter_m: float = spec("m", "piston (bore) diameter", lo=0, lo_open=True, hi=0.5)
    rod_diameter_m: float = spec("m", "rod diameter on each side (0 = plungers without rod area)", lo=0, hi=0.5)
    half_stroke_m: float = spec("m", "half stroke s (piston travel from centre to either end)", lo=0, lo_open=True)
    dead_volume_m3: float = spec("m^3", "dead volume per chamber at its end of stroke (incl. lines to the valve)", lo=0, lo_open=True)
    bulk_modulus_pa: float = spec("Pa", "effective bulk modulus of oil + hoses + entrained air", lo=1e7, hi=1e13)
    internal_leakage_m3_s_per_pa: float = spec("m^3/(s*Pa)", "cross-piston leakage conductance", lo=0)
    piston_mass_kg: float = spec("kg", "piston + slider mass (moves with the plate)", lo=0)
    viscous_damping_n_s_per_m: float = spec("N*s/m", "piston seal viscous friction", lo=0)
    spring_stiffness_n_per_m: float = spec("N/m", "centering spring rate k", lo=0)
    spring_preload_n: float = spec("N", "centering spring preload F_0", lo=0)
    spring_smoothing_m: float = spec("m", "width of the tanh smoothing the preload's sign at x = 0", lo=0, lo_open=True)
    cavitation_pressure_pa: float = spec("Pa", "width of the clamp that keeps chamber pressure >= 0 absolute", lo=0, lo_open=True)


@dataclass(frozen=True)
class ValveControllerParams:
    """Position loop on the swash angle: PI (anti-windup) on the angle error -> spool command, saturated."""

    crossover_hz: float = spec(
        "Hz", "loop crossover of the integrator approximation: K_p = 2 pi f_c A l / Q_no-load (spool per rad)",
        lo=0, lo_open=True,
    )
    integral_time_s: float = spec("s", "integral time (0 = proportional only, the classic P + valve loop)", lo=0)
    max_command: float = spec("-", "spool command saturation (fraction of full opening)", lo=0, lo_open=True, hi=1)


#: TOML table name -> section, in file order.
SECTIONS: dict[str, type] = {
    "valve": ServoValveParams,
    "valve_cylinder": ControlCylinderParams,
    "valve_controller": ValveControllerParams,
}


def cross_check(p) -> None:
    """Checks across the valve sections' own fields (made for every parameter file)."""
    va, cy = p.valve, p.valve_cylinder
    if va.supply_pressure_pa <= va.tank_pressure_pa:
        raise ConfigError(
            f"valve.supply_pressure_pa = {va.supply_pressure_pa:g}: must exceed tank_pressure_pa = {va.tank_pressure_pa:g}"
        )
    if cy.rod_diameter_m >= cy.piston_diameter_m:
        raise ConfigError(
            f"valve_cylinder.rod_diameter_m = {cy.rod_diameter_m}: must be below piston_diameter_m = {cy.piston_diameter_m}"
        )


def check_baseline(p) -> None:
    """Checks of the valve-controlled baseline against the shared swash plate, made where the baseline runs.

    Not part of :func:`swashplate.params.parse_parameters`: a lever or travel that the baseline's cylinder cannot
    follow must not refuse the electromechanical experiments (e.g. a lever study). The valve step, the valve's
    Bode and linear loop call this before any work.
    """
    cy, sw = p.valve_cylinder, p.swash_plate
    travel = sw.lever_m * (math.tan(sw.max_angle_rad) if sw.kinematics == "tangent" else sw.max_angle_rad)
    if cy.half_stroke_m < travel:
        raise ConfigError(
            f"valve_cylinder.half_stroke_m = {cy.half_stroke_m}: shorter than the travel {travel:.4g} m the swash plate "
            "needs (swash_plate.lever_m * tan(max_angle_rad)) for the valve-controlled baseline; lengthen the stroke"
        )
