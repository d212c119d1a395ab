"""Parameter sections of the electromechanical variable displacement mechanism (model-spec §1).

Every field is SI with its unit in the name; the values live in ``paper.toml`` with their sources.
"""

from __future__ import annotations

from dataclasses import dataclass

from ._schema import spec

__all__ = [
    "MotorParams",
    "CouplingParams",
    "BallScrewParams",
    "DoubleNutParams",
    "PiezoPreloadParams",
    "LuGreParams",
    "SwashPlateParams",
    "LoadParams",
    "ControllerParams",
    "StiffnessCompensationParams",
]


@dataclass(frozen=True)
class MotorParams:
    """Servo motor as a DC-equivalent RL armature (Eqs 11-13) with voltage and current limits."""

    rotor_inertia_kg_m2: float = spec("kg*m^2", "rotor inertia J1", lo=0, lo_open=True)
    torque_constant_nm_per_a: float = spec("N*m/A", "torque constant K2", lo=0, lo_open=True)
    back_emf_v_s_per_rad: float = spec("V*s/rad", "back-EMF constant Ce", lo=0, lo_open=True)
    resistance_ohm: float = spec("ohm", "armature resistance R", lo=0, lo_open=True)
    inductance_h: float = spec("H", "armature inductance L", lo=0, lo_open=True)
    viscous_damping_nm_s_per_rad: float = spec("N*m*s/rad", "motor shaft viscous damping C0", lo=0)
    max_voltage_v: float = spec("V", "armature voltage limit (DC bus)", lo=0, lo_open=True)
    peak_current_a: float = spec("A", "peak current limit (current-loop clamp)", lo=0, lo_open=True)
    max_speed_rad_s: float = spec("rad/s", "maximum motor speed (speed-command clamp)", lo=0, lo_open=True)


@dataclass(frozen=True)
class CouplingParams:
    """Coupling between motor shaft and screw as a torsional spring-damper (model-spec §1.2)."""

    torsional_stiffness_nm_per_rad: float = spec("N*m/rad", "coupling torsional stiffness k_c", lo=0, lo_open=True)
    damping_nm_s_per_rad: float = spec("N*m*s/rad", "coupling torsional damping c_c", lo=0)


@dataclass(frozen=True)
class BallScrewParams:
    """Ball screw shaft and its bearings (Eqs 1, 3, 6-9)."""

    nominal_diameter_m: float = spec("m", "nominal screw diameter d (Eq 7)", lo=0, lo_open=True, hi=0.5)
    root_diameter_m: float = spec("m", "root diameter d_r (Eq 8)", lo=0, lo_open=True, hi=0.5)
    lead_m: float = spec("m", "lead P_h", lo=0, lo_open=True, hi=0.2)
    youngs_modulus_pa: float = spec("Pa", "Young's modulus E of the shaft", lo=1e9, hi=1e12)
    shear_modulus_pa: float = spec("Pa", "shear modulus G of the shaft", lo=1e9, hi=1e12)
    screw_inertia_kg_m2: float = spec("kg*m^2", "screw shaft inertia J2", lo=0, lo_open=True)
    viscous_damping_nm_s_per_rad: float = spec("N*m*s/rad", "screw viscous damping C1", lo=0)
    bearing_to_nut_at_centre_m: float = spec(
        "m", "distance B from the fixed bearing to the nut centre at zero swash angle", lo=0, lo_open=True
    )
    coulomb_torque_nm: float = spec("N*m", "bearing and seal drag torque T_f (preload drag is added)", lo=0)
    preload_drag_coefficient: float = spec("-", "HIWIN preload drag coefficient K_p (0 = computed from lead angle)", lo=0)
    coulomb_smoothing_rad_s: float = spec("rad/s", "width of the tanh that smooths sgn(omega) in T_f", lo=0, lo_open=True)
    axial_damping_n_s_per_m: float = spec("N*s/m", "equivalent axial damping C_T of the feed chain (Eq 9, SI form)", lo=0)


@dataclass(frozen=True)
class DoubleNutParams:
    """Double nut: two preloaded Hertzian ball contacts (catalogue stiffness law, Eq 8)."""

    catalogue_rigidity_n_per_m: float = spec("N/m", "catalogue nut rigidity K at preload 0.1*C", lo=0, lo_open=True)
    dynamic_load_rating_n: float = spec("N", "dynamic load rating C", lo=0, lo_open=True)
    base_preload_n: float = spec("N", "mechanical base preload F_pre,0 (piezo force adds to it)", lo=0, lo_open=True)
    nut_mass_kg: float = spec("kg", "mass of the nut assembly and slider", lo=0, lo_open=True)
    stack_clearance_m: float = spec("m", "axial clearance between the piezo stack and its seat between the nut halves: "
                                    "the stack's stroke closes it before it adds preload (0 = the stack sits tight)",
                                    lo=0)


@dataclass(frozen=True)
class PiezoPreloadParams:
    """The piezo stack between the nuts, as far as the preload is concerned (Table 1)."""

    stack_stiffness_n_per_m: float = spec("N/m", "stack stiffness k_p", lo=0, lo_open=True)
    blocking_force_n: float = spec("N", "blocking force F_b", lo=0, lo_open=True)
    force_n: float = spec("N", "constant piezo force F_pzt added to the base preload (0..blocking force)", lo=0)


@dataclass(frozen=True)
class LuGreParams:
    """LuGre friction between nut assembly and guideway (Eqs 14-16, sigma0 restored in Eq 15)."""

    bristle_stiffness_n_per_m: float = spec("N/m", "sigma0", lo=0, lo_open=True)
    bristle_damping_n_s_per_m: float = spec("N*s/m", "sigma1", lo=0)
    viscous_n_s_per_m: float = spec("N*s/m", "sigma2", lo=0)
    coulomb_n: float = spec("N", "Coulomb level F_c", lo=0, lo_open=True)
    static_n: float = spec("N", "static (breakaway) level F_s >= F_c", lo=0, lo_open=True)
    stribeck_velocity_m_s: float = spec("m/s", "Stribeck velocity v_s", lo=0, lo_open=True)


@dataclass(frozen=True)
class SwashPlateParams:
    """Swash plate and cradle, driven by the nut through the lever l (Eq 10)."""

    lever_m: float = spec("m", "lever l from the swash plate pivot to the nut's point of action", lo=0, lo_open=True, hi=1)
    inertia_kg_m2: float = spec("kg*m^2", "swash plate + cradle inertia about the pivot", lo=0)
    viscous_damping_nm_s_per_rad: float = spec("N*m*s/rad", "cradle viscous damping", lo=0)
    coulomb_friction_nm: float = spec("N*m", "cradle Coulomb friction moment", lo=0)
    coulomb_smoothing_rad_s: float = spec("rad/s", "width of the tanh smoothing the cradle's sgn", lo=0, lo_open=True)
    max_angle_rad: float = spec("rad", "maximum swash angle (18 deg = 0.3142 rad)", lo=0, lo_open=True, hi=0.6)
    kinematics: str = spec("-", "nut-to-angle kinematics", choices=("tangent", "small_angle"))
    end_stops: bool = spec("-", "cradle end stops at +-stop_angle_rad (false: the plate may swing through)")
    stop_angle_rad: float = spec("rad", "angle of the cradle's stops (a little beyond max_angle_rad)", lo=0, lo_open=True,
                                 hi=1.0)
    stop_stiffness_nm_per_rad: float = spec("N*m/rad", "contact stiffness of a stop", lo=0, lo_open=True)
    stop_damping_nm_s_per_rad: float = spec("N*m*s/rad", "contact damping of a stop (only while in contact)", lo=0)
    backlash_m: float = spec("m", "total backlash of the nut/plate joint along the nut axis (0 = nut and plate as one "
                             "rigid body; > 0 = two bodies joined by a contact with this dead band)", lo=0)
    joint_stiffness_n_per_m: float = spec("N/m", "contact stiffness of the nut/plate joint (used when backlash_m > 0)",
                                          lo=0, lo_open=True)
    joint_damping_n_s_per_m: float = spec("N*s/m", "contact damping of the nut/plate joint, only while in contact "
                                          "(used when backlash_m > 0)", lo=0)


@dataclass(frozen=True)
class LoadParams:
    """External moment on the swash plate when the pump model is not coupled. Positive increases the angle."""

    kind: str = spec("-", "moment input kind", choices=("constant", "sine", "table"))
    moment_nm: float = spec("N*m", "constant moment, or the mean of the sine")
    amplitude_nm: float = spec("N*m", "sine amplitude", lo=0)
    frequency_hz: float = spec("Hz", "sine frequency", lo=0)
    table_csv: str = spec("-", "CSV with columns time_s, moment_nm (kind = 'table'; relative to this file)")


@dataclass(frozen=True)
class ControllerParams:
    """Cascade swash-angle controller: position PID -> speed PI -> current PI, gains from bandwidths."""

    current_bandwidth_hz: float = spec("Hz", "current-loop bandwidth (PI, pole-zero cancellation of L/R)", lo=0, lo_open=True)
    speed_bandwidth_hz: float = spec("Hz", "speed-loop crossover (PI on the total reflected inertia)", lo=0, lo_open=True)
    speed_integral_time_s: float = spec("s", "speed-loop integral time (0 = P only)", lo=0)
    position_bandwidth_hz: float = spec("Hz", "position-loop crossover (P gain = 2*pi*f * dtheta_motor/dgamma)", lo=0, lo_open=True)
    position_integral_time_s: float = spec("s", "position-loop integral time (0 = no integral)", lo=0)
    position_derivative_time_s: float = spec("s", "position-loop derivative time, on the measurement (0 = none)", lo=0)
    derivative_filter_time_s: float = spec("s", "first-order filter on the derivative", lo=0, lo_open=True)
    architecture: str = spec("-", "cascade (position PID -> speed PI -> current PI), pid_current (one position PID "
                             "driving the current command: torque mode), pid_voltage (one PID driving the voltage)",
                             choices=("cascade", "pid_current", "pid_voltage"))
    anti_windup: bool = spec("-", "back-calculation anti-windup on the position controller's integrator (false: it "
                             "winds up); the drive's speed and current loops always have it")
    position_feedback: str = spec("-", "what the position loop measures: the swash angle, or the motor encoder "
                                  "through the screw lead (the chain's deflection invisible to it)",
                                  choices=("swash_angle", "motor_encoder"))
    single_pid_kp: float = spec("A/rad or V/rad", "single PID gain (0 = designed for position_bandwidth_hz)", lo=0)
    single_pid_integral_time_s: float = spec("s", "single PID integral time (0 = none)", lo=0)
    single_pid_derivative_time_s: float = spec("s", "single PID derivative time, on the measurement (pid_current)", lo=0)
    single_pid_voltage_derivative_time_s: float = spec("s", "single PID derivative time in pid_voltage (on the "
                                                       "near-integrator V -> angle a derivative flattens |L|)", lo=0)


@dataclass(frozen=True)
class StiffnessCompensationParams:
    """The stiffness-compensation law and the piezo's force loop inside the nut (control/stiffness_compensation)."""

    engagement_margin: float = spec("-", "keep the double nut's disengagement load this many times the nut load", lo=1)
    load_filter_time_s: float = spec("s", "low-pass time constant of the nut load estimate", lo=0, lo_open=True)
    move_threshold_rad: float = spec("rad", "|command - angle| above which a large move is under way", lo=0, lo_open=True)
    move_force_fraction: float = spec("-", "fraction of the deliverable piezo force held during a large move", lo=0, hi=1)
    force_kp_v_per_n: float = spec("V/N", "force-loop PI proportional gain", lo=0)
    force_ki_v_per_n_s: float = spec("V/(N*s)", "force-loop PI integral gain", lo=0)
    amplifier_time_constant_s: float = spec("s", "piezo amplifier first-order lag", lo=0, lo_open=True)
    amplifier_current_a: float = spec("A", "piezo amplifier current limit (slew = I / C)", lo=0, lo_open=True)


#: TOML table name -> section, in file order.
SECTIONS: dict[str, type] = {
    "motor": MotorParams,
    "coupling": CouplingParams,
    "ball_screw": BallScrewParams,
    "double_nut": DoubleNutParams,
    "piezo_preload": PiezoPreloadParams,
    "friction": LuGreParams,
    "swash_plate": SwashPlateParams,
    "load": LoadParams,
    "controller": ControllerParams,
    "stiffness_compensation": StiffnessCompensationParams,
}
