"""Plausibility ranges of every physical parameter, and the unit slip a value outside them most likely is.

Each entry is ``(plausible_lo, usual_lo, usual_hi, plausible_hi)`` in the field's SI unit:

* outside ``[plausible_lo, plausible_hi]`` the value cannot describe a swash plate pump drive of any size we
  model (a 2 kW to 500 kW class machine): :func:`check_value` raises :class:`~swashplate.errors.ConfigError`,
  naming the unit the value looks like it was typed in (``N/um`` for ``N/m``, ``mm`` for ``m``, ``rpm`` for
  ``rad/s`` ...) and the SI value that would mean;
* inside it but outside ``[usual_lo, usual_hi]`` it is merely unusual: a :class:`PlausibilityWarning`
  (the CLI prints it as one ``warning:`` line) and the run goes on.

Anchors: the catalogue and literature classes of ``parameters.md`` (docs/parameters.md); the bounds are wide on
purpose (a decade or more around the anchors) so that a real machine is never refused, while the slips of
10^3 to 10^6 that a wrong prefix gives are. Fields not listed are non-physical (optimiser settings, counts,
choices) and keep only the schema's hard limits.
"""

from __future__ import annotations

import math
import warnings

from ..errors import ConfigError, SwashplateWarning

__all__ = ["RANGES", "UNIT_SLIPS", "PlausibilityWarning", "check_value", "range_comment", "slip_hint"]


class PlausibilityWarning(SwashplateWarning):
    """A parameter value inside its plausible range but outside the usual one (printed as ``warning: ...``)."""


_PI = math.pi

#: SI unit -> (unit a user may have typed instead, factor from that unit to SI).
UNIT_SLIPS: dict[str, tuple[tuple[str, float], ...]] = {
    "m": (("mm", 1e-3), ("um", 1e-6), ("cm", 1e-2)),
    "m^2": (("mm^2", 1e-6), ("cm^2", 1e-4)),
    "m^3": (("cm^3", 1e-6), ("L", 1e-3), ("mm^3", 1e-9)),
    "m^3/s": (("L/min", 1e-3 / 60), ("L/s", 1e-3), ("cm^3/s", 1e-6)),
    "m^3/(s*Pa)": (("L/(min*bar)", 1e-3 / 60 / 1e5), ("L/(min*MPa)", 1e-3 / 60 / 1e6), ("m^3/(s*bar)", 1e-5)),
    "Pa": (("MPa", 1e6), ("bar", 1e5), ("kPa", 1e3), ("GPa", 1e9), ("psi", 6894.757)),
    "N/m": (("N/um", 1e6), ("N/mm", 1e3)),
    "N*s/m": (("N*s/mm", 1e3),),
    "rad": (("deg", _PI / 180),),
    "rad/s": (("rpm", 2 * _PI / 60), ("deg/s", _PI / 180)),
    "kg*m^2": (("kg*cm^2", 1e-4), ("kg*mm^2", 1e-6), ("g*cm^2", 1e-7)),
    "H": (("mH", 1e-3), ("uH", 1e-6)),
    "F": (("uF", 1e-6), ("nF", 1e-9)),
    "s": (("ms", 1e-3), ("us", 1e-6)),
    "kg": (("g", 1e-3),),
    "Hz": (("kHz", 1e3), ("rad/s", 1 / (2 * _PI))),
    "N": (("kN", 1e3),),
    "N*m": (("N*mm", 1e-3), ("kN*m", 1e3)),
    "N*m/rad": (("N*m/deg", 180 / _PI), ("N*mm/rad", 1e-3)),
    "N*m*s/rad": (("N*mm*s/rad", 1e-3),),
    "N*m/A": (("mN*m/A", 1e-3), ("N*cm/A", 1e-2)),
    "V*s/rad": (("V/krpm", 60 / (2 * _PI * 1000)), ("mV*s/rad", 1e-3)),
    "kg/m^3": (("g/cm^3", 1e3), ("kg/L", 1e3)),
    "Pa*s": (("mPa*s (cP)", 1e-3),),
    "ohm": (("mohm", 1e-3),),
    "A": (("mA", 1e-3),),
    "V": (("kV", 1e3), ("mV", 1e-3)),
    "m/s": (("mm/s", 1e-3),),
}

_INF = math.inf

#: "section.field" -> (plausible_lo, usual_lo, usual_hi, plausible_hi), SI.
RANGES: dict[str, tuple[float, float, float, float]] = {
    # motor: servo motors from 100 W to 50 kW
    "motor.rotor_inertia_kg_m2": (1e-7, 1e-6, 1e-2, 1.0),
    "motor.torque_constant_nm_per_a": (1e-3, 0.05, 10.0, 100.0),
    "motor.back_emf_v_s_per_rad": (1e-3, 0.05, 10.0, 100.0),
    "motor.resistance_ohm": (1e-3, 0.05, 50.0, 1000.0),
    "motor.inductance_h": (1e-6, 1e-4, 0.1, 10.0),
    "motor.viscous_damping_nm_s_per_rad": (0.0, 0.0, 0.1, 10.0),
    "motor.max_voltage_v": (1.0, 12.0, 800.0, 2000.0),
    "motor.peak_current_a": (0.01, 0.5, 300.0, 2000.0),
    "motor.max_speed_rad_s": (1.0, 100.0, 1100.0, 2000.0),
    "coupling.torsional_stiffness_nm_per_rad": (10.0, 500.0, 1e6, 1e7),
    "coupling.damping_nm_s_per_rad": (0.0, 0.0, 5.0, 100.0),
    # ball screw: 4 to 200 mm screws
    "ball_screw.nominal_diameter_m": (0.004, 0.008, 0.1, 0.2),
    "ball_screw.root_diameter_m": (0.003, 0.006, 0.1, 0.2),
    "ball_screw.lead_m": (5e-4, 0.002, 0.05, 0.1),
    "ball_screw.youngs_modulus_pa": (50e9, 150e9, 230e9, 500e9),
    "ball_screw.shear_modulus_pa": (20e9, 60e9, 90e9, 300e9),
    "ball_screw.screw_inertia_kg_m2": (1e-8, 1e-6, 1e-2, 0.1),
    "ball_screw.viscous_damping_nm_s_per_rad": (0.0, 0.0, 0.1, 10.0),
    "ball_screw.bearing_to_nut_at_centre_m": (0.005, 0.02, 2.0, 5.0),
    "ball_screw.coulomb_torque_nm": (0.0, 0.0, 2.0, 50.0),
    "ball_screw.preload_drag_coefficient": (0.0, 0.0, 0.5, 1.0),
    "ball_screw.coulomb_smoothing_rad_s": (1e-4, 0.01, 10.0, 100.0),
    "ball_screw.axial_damping_n_s_per_m": (0.0, 0.0, 1e5, 1e7),
    "double_nut.catalogue_rigidity_n_per_m": (1e7, 5e7, 3e9, 1e10),
    "double_nut.dynamic_load_rating_n": (100.0, 1000.0, 5e5, 1e7),
    "double_nut.base_preload_n": (1.0, 10.0, 5e4, 1e6),
    "double_nut.nut_mass_kg": (0.01, 0.1, 20.0, 100.0),
    "piezo_preload.stack_stiffness_n_per_m": (1e5, 1e6, 2e9, 1e10),
    "piezo_preload.blocking_force_n": (1.0, 10.0, 1e5, 2e5),
    "piezo_preload.force_n": (0.0, 0.0, 1e5, 2e5),
    # LuGre on the nut's guideway
    "friction.bristle_stiffness_n_per_m": (1e3, 1e5, 1e9, 1e10),
    "friction.bristle_damping_n_s_per_m": (0.0, 0.0, 1e5, 1e7),
    "friction.viscous_n_s_per_m": (0.0, 0.0, 1e3, 1e5),
    "friction.coulomb_n": (0.01, 1.0, 2000.0, 1e5),
    "friction.static_n": (0.01, 1.0, 3000.0, 1e5),
    "friction.stribeck_velocity_m_s": (1e-6, 1e-4, 0.05, 1.0),
    "swash_plate.lever_m": (0.01, 0.03, 0.3, 1.0),
    "swash_plate.inertia_kg_m2": (0.0, 1e-4, 1.0, 10.0),
    "swash_plate.viscous_damping_nm_s_per_rad": (0.0, 0.0, 200.0, 1e4),
    "swash_plate.coulomb_friction_nm": (0.0, 0.0, 200.0, 1e4),
    "swash_plate.coulomb_smoothing_rad_s": (1e-5, 1e-3, 1.0, 10.0),
    "swash_plate.max_angle_rad": (0.02, 0.1, 0.45, 0.6),
    "swash_plate.stop_angle_rad": (0.02, 0.1, 0.5, 1.0),
    "swash_plate.stop_stiffness_nm_per_rad": (1e3, 1e5, 1e9, 1e11),
    "swash_plate.stop_damping_nm_s_per_rad": (0.0, 0.0, 1e5, 1e7),
    "load.moment_nm": (-1e5, -5000.0, 5000.0, 1e5),
    "load.amplitude_nm": (0.0, 0.0, 5000.0, 1e5),
    "load.frequency_hz": (0.0, 0.0, 5000.0, 1e5),
    "controller.current_bandwidth_hz": (1.0, 100.0, 1e4, 1e5),
    "controller.speed_bandwidth_hz": (0.1, 5.0, 1000.0, 1e4),
    "controller.speed_integral_time_s": (0.0, 0.0, 1.0, 100.0),
    "controller.position_bandwidth_hz": (0.01, 0.5, 100.0, 1000.0),
    "controller.position_integral_time_s": (0.0, 0.0, 10.0, 1000.0),
    "controller.position_derivative_time_s": (0.0, 0.0, 0.1, 10.0),
    "controller.derivative_filter_time_s": (1e-7, 1e-5, 0.05, 1.0),
    "controller.single_pid_kp": (0.0, 0.0, 1e5, 1e7),  # A/rad or V/rad (0: designed)
    "controller.single_pid_integral_time_s": (0.0, 0.0, 10.0, 1000.0),
    "controller.single_pid_derivative_time_s": (0.0, 0.0, 0.1, 10.0),
    "controller.single_pid_voltage_derivative_time_s": (0.0, 0.0, 0.1, 10.0),
    "stiffness_compensation.engagement_margin": (1.0, 1.0, 5.0, 100.0),
    "stiffness_compensation.load_filter_time_s": (1e-6, 1e-4, 0.5, 10.0),
    "stiffness_compensation.move_threshold_rad": (1e-4, 0.005, 0.2, 0.6),
    "stiffness_compensation.move_force_fraction": (0.0, 0.0, 1.0, 1.0),
    "stiffness_compensation.force_kp_v_per_n": (0.0, 0.0, 1.0, 100.0),
    "stiffness_compensation.force_ki_v_per_n_s": (0.0, 0.0, 1e4, 1e7),
    "stiffness_compensation.amplifier_time_constant_s": (1e-8, 1e-6, 0.01, 1.0),
    "stiffness_compensation.amplifier_current_a": (1e-3, 0.01, 50.0, 1000.0),
    # piezo stack (PICMA class and larger); Bouc-Wen coefficients are fitted, so wide
    "piezo.k1_n_per_v3": (-1.0, -0.01, 0.01, 1.0),
    "piezo.k2_n_per_v2": (-100.0, -1.0, 1.0, 100.0),
    "piezo.dp_n_per_v": (-1e4, -100.0, 100.0, 1e4),
    "piezo.alpha_n_per_v": (0.0, 0.0, 100.0, 1e4),
    "piezo.beta_per_v": (-100.0, -5.0, 5.0, 100.0),
    "piezo.lambda_per_v": (-100.0, -5.0, 5.0, 100.0),
    "piezo.min_voltage_v": (-1000.0, -200.0, 0.0, 0.0),
    "piezo.max_voltage_v": (1.0, 10.0, 1000.0, 1000.0),
    "piezo.capacitance_f": (1e-10, 1e-8, 1e-4, 1e-2),
    "piezo_experiment.frequency_hz": (1e-3, 0.01, 200.0, 1000.0),
    "piezo_experiment.amplitude_v": (1e-3, 1.0, 500.0, 1000.0),
    "piezo_experiment.offset_v": (-1000.0, -200.0, 500.0, 1000.0),
    "piezo_experiment.sample_rate_hz": (1.0, 20.0, 1e6, 1e7),
    "piezo_experiment.noise_n": (0.0, 0.0, 100.0, 1e4),
    "piezo_control.sample_rate_hz": (1.0, 100.0, 1e6, 1e7),
    "piezo_control.kp_v_per_n": (0.0, 0.0, 1.0, 100.0),
    "piezo_control.ki_v_per_n_s": (0.0, 0.0, 1e5, 1e7),
    "piezo_control.kd_v_s_per_n": (0.0, 0.0, 0.01, 1.0),
    "piezo_control.derivative_filter_s": (0.0, 0.0, 0.01, 1.0),
    "piezo_control.sine_mean_n": (-1e5, -1e4, 1e4, 1e5),
    "piezo_control.sine_amplitude_n": (0.0, 0.0, 1e4, 1e5),
    "piezo_control.sine_frequency_hz": (1e-3, 0.1, 1000.0, 1e5),
    "piezo_control.step_from_n": (-1e5, -1e4, 1e4, 1e5),
    "piezo_control.step_to_n": (-1e5, -1e4, 1e4, 1e5),
    "piezo_control.duration_s": (1e-4, 0.01, 10.0, 1000.0),
    "piezo_control.sensor_noise_n": (0.0, 0.0, 100.0, 1e4),
    # axial piston pump: 10 to 1000 cm3/rev
    "pump.piston_diameter_m": (0.003, 0.008, 0.06, 0.2),
    "pump.pitch_radius_m": (0.005, 0.02, 0.15, 0.5),
    "pump.dead_volume_m3": (1e-8, 1e-6, 1e-4, 1e-2),
    "pump.piston_mass_kg": (0.0, 0.0, 2.0, 20.0),  # 0: the inertia-free model of the tests
    "pump.slipper_friction_coefficient": (0.0, 0.0, 0.05, 0.5),
    "pump.slipper_viscous_n_s_per_m": (0.0, 0.0, 100.0, 1e4),
    "pump.pivot_offset_m": (-0.1, -0.05, 0.05, 0.1),
    "pump.shaft_viscous_nm_s_per_rad": (0.0, 0.0, 1.0, 100.0),
    "pump.chamber_leakage_m3_s_per_pa": (0.0, 0.0, 1e-11, 1e-9),
    "pump.piston_clearance_m": (1e-7, 2e-6, 5e-5, 1e-4),
    "pump.piston_gap_length_m": (1e-3, 0.005, 0.1, 0.5),
    "pump.piston_eccentricity": (0.0, 0.0, 1.0, 1.0),
    "pump.slipper_gap_m": (0.0, 1e-6, 5e-5, 1e-4),
    "pump.slipper_inner_radius_m": (5e-4, 0.002, 0.04, 0.1),
    "pump.slipper_outer_radius_m": (1e-3, 0.004, 0.06, 0.2),
    "valve_plate.port_angle_rad": (0.2, 1.5, 2.9, _PI),
    "valve_plate.window_angle_rad": (0.01, 0.1, 0.6, _PI),
    "valve_plate.window_area_m2": (1e-7, 1e-5, 1e-3, 1e-2),
    "valve_plate.groove_angle_rad": (0.0, 0.0, 0.3, 0.5),
    "valve_plate.groove_area_m2": (0.0, 0.0, 5e-5, 1e-3),
    "valve_plate.timing_offset_rad": (-0.5, -0.15, 0.15, 0.5),
    "valve_plate.smoothing_rad": (1e-5, 1e-4, 0.02, 0.05),
    "valve_plate.discharge_coefficient": (0.05, 0.5, 0.9, 1.0),
    "fluid.density_kg_m3": (500.0, 750.0, 1100.0, 2000.0),
    "fluid.viscosity_pa_s": (1e-4, 1e-3, 0.5, 10.0),
    "fluid.bulk_modulus_pa": (1e8, 5e8, 2.5e9, 1e12),  # above 5e9: a numerically rigid oil (tests)
    "fluid.air_fraction": (0.0, 0.0, 0.05, 0.2),
    "fluid.air_reference_pressure_pa": (1e3, 5e4, 1e6, 1e8),
    "fluid.polytropic_index": (1.0, 1.0, 1.4, 1.4),
    "fluid.cavitation_pressure_pa": (1.0, 100.0, 5e4, 1e6),
    "fluid.orifice_transition_pa": (1.0, 100.0, 1e6, 1e7),
    "circuit.shaft_speed_rad_s": (0.0, 10.0, 450.0, 1200.0),
    "circuit.line_volume_m3": (1e-7, 1e-5, 0.01, 0.1),
    "circuit.case_pressure_pa": (0.0, 0.0, 5e5, 2e6),  # 0: pressures referenced to a 0 Pa tank (gauge), as in Hopsan
    "circuit.charge_pressure_pa": (1e4, 5e4, 5e6, 1e7),
    "circuit.check_valve_gain_m3_s_per_pa": (1e-12, 1e-10, 1e-6, 1e-4),
    "circuit.delivery_pressure_pa": (1e5, 1e6, 5e7, 1e8),
    "circuit.load_valve_gain_m3_s_per_pa": (1e-13, 1e-11, 1e-6, 1e-4),
    "circuit.relief_pressure_pa": (1e5, 1e6, 6e7, 1.5e8),
    "circuit.relief_gain_m3_s_per_pa": (1e-13, 1e-11, 1e-6, 1e-4),
    "circuit.valve_smoothing_pa": (1.0, 100.0, 1e6, 1e7),
    "circuit.suction_conductance_m3_s_per_pa": (1e-12, 1e-9, 1e-4, 1e-2),
    "circuit.line_conductance_m3_s_per_pa": (1e-13, 1e-10, 1e-4, 1e-2),
    "circuit.load_flow_coefficient_m3_s_per_sqrt_pa": (1e-11, 1e-9, 1e-5, 1e-3),
    # valve-controlled baseline
    "valve.natural_frequency_hz": (0.1, 5.0, 500.0, 1e4),
    "valve.damping_ratio": (0.01, 0.3, 1.5, 5.0),
    "valve.rated_flow_m3_s": (1e-7, 1e-6, 0.01, 0.1),
    "valve.rated_pressure_drop_pa": (1e4, 1e5, 2e7, 5e7),
    "valve.null_leakage_m3_s_per_pa": (0.0, 0.0, 1e-11, 1e-9),
    "valve.supply_pressure_pa": (1e5, 1e6, 4e7, 1e8),
    "valve.tank_pressure_pa": (0.0, 0.0, 1e6, 5e6),
    "valve.transition_pa": (1.0, 100.0, 1e6, 1e7),
    "valve_cylinder.piston_diameter_m": (0.005, 0.01, 0.2, 0.5),
    "valve_cylinder.rod_diameter_m": (0.0, 0.0, 0.15, 0.5),
    "valve_cylinder.half_stroke_m": (1e-3, 5e-3, 0.2, 1.0),
    "valve_cylinder.dead_volume_m3": (1e-8, 1e-6, 1e-3, 1e-2),
    "valve_cylinder.bulk_modulus_pa": (1e8, 3e8, 2e9, 5e9),
    "valve_cylinder.internal_leakage_m3_s_per_pa": (0.0, 0.0, 1e-11, 1e-9),
    "valve_cylinder.piston_mass_kg": (0.0, 0.01, 20.0, 100.0),
    "valve_cylinder.viscous_damping_n_s_per_m": (0.0, 0.0, 1e4, 1e6),
    "valve_cylinder.spring_stiffness_n_per_m": (0.0, 1e3, 1e6, 1e8),
    "valve_cylinder.spring_preload_n": (0.0, 0.0, 1e4, 1e5),
    "valve_cylinder.spring_smoothing_m": (1e-7, 1e-5, 2e-3, 0.01),
    "valve_cylinder.cavitation_pressure_pa": (1.0, 100.0, 5e4, 1e6),
    "valve_controller.crossover_hz": (0.01, 0.5, 100.0, 1000.0),
    "valve_controller.integral_time_s": (0.0, 0.0, 10.0, 1000.0),
    "valve_controller.max_command": (0.0, 0.1, 1.0, 1.0),
}


def _inside(value: float, lo: float, hi: float) -> bool:
    return lo <= value <= hi


def slip_hint(key: str, value: float, unit: str) -> str:
    """``"; looks like N/um; give N/m (4.2e+08)"`` when a prefix or unit slip puts ``value`` in its usual range
    (or, failing that, its plausible range); ``""`` when none does."""
    if key not in RANGES or not math.isfinite(value) or value == 0:
        return ""
    p_lo, u_lo, u_hi, p_hi = RANGES[key]
    for lo, hi in ((u_lo, u_hi), (p_lo, p_hi)):
        # UNIT_SLIPS lists the likelier slip first (MPa before bar): the first that fits is named
        fits = [(name, value * f) for name, f in UNIT_SLIPS.get(unit, ()) if _inside(value * f, lo, hi)]
        if fits:
            name, si = fits[0]
            return f"; looks like {name}; give {unit} ({_num(si)})"
    return ""


def _num(x: float) -> str:
    """Short number: 4 significant digits, exponent without '+' and leading zeros (1.2e8, 3.3e-4)."""
    text = f"{x:.4g}"
    if "e" in text:
        mant, exp = text.split("e")
        text = f"{mant}e{int(exp)}"
    return text


def _span(lo: float, hi: float, unit: str) -> str:
    u = f" {unit}" if unit not in ("", "-") else ""
    return f"{_num(lo)} to {_num(hi)}{u}"


def check_value(key: str, value: float, unit: str) -> None:
    """Raise ConfigError outside the plausible range, warn outside the usual one (no-op for unlisted fields)."""
    if key not in RANGES:
        return
    p_lo, u_lo, u_hi, p_hi = RANGES[key]
    if not _inside(value, p_lo, p_hi):
        hint = slip_hint(key, value, unit) or f"; check the unit ({unit or 'dimensionless'})"
        raise ConfigError(f"{key} = {value!r}: implausible (expected {_span(p_lo, p_hi, unit)}){hint}")
    if not _inside(value, u_lo, u_hi):
        hint = slip_hint(key, value, unit)
        warnings.warn(
            PlausibilityWarning(
                f"{key} = {value!r}: unusual (typically {_span(u_lo, u_hi, unit)}); check it{hint}"
            ),
            stacklevel=4,
        )


def range_comment(key: str, unit: str) -> str | None:
    """The template's comment line documenting ``key``'s ranges, or None for an unlisted field."""
    if key not in RANGES:
        return None
    p_lo, u_lo, u_hi, p_hi = RANGES[key]
    return f"#   range: usual {_span(u_lo, u_hi, unit)} (else a warning); plausible {_span(p_lo, p_hi, '')} (else an error)"
