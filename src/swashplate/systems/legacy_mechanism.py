"""LEGACY (being replaced by systems/mechanism.py compositions; delete when coupled, compensated, valve and analysis
no longer import it). The electromechanical variable displacement mechanism assembled into one state vector and one RHS.

Signal path (model-spec §1): swash angle command -> cascade controller -> armature voltage -> servo motor (J1)
-> coupling -> screw (J2) -> stiffness chain (torsion, axial shaft, preloaded double nut) -> nut + swash plate
as one body (LuGre friction on the guideway, cradle damping and friction) <- external moment on the plate.

State layout (SI; ``STATE_NAMES``):

    0 current_a         armature current i
    1 motor_speed       omega0
    2 coupling_twist    theta0 - theta1
    3 screw_speed       omega1
    4 chain_deflection  u = K1 theta1 - x (elastic deflection of the whole feed chain)
    5 nut_position      x
    6 nut_velocity      v
    7 bristle           LuGre z
    8 pos_integral      position-loop integrator (rad/s of speed command)
    9 pos_filter        derivative filter state (rad, filtered swash angle)
   10 speed_integral    speed-loop integrator (A)
   11 current_integral  current-loop integrator (V)

Relative coordinates (twist, deflection) are states so that micrometre deflections are not the difference of
two large angles. Drive force (Eq 5, SI form): F_d = F_el(u; B(x), F_pre) + C_T (K1 omega1 - v).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.optimize import brentq

from ..control.cascade import gains_from_bandwidths, pi_loop
from ..errors import ConfigError
from ..io import read_csv_columns
from ..physics.ball_screw import (
    axial_shaft_stiffness,
    chain_force,
    hertz_constant,
    linear_chain_stiffness,
    torsional_stiffness,
)
from ..physics.drivetrain import preload_drag_coefficient, screw_friction_torque, smooth_sign
from ..physics.friction import lugre_force, lugre_state_rate
from ..physics.motor import armature_current_rate
from ..physics.swash_plate import SMALL_ANGLE, TANGENT, angle_derivatives, angle_from_nut, nut_from_angle
from .ode_system import OdeSystem
from .signals import Signal, eval_signal

__all__ = [
    "STATE_NAMES",
    "STATE_UNITS",
    "OUTPUT_UNITS",
    "MechanismInputs",
    "pack_parameters",
    "build_electromechanical",
    "load_moment_signal",
    "mechanism_core",
    "initial_state",
    "divergence_check",
    "lumped_args",
    "lumped_pump_moment",
]

STATE_NAMES = (
    "current_a",
    "motor_speed_rad_s",
    "coupling_twist_rad",
    "screw_speed_rad_s",
    "chain_deflection_m",
    "nut_position_m",
    "nut_velocity_m_s",
    "bristle_m",
    "pos_integral_rad_s",
    "pos_filter_rad",
    "speed_integral_a",
    "current_integral_v",
)
STATE_UNITS = ("A", "rad/s", "rad", "rad/s", "m", "m", "m/s", "m", "rad/s", "rad", "A", "V")
N_STATES = len(STATE_NAMES)
#: Absolute tolerances per state: 0.1 mA, 1 mrad/s, 0.1 urad, 1 nm, 1 um/s, 1e-11 m of bristle (a thousandth of
#: F_s/sigma0), and matching controller states.
STATE_ATOL = np.array([1e-4, 1e-3, 1e-7, 1e-3, 1e-10, 1e-9, 1e-6, 1e-11, 1e-3, 1e-8, 1e-4, 1e-3])

# parameter vector layout
(
    P_J1, P_K2, P_CE, P_R, P_L, P_C0, P_VMAX, P_IMAX, P_WMAX,
    P_KC, P_CC,
    P_K1, P_LEAD, P_J2, P_C1, P_G, P_E, P_D, P_DR, P_B0, P_TF0, P_KP_DRAG, P_WS_TF, P_CT,
    P_HERTZ, P_PRE0,
    P_S0, P_S1, P_S2, P_FC, P_FS, P_VS, P_FRICTION_ON,
    P_LEVER, P_JSW, P_CSW, P_MC, P_WS_SW, P_KIN, P_MNUT,
    P_KP_POS, P_TI_POS, P_TD_POS, P_TF_POS, P_KP_SPD, P_TI_SPD, P_KP_CUR, P_TI_CUR,
    N_PARAMS,
) = range(49)  # fmt: skip

OUTPUT_NAMES = (
    "command_deg",
    "swash_angle_deg",
    "swash_angle_rad",
    "nut_position_m",
    "nut_velocity_m_s",
    "motor_speed_rad_s",
    "screw_speed_rad_s",
    "motor_current_a",
    "motor_voltage_v",
    "motor_torque_nm",
    "current_command_a",
    "speed_command_rad_s",
    "drive_force_n",
    "friction_force_n",
    "load_moment_nm",
    "load_force_n",
    "stiffness_n_per_m",
    "nut_deflection_m",
    "chain_deflection_m",
    "preload_n",
    "piezo_force_n",
    "coupling_torque_nm",
)
OUTPUT_UNITS = {
    "command_deg": "deg",
    "swash_angle_deg": "deg",
    "swash_angle_rad": "rad",
    "nut_position_m": "m",
    "nut_velocity_m_s": "m/s",
    "motor_speed_rad_s": "rad/s",
    "screw_speed_rad_s": "rad/s",
    "motor_current_a": "A",
    "motor_voltage_v": "V",
    "motor_torque_nm": "N*m",
    "current_command_a": "A",
    "speed_command_rad_s": "rad/s",
    "drive_force_n": "N",
    "friction_force_n": "N",
    "load_moment_nm": "N*m",
    "load_force_n": "N",
    "stiffness_n_per_m": "N/m",
    "nut_deflection_m": "m",
    "chain_deflection_m": "m",
    "preload_n": "N",
    "piezo_force_n": "N",
    "coupling_torque_nm": "N*m",
}
N_OUT = len(OUTPUT_NAMES)


def pack_parameters(params, friction: bool = True) -> np.ndarray:
    """Flatten the parameter sections (and the designed controller gains) into the kernel's vector."""
    m, cp, bs, dn, fr, sw = (
        params.motor,
        params.coupling,
        params.ball_screw,
        params.double_nut,
        params.friction,
        params.swash_plate,
    )
    g = gains_from_bandwidths(params)
    p = np.zeros(N_PARAMS)
    p[P_J1], p[P_K2], p[P_CE], p[P_R], p[P_L] = (
        m.rotor_inertia_kg_m2,
        m.torque_constant_nm_per_a,
        m.back_emf_v_s_per_rad,
        m.resistance_ohm,
        m.inductance_h,
    )
    p[P_C0], p[P_VMAX], p[P_IMAX], p[P_WMAX] = (
        m.viscous_damping_nm_s_per_rad,
        m.max_voltage_v,
        m.peak_current_a,
        m.max_speed_rad_s,
    )
    p[P_KC], p[P_CC] = cp.torsional_stiffness_nm_per_rad, cp.damping_nm_s_per_rad
    p[P_K1] = bs.lead_m / (2.0 * math.pi)
    p[P_LEAD], p[P_J2], p[P_C1] = bs.lead_m, bs.screw_inertia_kg_m2, bs.viscous_damping_nm_s_per_rad
    p[P_G], p[P_E], p[P_D], p[P_DR] = (
        bs.shear_modulus_pa,
        bs.youngs_modulus_pa,
        bs.nominal_diameter_m,
        bs.root_diameter_m,
    )
    p[P_B0], p[P_TF0] = bs.bearing_to_nut_at_centre_m, bs.coulomb_torque_nm
    p[P_KP_DRAG] = bs.preload_drag_coefficient or preload_drag_coefficient(bs.nominal_diameter_m, bs.lead_m)
    p[P_WS_TF], p[P_CT] = bs.coulomb_smoothing_rad_s, bs.axial_damping_n_s_per_m
    p[P_HERTZ] = hertz_constant(dn.catalogue_rigidity_n_per_m, dn.dynamic_load_rating_n)
    p[P_PRE0] = dn.base_preload_n
    p[P_S0], p[P_S1], p[P_S2] = fr.bristle_stiffness_n_per_m, fr.bristle_damping_n_s_per_m, fr.viscous_n_s_per_m
    p[P_FC], p[P_FS], p[P_VS] = fr.coulomb_n, fr.static_n, fr.stribeck_velocity_m_s
    p[P_FRICTION_ON] = 1.0 if friction else 0.0
    p[P_LEVER], p[P_JSW], p[P_CSW] = sw.lever_m, sw.inertia_kg_m2, sw.viscous_damping_nm_s_per_rad
    p[P_MC], p[P_WS_SW] = sw.coulomb_friction_nm, sw.coulomb_smoothing_rad_s
    p[P_KIN] = TANGENT if sw.kinematics == "tangent" else SMALL_ANGLE
    p[P_MNUT] = dn.nut_mass_kg
    p[P_KP_POS], p[P_TI_POS], p[P_TD_POS], p[P_TF_POS] = (
        g.position_kp,
        g.position_ti_s,
        g.position_td_s,
        g.derivative_filter_s,
    )
    p[P_KP_SPD], p[P_TI_SPD], p[P_KP_CUR], p[P_TI_CUR] = g.speed_kp, g.speed_ti_s, g.current_kp, g.current_ti_s
    return p


@njit(cache=True)
def _linear_chain(p, x):
    """K_lin at nut position x (B = B_0 + x): Eqs 6-8 without the nut."""
    b = p[P_B0] + x
    k_theta = torsional_stiffness(p[P_G], p[P_D], b)
    k_s = axial_shaft_stiffness(p[P_E], p[P_DR], b)
    return linear_chain_stiffness(p[P_K1], k_theta, k_s)


@njit(cache=True)
def lumped_pump_moment(gamma, t, lump):
    """The pump's moment from its lumped model (systems/pump.py ``LumpedMoment``), shaft angle omega t:

        M = tanh(gamma / 0.01) (M_mean + sum_k a_k cos(k omega t) + b_k sin(k omega t)) s cos^2(gamma_ref) / cos^2(gamma)

    with s = dp / dp_ref. ``lump = (coef[enabled, M_mean, omega, s cos^2 gamma_ref], orders, a, b)``.
    """
    c, orders, a, b = lump
    if c[0] == 0.0:
        return 0.0
    m = c[1]
    wt = c[2] * t
    for k in range(orders.shape[0]):
        m += a[k] * math.cos(orders[k] * wt) + b[k] * math.sin(orders[k] * wt)
    cg = math.cos(gamma)
    return math.tanh(gamma / 0.01) * m * c[3] / (cg * cg)


@njit(cache=True)
def _evaluate(t, y, p, cmd, load, pzt, lump, dy, out):
    """The model with its three input signals: fills dy and out (OUTPUT_NAMES order) at (t, y)."""
    gamma_cmd = eval_signal(cmd[0], cmd[1], cmd[2], cmd[3], t)
    m_ext = eval_signal(load[0], load[1], load[2], load[3], t)
    f_pzt = eval_signal(pzt[0], pzt[1], pzt[2], pzt[3], t)
    if lump[0][0] != 0.0:
        m_ext += lumped_pump_moment(angle_from_nut(y[5], p[P_LEVER], p[P_KIN]), t, lump)
    mechanism_core(y, p, gamma_cmd, m_ext, f_pzt, 0.0, dy, out)


@njit(cache=True)
def mechanism_core(y, p, gamma_cmd, m_ext, f_pzt, j_extra, dy, out):
    """The mechanism for given input values: fills dy[:N_STATES] and out[:N_OUT] at state y[:N_STATES].

    ``m_ext``: total external moment on the swash plate (N*m, positive increases the angle); ``j_extra``: inertia
    added to the swash plate's about the pivot (kg*m^2, e.g. the pump pistons' reflected inertia).
    """
    i = y[0]
    w0 = y[1]
    twist = y[2]
    w1 = y[3]
    u = y[4]
    x = y[5]
    v = y[6]
    z = y[7]
    k1 = p[P_K1]
    preload = p[P_PRE0] + max(f_pzt, 0.0)

    # --- swash plate kinematics
    gamma = angle_from_nut(x, p[P_LEVER], p[P_KIN])
    g1, g2 = angle_derivatives(x, p[P_LEVER], p[P_KIN])
    gamma_dot = g1 * v

    # --- controller: position PID -> speed PI -> current PI (control/cascade.py)
    e_pos = gamma_cmd - gamma
    if p[P_TD_POS] > 0.0:
        d_term = -p[P_KP_POS] * p[P_TD_POS] * (gamma - y[9]) / p[P_TF_POS]
    else:
        d_term = 0.0
    dq = (gamma - y[9]) / p[P_TF_POS]
    w_cmd, d_ipos = pi_loop(e_pos, y[8], p[P_KP_POS], p[P_TI_POS], p[P_WMAX], d_term)
    i_cmd, d_ispd = pi_loop(w_cmd - w0, y[10], p[P_KP_SPD], p[P_TI_SPD], p[P_IMAX], 0.0)
    volt, d_icur = pi_loop(i_cmd - i, y[11], p[P_KP_CUR], p[P_TI_CUR], p[P_VMAX], p[P_CE] * w0)

    # --- motor (Eqs 11-13)
    di = armature_current_rate(volt, i, w0, p[P_R], p[P_L], p[P_CE])
    t_m = p[P_K2] * i

    # --- drive force (Eq 5) through the stiffness chain (Eqs 6-8)
    k_lin = _linear_chain(p, x)
    f_el, s_nut, k_t = chain_force(u, k_lin, preload, p[P_HERTZ])
    f_d = f_el + p[P_CT] * (k1 * w1 - v)

    # --- drive train (Eqs 1-3)
    t_in = p[P_KC] * twist + p[P_CC] * (w0 - w1)
    t_f = screw_friction_torque(w0, p[P_TF0], p[P_KP_DRAG], preload, p[P_LEAD], p[P_WS_TF])
    dw0 = (t_m - p[P_C0] * w0 - t_in - t_f) / p[P_J1]
    dw1 = (t_in - p[P_C1] * w1 - k1 * f_d) / p[P_J2]

    # --- LuGre friction on the nut (Eqs 14-16)
    if p[P_FRICTION_ON] > 0.0:
        dz = lugre_state_rate(v, z, p[P_S0], p[P_FC], p[P_FS], p[P_VS])
        f_f = lugre_force(v, z, dz, p[P_S0], p[P_S1], p[P_S2])
    else:
        dz = -z * 1e3  # friction off: the bristle state relaxes and plays no role
        f_f = 0.0

    # --- nut + swash plate as one body (Eq 10, swash_plate.py)
    m_sw = m_ext - p[P_CSW] * gamma_dot - p[P_MC] * smooth_sign(gamma_dot, p[P_WS_SW])
    j_sw = p[P_JSW] + j_extra
    m_eff = p[P_MNUT] + j_sw * g1 * g1
    dv = (f_d - f_f + g1 * m_sw - j_sw * g1 * g2 * v * v) / m_eff

    dy[0] = di
    dy[1] = dw0
    dy[2] = w0 - w1
    dy[3] = dw1
    dy[4] = k1 * w1 - v
    dy[5] = v
    dy[6] = dv
    dy[7] = dz
    dy[8] = d_ipos
    dy[9] = dq
    dy[10] = d_ispd
    dy[11] = d_icur

    out[0] = math.degrees(gamma_cmd)
    out[1] = math.degrees(gamma)
    out[2] = gamma
    out[3] = x
    out[4] = v
    out[5] = w0
    out[6] = w1
    out[7] = i
    out[8] = volt
    out[9] = t_m
    out[10] = i_cmd
    out[11] = w_cmd
    out[12] = f_d
    out[13] = f_f
    out[14] = m_ext
    out[15] = g1 * m_ext
    out[16] = k_t
    out[17] = s_nut
    out[18] = u
    out[19] = preload
    out[20] = max(f_pzt, 0.0)
    out[21] = t_in


@njit(cache=True)
def electromechanical_rhs(t, y, p, cmd, load, pzt, lump):
    """dy/dt of the mechanism (compiled)."""
    dy = np.empty(N_STATES)
    out = np.empty(N_OUT)
    _evaluate(t, y, p, cmd, load, pzt, lump, dy, out)
    return dy


@njit(cache=True)
def electromechanical_outputs(ts, ys, p, cmd, load, pzt, lump):
    """Named outputs at sampled times: array (N_OUT, n_t)."""
    n = ts.shape[0]
    res = np.empty((N_OUT, n))
    dy = np.empty(N_STATES)
    out = np.empty(N_OUT)
    for k in range(n):
        _evaluate(ts[k], ys[:, k].copy(), p, cmd, load, pzt, lump, dy, out)
        res[:, k] = out
    return res


def lumped_args(lumped=None, omega_rad_s: float = 0.0, pressure_scale: float = 1.0):
    """Kernel argument for an optional lumped pump moment (a ``systems.pump.LumpedMoment``); None: none."""
    if lumped is None:
        z = np.zeros(1)
        return (np.zeros(4), z, z, z)
    cg = math.cos(lumped.reference_angle_rad) ** 2
    return (np.array([1.0, lumped.mean_nm, omega_rad_s, pressure_scale * cg]),
            np.asarray(lumped.orders, dtype=float), np.asarray(lumped.cos_nm, dtype=float),
            np.asarray(lumped.sin_nm, dtype=float))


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


def initial_state(p: np.ndarray, gamma0: float, m0: float, f_pzt0: float) -> np.ndarray:
    """Static equilibrium at swash angle gamma0 under moment m0 and piezo force f_pzt0 (bristles relaxed,
    loops settled): F_d = -gamma'(x0) m0, chain deflection from the series law, T_in = K1 F_d = K2 i."""
    x0 = nut_from_angle(gamma0, p[P_LEVER], int(p[P_KIN]))
    g1, _ = angle_derivatives(x0, p[P_LEVER], int(p[P_KIN]))
    preload = p[P_PRE0] + max(f_pzt0, 0.0)
    f_d = -g1 * m0  # F_d balances the moment's force on the nut
    k_lin = _linear_chain(p, x0)
    if f_d == 0.0:
        u0 = 0.0
    else:
        bound = 10.0 * abs(f_d) / k_lin + 1e-6
        while chain_force(math.copysign(bound, f_d), k_lin, preload, p[P_HERTZ])[0] * math.copysign(1, f_d) < abs(f_d):
            bound *= 2.0
        u0 = brentq(lambda uu: chain_force(uu, k_lin, preload, p[P_HERTZ])[0] - f_d, 0.0, math.copysign(bound, f_d),
                    xtol=1e-16, rtol=1e-12)
    t_in = p[P_K1] * f_d
    i0 = t_in / p[P_K2]
    if abs(i0) > p[P_IMAX]:
        raise ConfigError(
            f"load.moment_nm = {m0:g}: holding it needs {abs(i0):.3g} A, above motor.peak_current_a = {p[P_IMAX]:g}; "
            "reduce the load or use a stronger motor / longer lever"
        )
    y0 = np.zeros(N_STATES)
    y0[0] = i0
    y0[2] = t_in / p[P_KC]
    y0[4] = u0
    y0[5] = x0
    y0[9] = angle_from_nut(x0, p[P_LEVER], int(p[P_KIN]))
    y0[10] = i0 if p[P_TI_SPD] > 0 else 0.0
    y0[11] = p[P_R] * i0
    return y0


def divergence_check(params):
    """A guard on sampled states: the nut far outside its travel or the motor far beyond its speed limit."""
    x_lim = 3.0 * params.swash_plate.lever_m * math.tan(params.swash_plate.max_angle_rad)
    w_lim = 3.0 * params.motor.max_speed_rad_s

    def check(ts, ys):
        bad = np.flatnonzero((np.abs(ys[5]) > x_lim) | (np.abs(ys[1]) > w_lim))
        if bad.size:
            k = bad[0]
            return (
                f"diverged at t = {ts[k]:.6g} s (nut at {ys[5, k] * 1e3:.4g} mm, motor at {ys[1, k]:.4g} rad/s, "
                "far outside the mechanism's travel and speed); check the controller gains and the load"
            )
        return None

    return check


def build_electromechanical(
    params,
    inputs: MechanismInputs,
    *,
    initial_angle_rad: float = 0.0,
    friction: bool = True,
    t0: float = 0.0,
    name: str = "electromechanical",
    lumped_pump=None,
    pump_speed_rad_s: float = 0.0,
) -> OdeSystem:
    """Assemble the mechanism with its inputs into an :class:`OdeSystem` (compiled RHS and outputs).

    ``lumped_pump``: an optional ``systems.pump.LumpedMoment`` whose moment (mean + ripple at shaft speed
    ``pump_speed_rad_s``, sign flipping with the angle) adds to the load input: the cheap pump for long studies.
    """
    gmax = params.swash_plate.max_angle_rad
    if abs(initial_angle_rad) > gmax * (1 + 1e-9):
        raise ConfigError(
            f"initial swash angle {math.degrees(initial_angle_rad):.4g} deg: outside +-{math.degrees(gmax):.4g} deg "
            "(swash_plate.max_angle_rad)"
        )
    p = pack_parameters(params, friction=friction)
    lump = lumped_args(lumped_pump, pump_speed_rad_s)
    args = (inputs.command_rad.args(), inputs.load_moment_nm.args(), inputs.piezo_force_n.args(), lump)
    m0 = float(inputs.load_moment_nm(t0)[0]) + lumped_pump_moment(initial_angle_rad, t0, lump)
    y0 = initial_state(p, initial_angle_rad, m0, float(inputs.piezo_force_n(t0)[0]))

    def rhs(t, y):
        return electromechanical_rhs(t, y, p, *args)

    def outputs(ts, ys):
        res = electromechanical_outputs(np.ascontiguousarray(ts), np.ascontiguousarray(ys), p, *args)
        return {name: res[k] for k, name in enumerate(OUTPUT_NAMES)}

    check = divergence_check(params)

    breakpoints = tuple(
        sorted(set(inputs.command_rad.breakpoints + inputs.load_moment_nm.breakpoints + inputs.piezo_force_n.breakpoints))
    )
    return OdeSystem(
        name=name,
        rhs=rhs,
        y0=y0,
        atol=STATE_ATOL.copy(),
        state_names=STATE_NAMES,
        state_units=STATE_UNITS,
        outputs=outputs,
        output_units=OUTPUT_UNITS,
        breakpoints=breakpoints,
        check=check,
        metadata={"parameter_vector": p, "friction": friction},
        kernel=electromechanical_rhs,
        kernel_args=(p, *args),
    )
