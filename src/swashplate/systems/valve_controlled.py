"""The valve-controlled variable displacement mechanism (the paper's baseline) as one state vector and one RHS.

Signal path (model-spec §4): swash angle command -> position loop (P or PI with anti-windup, spool command
saturated) -> 4-way valve (second-order spool, turbulent edges) -> double-acting control cylinder (two
compressible chambers, cross-piston leakage) -> piston + swash plate as one body (centering spring, seal and
cradle damping, cradle friction) <- external moment on the plate.

State layout (SI; ``STATE_NAMES``):

    0 piston_position   x (m), + increases the swash angle; x = l tan(gamma) (or l gamma), as the nut
    1 piston_velocity   v (m/s)
    2 pressure_a        p_A (Pa, absolute), the chamber that pushes toward + gamma
    3 pressure_b        p_B (Pa, absolute)
    4 spool_position    x_v (-, fraction of full opening)
    5 spool_velocity    dx_v/dt (1/s)
    6 pos_integral      integrator of the position PI (spool units; constant when integral_time_s = 0)

One body in the piston coordinate (as systems/electromechanical.py and physics/swash_plate.py)::

    (m_p + J gamma'^2) a + J gamma' gamma'' v^2 = A (p_A - p_B) - F_s(x) - c_p v
                                                  + gamma' (M_ext - c_sw gammadot - M_c sgn(gammadot))

Position loop (control/cascade.pi_loop, back-calculation anti-windup, same as the electromechanical loops)::

    u = sat(K_p (gamma* - gamma) + I, +-u_max),   K_p = 2 pi f_c A l / Q_0    (per rad of swash angle)

with Q_0 = K_v sqrt((p_S - p_T)/2) the full-opening no-load flow: then the loop L(s) ~ 2 pi f_c / s below the
valve and hydraulic modes (piston speed Q_0 u / A, plate rate that over l).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..control.cascade import pi_loop
from ..errors import ConfigError
from ..physics.drivetrain import smooth_sign
from ..physics.swash_plate import SMALL_ANGLE, TANGENT, angle_derivatives, angle_from_nut, nut_from_angle
from ..physics.valve import (
    centering_spring_force,
    chamber_pressure_rate,
    chamber_volumes,
    flow_coefficient,
    four_way_valve_flows,
    no_load_flow,
    spool_acceleration,
    spool_opening,
)
from .legacy_mechanism import lumped_args, lumped_pump_moment
from .ode_system import OdeSystem
from .signals import Signal, eval_signal

__all__ = [
    "STATE_NAMES",
    "STATE_UNITS",
    "STATE_ATOL",
    "OUTPUT_NAMES",
    "OUTPUT_UNITS",
    "ValveInputs",
    "ValveGains",
    "valve_gains",
    "pack_valve_parameters",
    "valve_controlled_rhs",
    "valve_controlled_outputs",
    "build_valve_controlled",
    "linearize_valve_controlled",
    "piston_area",
]

STATE_NAMES = (
    "piston_position_m",
    "piston_velocity_m_s",
    "pressure_a_pa",
    "pressure_b_pa",
    "spool_position",
    "spool_velocity_1_s",
    "pos_integral",
)
STATE_UNITS = ("m", "m/s", "Pa", "Pa", "-", "1/s", "-")
N_STATES = len(STATE_NAMES)
#: Absolute tolerances per state: 1 nm, 1 um/s, 10 Pa, 1e-7 of full opening (and its rate), 1e-7 integrator.
STATE_ATOL = np.array([1e-9, 1e-6, 10.0, 10.0, 1e-7, 1e-4, 1e-7])

# parameter vector layout
(
    P_WV, P_ZV, P_KV, P_GN, P_PS, P_PT, P_DPT,
    P_AREA, P_HALF, P_V0, P_BETA, P_CIP, P_MP, P_CP, P_KS, P_F0, P_WS, P_PCAV,
    P_LEVER, P_JSW, P_CSW, P_MC, P_WS_SW, P_KIN,
    P_KP, P_TI, P_UMAX,
    N_PARAMS,
) = range(28)  # fmt: skip

OUTPUT_NAMES = (
    "command_deg",
    "swash_angle_deg",
    "swash_angle_rad",
    "piston_position_m",
    "piston_velocity_m_s",
    "pressure_a_pa",
    "pressure_b_pa",
    "load_pressure_pa",
    "spool_command",
    "spool_position",
    "flow_a_m3_s",
    "flow_b_m3_s",
    "hydraulic_force_n",
    "spring_force_n",
    "load_moment_nm",
    "load_force_n",
)
OUTPUT_UNITS = {
    "command_deg": "deg",
    "swash_angle_deg": "deg",
    "swash_angle_rad": "rad",
    "piston_position_m": "m",
    "piston_velocity_m_s": "m/s",
    "pressure_a_pa": "Pa",
    "pressure_b_pa": "Pa",
    "load_pressure_pa": "Pa",
    "spool_command": "-",
    "spool_position": "-",
    "flow_a_m3_s": "m^3/s",
    "flow_b_m3_s": "m^3/s",
    "hydraulic_force_n": "N",
    "spring_force_n": "N",
    "load_moment_nm": "N*m",
    "load_force_n": "N",
}
N_OUT = len(OUTPUT_NAMES)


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


def pack_valve_parameters(params) -> np.ndarray:
    """Flatten the valve, cylinder, swash plate and controller sections into the kernel's vector."""
    va, cy, sw = params.valve, params.valve_cylinder, params.swash_plate
    g = valve_gains(params)
    p = np.zeros(N_PARAMS)
    p[P_WV], p[P_ZV] = 2.0 * math.pi * va.natural_frequency_hz, va.damping_ratio
    p[P_KV], p[P_GN] = g.flow_coefficient, va.null_leakage_m3_s_per_pa
    p[P_PS], p[P_PT], p[P_DPT] = va.supply_pressure_pa, va.tank_pressure_pa, va.transition_pa
    p[P_AREA], p[P_HALF], p[P_V0] = piston_area(params), cy.half_stroke_m, cy.dead_volume_m3
    p[P_BETA], p[P_CIP] = cy.bulk_modulus_pa, cy.internal_leakage_m3_s_per_pa
    p[P_MP], p[P_CP] = cy.piston_mass_kg, cy.viscous_damping_n_s_per_m
    p[P_KS], p[P_F0], p[P_WS] = cy.spring_stiffness_n_per_m, cy.spring_preload_n, cy.spring_smoothing_m
    p[P_PCAV] = cy.cavitation_pressure_pa
    p[P_LEVER], p[P_JSW], p[P_CSW] = sw.lever_m, sw.inertia_kg_m2, sw.viscous_damping_nm_s_per_rad
    p[P_MC], p[P_WS_SW] = sw.coulomb_friction_nm, sw.coulomb_smoothing_rad_s
    p[P_KIN] = TANGENT if sw.kinematics == "tangent" else SMALL_ANGLE
    p[P_KP], p[P_TI], p[P_UMAX] = g.kp_per_rad, g.ti_s, g.max_command
    return p


@njit(cache=True)
def _evaluate(t, y, p, cmd, load, lump, dy, out):
    """The model: fills dy (state derivatives) and out (named outputs, OUTPUT_NAMES order) at (t, y)."""
    cmd_k, cmd_c, cmd_t, cmd_v = cmd
    ld_k, ld_c, ld_t, ld_v = load
    x = y[0]
    v = y[1]
    pa = y[2]
    pb = y[3]
    xv = y[4]
    xvd = y[5]
    area = p[P_AREA]

    gamma_cmd = eval_signal(cmd_k, cmd_c, cmd_t, cmd_v, t)
    m_ext = eval_signal(ld_k, ld_c, ld_t, ld_v, t)

    # --- swash plate kinematics (shared with the electromechanical mechanism)
    gamma = angle_from_nut(x, p[P_LEVER], p[P_KIN])
    if lump[0][0] != 0.0:  # the pump's lumped moment (mean + ripple, sign over centre)
        m_ext += lumped_pump_moment(gamma, t, lump)
    g1, g2 = angle_derivatives(x, p[P_LEVER], p[P_KIN])
    gamma_dot = g1 * v

    # --- position loop: u = sat(Kp e + I)
    u, d_int = pi_loop(gamma_cmd - gamma, y[6], p[P_KP], p[P_TI], p[P_UMAX], 0.0)

    # --- valve: spool dynamics and metering
    dxvd = spool_acceleration(u, xv, xvd, p[P_WV], p[P_ZV])
    opening = spool_opening(xv)
    qa, qb = four_way_valve_flows(opening, pa, pb, p[P_PS], p[P_PT], p[P_KV], p[P_GN], p[P_DPT])

    # --- cylinder chambers
    va, vb = chamber_volumes(x, area, p[P_HALF], p[P_V0])
    q_ip = p[P_CIP] * (pa - pb)
    na = qa - area * v - q_ip
    nb = qb + area * v + q_ip
    dpa = chamber_pressure_rate(pa, na, va, p[P_BETA], p[P_PCAV])
    dpb = chamber_pressure_rate(pb, nb, vb, p[P_BETA], p[P_PCAV])

    # --- piston + swash plate as one body
    f_h = area * (pa - pb)
    f_s = centering_spring_force(x, p[P_KS], p[P_F0], p[P_WS])
    m_sw = m_ext - p[P_CSW] * gamma_dot - p[P_MC] * smooth_sign(gamma_dot, p[P_WS_SW])
    m_eff = p[P_MP] + p[P_JSW] * g1 * g1
    dv = (f_h - f_s - p[P_CP] * v + g1 * m_sw - p[P_JSW] * g1 * g2 * v * v) / m_eff

    dy[0] = v
    dy[1] = dv
    dy[2] = dpa
    dy[3] = dpb
    dy[4] = xvd
    dy[5] = dxvd
    dy[6] = d_int

    out[0] = math.degrees(gamma_cmd)
    out[1] = math.degrees(gamma)
    out[2] = gamma
    out[3] = x
    out[4] = v
    out[5] = pa
    out[6] = pb
    out[7] = pa - pb
    out[8] = u
    out[9] = xv
    out[10] = qa
    out[11] = qb
    out[12] = f_h
    out[13] = f_s
    out[14] = m_ext
    out[15] = g1 * m_ext


@njit(cache=True)
def valve_controlled_rhs(t, y, p, cmd, load, lump):
    """dy/dt of the valve-controlled mechanism (compiled)."""
    dy = np.empty(N_STATES)
    out = np.empty(N_OUT)
    _evaluate(t, y, p, cmd, load, lump, dy, out)
    return dy


@njit(cache=True)
def valve_controlled_outputs(ts, ys, p, cmd, load, lump):
    """Named outputs at sampled times: array (N_OUT, n_t)."""
    n = ts.shape[0]
    res = np.empty((N_OUT, n))
    dy = np.empty(N_STATES)
    out = np.empty(N_OUT)
    for k in range(n):
        _evaluate(ts[k], ys[:, k].copy(), p, cmd, load, lump, dy, out)
        res[:, k] = out
    return res


@dataclass(frozen=True)
class ValveInputs:
    """The inputs of the valve-controlled mechanism: swash angle command (rad) and external moment (N*m)."""

    command_rad: Signal
    load_moment_nm: Signal


def _equilibrium(p: np.ndarray, command_rad: float, moment_nm: float) -> np.ndarray:
    """The state at rest under a constant command and moment.

    At rest the force balance fixes the load pressure p_A - p_B = (F_s(x) - gamma' M) / A; the two chamber flow
    balances (valve flow = cross-piston leakage) then fix p_A and the spool opening x_v (nested monotone root
    finds). With integral action the angle equals the command and the integrator holds x_v; with P only the
    angle settles x_v / K_p short of the command (the opening that makes up the leakage): a fixed point.
    """
    from scipy.optimize import brentq

    lever, kin = p[P_LEVER], int(p[P_KIN])
    area, c_ip = p[P_AREA], p[P_CIP]
    ps, pt, kv, gn, dpt = p[P_PS], p[P_PT], p[P_KV], p[P_GN], p[P_DPT]
    integral = p[P_TI] > 0.0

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

        umax = p[P_UMAX]
        if resid_b(-umax) * resid_b(umax) > 0:
            return None
        xv = brentq(resid_b, -umax, umax, xtol=1e-15, rtol=1e-14)
        return xv, p_a(xv)

    gamma = command_rad
    for _ in range(50):
        x = nut_from_angle(gamma, lever, kin)
        g1, _ = angle_derivatives(x, lever, kin)
        dp = (centering_spring_force(x, p[P_KS], p[P_F0], p[P_WS]) - g1 * moment_nm) / area
        sol = rest(dp)
        if sol is None:
            raise ConfigError(
                f"load.moment_nm = {moment_nm:g}: the valve-controlled mechanism cannot hold it at "
                f"{math.degrees(command_rad):.4g} deg (load pressure {dp / 1e6:.3g} MPa against a supply of "
                f"{(ps - pt) / 1e6:.3g} MPa); reduce the load or enlarge valve_cylinder.piston_diameter_m"
            )
        xv, pa = sol
        new_gamma = command_rad if integral else command_rad - xv / p[P_KP]
        if abs(new_gamma - gamma) < 1e-13:
            gamma = new_gamma
            break
        gamma = new_gamma
    y = np.zeros(N_STATES)
    y[0] = nut_from_angle(gamma, lever, kin)
    y[2] = pa
    y[3] = pa - dp
    y[4] = xv
    y[6] = xv if integral else 0.0
    return y


def build_valve_controlled(
    params,
    inputs: ValveInputs,
    *,
    initial_angle_rad: float = 0.0,
    t0: float = 0.0,
    name: str = "valve_controlled",
    parameter_vector: np.ndarray | None = None,
    lumped_pump=None,
    pump_speed_rad_s: float = 0.0,
) -> OdeSystem:
    """Assemble the valve-controlled mechanism with its inputs into an :class:`OdeSystem`.

    ``lumped_pump``: an optional ``systems.pump.LumpedMoment`` (the pump's moment, mean + ripple at shaft speed
    ``pump_speed_rad_s``, sign over centre) added to the moment input, as in ``build_electromechanical``.

    It starts at rest where a constant command ``initial_angle_rad`` and the moment at ``t0`` leave it (with P
    only, a few thousandths of a degree short of the command). ``parameter_vector`` overrides the packed
    parameters (used to open the loop for linearisation).
    """
    gmax = params.swash_plate.max_angle_rad
    if abs(initial_angle_rad) > gmax * (1 + 1e-9):
        raise ConfigError(
            f"initial swash angle {math.degrees(initial_angle_rad):.4g} deg: outside +-{math.degrees(gmax):.4g} deg "
            "(swash_plate.max_angle_rad)"
        )
    p = pack_valve_parameters(params) if parameter_vector is None else np.asarray(parameter_vector, float)
    lump = lumped_args(lumped_pump, pump_speed_rad_s)
    args = (inputs.command_rad.args(), inputs.load_moment_nm.args(), lump)
    m0 = float(inputs.load_moment_nm(t0)[0]) + lumped_pump_moment(initial_angle_rad, t0, lump)
    y0 = _equilibrium(p, initial_angle_rad, m0)

    def rhs(t, y):
        return valve_controlled_rhs(t, y, p, *args)

    def outputs(ts, ys):
        res = valve_controlled_outputs(np.ascontiguousarray(ts), np.ascontiguousarray(ys), p, *args)
        return {nm: res[k] for k, nm in enumerate(OUTPUT_NAMES)}

    x_lim = 1.5 * params.valve_cylinder.half_stroke_m
    p_lim = 10.0 * params.valve.supply_pressure_pa

    def check(ts, ys):
        bad = np.flatnonzero((np.abs(ys[0]) > x_lim) | (np.abs(ys[2]) > p_lim) | (np.abs(ys[3]) > p_lim))
        if bad.size:
            k = bad[0]
            return (
                f"diverged at t = {ts[k]:.6g} s (piston at {ys[0, k] * 1e3:.4g} mm, p_A {ys[2, k] / 1e6:.4g} MPa, "
                f"p_B {ys[3, k] / 1e6:.4g} MPa, far outside the cylinder's stroke and supply); check "
                "valve_controller.crossover_hz and the load"
            )
        return None

    breakpoints = tuple(sorted(set(inputs.command_rad.breakpoints + inputs.load_moment_nm.breakpoints)))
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
        metadata={"parameter_vector": p, "gains": valve_gains(params)},
        kernel=valve_controlled_rhs,
        kernel_args=(p, *args),
    )


def linearize_valve_controlled(
    params, angle_rad: float = 0.0, step_scale: float = 100.0, *, open_loop: bool = False, coulomb: bool = False
):
    """LTI model of the valve-controlled mechanism at rest near ``angle_rad`` (numerical Jacobian).

    ``coulomb=False`` (default) leaves the cradle's Coulomb friction out of the Jacobian: at rest its smoothed
    sgn has the slope M_c / w (here 1000 N*m*s/rad, a stiction artefact), while in any motion the model makes
    (the sine tests included) the plate slides and the friction is a bounded moment +-M_c. The viscous parts stay.

    ``open_loop=False``: input the angle command (rad), output the swash angle (rad): the closed loop T(s).
    ``open_loop=True``: the loop broken at the controller output: input the spool command u (before its clamp),
    output the swash angle: the plant G(s) seen by the controller, so that L(s) = C(s) G(s) with
    C(s) = K_p (1 + 1/(T_i s)). Returns ``(sys, x0)``; states that never move are removed.

    The spool-position column is a secant across the valve's null (see the code): under load the spool rests at a
    small bias opening x_v0 (it makes up the leakage), and a zero-lap valve's flow gain differs by direction.
    """
    import control

    from ..analysis.linearize import numerical_jacobian
    from .electromechanical import load_moment_signal

    load = load_moment_signal(params)
    p = pack_valve_parameters(params)
    system = build_valve_controlled(params, ValveInputs(Signal.constant(angle_rad), load), initial_angle_rad=angle_rad)
    x0 = np.asarray(system.y0, dtype=float)
    c_ref = angle_rad
    if not coulomb:
        p[P_MC] = 0.0
    p_a = p.copy()
    p_b = p.copy()
    if open_loop:
        # A with the controller removed (K_p = 0: u = I, a constant); B with K_p = 1 and no integral, so that
        # d f / d(command) = d f / d u. The command is shifted so the operating point's u is unchanged.
        u0 = p[P_KP] * (angle_rad - angle_from_nut(x0[0], p[P_LEVER], int(p[P_KIN]))) + x0[6]
        x0 = x0.copy()
        x0[6] = u0
        p_a[P_KP] = 0.0
        p_b[P_KP] = 1.0
        p_b[P_TI] = 0.0
        x0b = x0.copy()
        x0b[6] = 0.0
        c_ref_b = angle_from_nut(x0[0], p[P_LEVER], int(p[P_KIN])) + u0
    else:
        x0b = x0
        c_ref_b = c_ref
    load_args = load.args()
    lump = lumped_args()
    steps = STATE_ATOL * step_scale
    # the critical-centre kink: the spool column is a secant across the null, +-10 |x_v0| about the leakage
    # make-up bias x_v0, so that it gives the mean flow gain of the two edges, K_v (sqrt(p_S - p_A) +
    # sqrt(p_A - p_T)) / 2, that any motion larger than the bias sees (the one-sided slope at x_v0 alone
    # would give the extending edge's gain only: 0.35 dB off the sine test at 6 Hz)
    steps[4] = max(steps[4], 10.0 * abs(x0[4]))

    def f_x(x):
        return valve_controlled_rhs(0.0, x, p_a, Signal.constant(c_ref).args(), load_args, lump)

    def f_u(u):
        return valve_controlled_rhs(0.0, x0b, p_b, Signal.constant(c_ref_b + u[0]).args(), load_args, lump)

    k_out = OUTPUT_NAMES.index("swash_angle_rad")

    def h_x(x):
        return valve_controlled_outputs(np.zeros(1), x.reshape(-1, 1).copy(), p_a, Signal.constant(c_ref).args(),
                                        load_args, lump)[k_out]

    a = numerical_jacobian(f_x, x0, steps)
    b = numerical_jacobian(f_u, np.zeros(1), np.array([math.radians(1e-3)] if not open_loop else [1e-5]))
    c = numerical_jacobian(h_x, x0, steps)
    keep = ~((np.abs(a).max(axis=1) == 0.0) & (np.abs(b).max(axis=1) == 0.0))
    a, b, c = a[np.ix_(keep, keep)], b[keep], c[:, keep]
    return control.ss(a, b, c, np.zeros((1, 1))), x0[keep]
