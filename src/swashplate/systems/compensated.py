"""Mechanism + pump + piezo stack in the double nut with the stiffness-compensation loop: one RHS.

State layout: the coupled mechanism + pump states (:mod:`swashplate.systems.coupled`), then the piezo's

    u        stack voltage (V), through the amplifier lag
    h        plant hysteresis state (N, Eq 17)
    h_model  the feedforward's model hysteresis state (N)
    i_force  force-loop integrator (V)
    load     low-pass filtered |nut load| (N), the law's measurement

The stack force y = k1 u^3 + k2 u^2 + d_p u - h; the preload is F_pre,0 + r max(y, 0) with r the clamped
stack's delivered share (control/stiffness_compensation.py), so the piezo sets the double nut's stiffness.
With ``compensation=False`` the voltage command is zero: the same plant, without the law.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..control.stiffness_compensation import (
    delivered_force_ratio,
    invert_polynomial,
    preload_request,
    stack_force_limit,
)
from ..physics.piezo import hysteresis_rate, polynomial
from .coupled import N_PUMP_OUT, PUMP_OUTPUTS, build_coupled, coupled_core
from .legacy_mechanism import N_OUT, N_STATES, OUTPUT_NAMES, P_PRE0, MechanismInputs
from .ode_system import OdeSystem
from .pump import PumpModel, Z
from .signals import eval_signal

__all__ = ["build_compensated", "PIEZO_OUTPUTS", "pack_piezo"]

PIEZO_STATES = ("piezo_voltage_v", "piezo_hysteresis_n", "piezo_model_hysteresis_n", "force_integral_v",
                "load_estimate_n")
PIEZO_OUTPUTS = ("piezo_voltage_v", "piezo_stack_force_n", "piezo_force_reference_n", "piezo_current_a",
                 "load_estimate_n")
N_PZ_OUT = len(PIEZO_OUTPUTS)
_DRIVE = OUTPUT_NAMES.index("drive_force_n")
_GAMMA = OUTPUT_NAMES.index("swash_angle_rad")
_PIEZO_OUT = OUTPUT_NAMES.index("piezo_force_n")

(Q_K1, Q_K2, Q_DP, Q_AL, Q_BE, Q_LA, M_K1, M_K2, M_DP, M_AL, M_BE, M_LA, Q_UMIN, Q_UMAX, Q_CAP, Q_IAMP, Q_TAMP,
 Q_KP, Q_KI, Q_RATIO, Q_DELIV, Q_MARGIN, Q_THR, Q_FRAC, Q_TFILT, Q_ON, N_Q) = range(27)  # fmt: skip


def pack_piezo(params, compensation: bool, model_scale: np.ndarray | None = None) -> np.ndarray:
    """Piezo + law parameter vector. ``model_scale`` multiplies the feedforward model's six Bouc-Wen values
    (plant mismatch studies); None: model = plant."""
    pz, sc = params.piezo, params.stiffness_compensation
    theta = np.array([pz.k1_n_per_v3, pz.k2_n_per_v2, pz.dp_n_per_v, pz.alpha_n_per_v, pz.beta_per_v, pz.lambda_per_v])
    q = np.zeros(N_Q)
    q[Q_K1:Q_LA + 1] = theta
    q[M_K1:M_LA + 1] = theta * (1.0 if model_scale is None else np.asarray(model_scale, float))
    q[Q_UMIN], q[Q_UMAX], q[Q_CAP] = pz.min_voltage_v, pz.max_voltage_v, pz.capacitance_f
    q[Q_IAMP], q[Q_TAMP] = sc.amplifier_current_a, sc.amplifier_time_constant_s
    q[Q_KP], q[Q_KI] = sc.force_kp_v_per_n, sc.force_ki_v_per_n_s
    ratio = delivered_force_ratio(params)
    q[Q_RATIO] = ratio
    q[Q_DELIV] = ratio * stack_force_limit(params)
    q[Q_MARGIN], q[Q_THR], q[Q_FRAC] = sc.engagement_margin, sc.move_threshold_rad, sc.move_force_fraction
    q[Q_TFILT] = sc.load_filter_time_s
    q[Q_ON] = 1.0 if compensation else 0.0
    return q


@njit(cache=True)
def _compensated(t, y, p, cmd, load, q, P, tab_ang, tab_a, tab_b, wt, wv, dy, out, pout, zout):
    """Mechanism + pump (coupled_core) with the preload F_pre,0 + r max(y, 0), y = k1 u^3 + k2 u^2 + d_p u - h
    (Eq 17), and the piezo loop of control/stiffness_compensation.py: u' = clamp((u_cmd - u)/tau, +-I_max/C),
    h' = alpha u' - beta |u'| h - lambda u' |h| (plant and model), PI integrator, first-order load filter."""
    o = N_STATES + 3 + int(P[Z])
    u = y[o]
    h = y[o + 1]
    hm = y[o + 2]
    i_f = y[o + 3]
    f_load = y[o + 4]
    y_stack = polynomial(u, q[Q_K1], q[Q_K2], q[Q_DP]) - h
    f_deliv = q[Q_RATIO] * max(y_stack, 0.0)
    gamma_cmd = eval_signal(cmd[0], cmd[1], cmd[2], cmd[3], t)
    m_ext = eval_signal(load[0], load[1], load[2], load[3], t)
    coupled_core(t, y, p, gamma_cmd, m_ext, f_deliv, P, tab_ang, tab_a, tab_b, wt, wv, dy, out, pout)
    # the law: delivered force wanted -> stack force reference
    if q[Q_ON] > 0.0:
        want = preload_request(f_load, gamma_cmd - out[_GAMMA], p[P_PRE0], q[Q_DELIV], q[Q_MARGIN], q[Q_THR],
                               q[Q_FRAC])
        y_ref = want / q[Q_RATIO]
        u_ff = invert_polynomial(y_ref + hm, q[M_K1], q[M_K2], q[M_DP], q[Q_UMIN], q[Q_UMAX])
        e = y_ref - y_stack
        u_raw = u_ff + q[Q_KP] * e + i_f
        u_cmd = min(max(u_raw, q[Q_UMIN]), q[Q_UMAX])
        di = q[Q_KI] * e + (u_cmd - u_raw) / max(q[Q_KP] / max(q[Q_KI], 1e-12), 1e-4)
    else:
        y_ref = 0.0
        u_cmd = 0.0
        di = -i_f * 1e3
    slew = q[Q_IAMP] / q[Q_CAP]
    udot = min(max((u_cmd - u) / q[Q_TAMP], -slew), slew)
    dy[o] = udot
    dy[o + 1] = hysteresis_rate(h, udot, q[Q_AL], q[Q_BE], q[Q_LA])
    dy[o + 2] = hysteresis_rate(hm, udot, q[M_AL], q[M_BE], q[M_LA])
    dy[o + 3] = di
    dy[o + 4] = (abs(out[_DRIVE]) - f_load) / q[Q_TFILT]
    out[_PIEZO_OUT] = f_deliv
    zout[0] = u
    zout[1] = y_stack
    zout[2] = y_ref
    zout[3] = q[Q_CAP] * udot
    zout[4] = f_load


@njit(cache=True)
def compensated_rhs(t, y, p, cmd, load, q, P, tab_ang, tab_a, tab_b, wt, wv):
    """dy/dt of mechanism + pump + piezo loop (compiled)."""
    dy = np.empty(y.shape[0])
    _compensated(t, y, p, cmd, load, q, P, tab_ang, tab_a, tab_b, wt, wv, dy, np.empty(N_OUT), np.empty(N_PUMP_OUT),
                 np.empty(N_PZ_OUT))
    return dy


@njit(cache=True)
def compensated_outputs(ts, ys, p, cmd, load, q, P, tab_ang, tab_a, tab_b, wt, wv):
    n = ts.shape[0]
    res = np.empty((N_OUT + N_PUMP_OUT + N_PZ_OUT, n))
    dy = np.empty(ys.shape[0])
    out = np.empty(N_OUT)
    pout = np.empty(N_PUMP_OUT)
    zout = np.empty(N_PZ_OUT)
    for k in range(n):
        _compensated(ts[k], ys[:, k].copy(), p, cmd, load, q, P, tab_ang, tab_a, tab_b, wt, wv, dy, out, pout, zout)
        res[:N_OUT, k] = out
        res[N_OUT:N_OUT + N_PUMP_OUT, k] = pout
        res[N_OUT + N_PUMP_OUT:, k] = zout
    return res


def build_compensated(
    params,
    inputs: MechanismInputs,
    pump: PumpModel,
    *,
    compensation: bool = True,
    initial_angle_rad: float = 0.0,
    friction: bool = True,
    t0: float = 0.0,
    model_scale=None,
) -> OdeSystem:
    """Mechanism + pump + piezo. The piezo starts de-energised (u = h = 0); the mechanism at rest under the pump."""
    base = build_coupled(params, inputs, pump, initial_angle_rad=initial_angle_rad, friction=friction, t0=t0)
    p = base.metadata["parameter_vector"]
    q = pack_piezo(params, compensation, model_scale)
    sig = (inputs.command_rad.args(), inputs.load_moment_nm.args())
    parr = (pump.P, pump.tab_ang, pump.tab_a, pump.tab_b, pump.speed_t, pump.speed_v)
    all_args = (p, *sig, q, *parr)
    y0 = np.concatenate([base.y0, np.zeros(len(PIEZO_STATES))])
    atol = np.concatenate([base.atol, np.array([1e-4, 1e-3, 1e-3, 1e-5, 1e-2])])
    z = pump.z
    names = OUTPUT_NAMES + PUMP_OUTPUTS + PIEZO_OUTPUTS

    def rhs(t, y):
        return compensated_rhs(t, y, *all_args)

    def outputs(ts, ys):
        r = compensated_outputs(np.ascontiguousarray(ts), np.ascontiguousarray(ys), *all_args)
        d = {n: r[k] for k, n in enumerate(names)}
        for i in range(z):
            d[f"chamber_pressure_{i + 1}_pa"] = ys[N_STATES + 1 + i]
        return d

    units = dict(base.output_units)
    units.update({"piezo_voltage_v": "V", "piezo_stack_force_n": "N", "piezo_force_reference_n": "N",
                  "piezo_current_a": "A", "load_estimate_n": "N"})
    base_check = base.check

    def check(ts, ys):
        return base_check(ts, ys)

    return OdeSystem(
        name="electromechanical+pump+piezo" + ("" if compensation else " (no compensation)"),
        rhs=rhs, y0=y0, atol=atol, state_names=base.state_names + PIEZO_STATES,
        state_units=base.state_units + ("V", "N", "N", "V", "N"), outputs=outputs, output_units=units,
        breakpoints=base.breakpoints, check=check,
        metadata={**base.metadata, "piezo_vector": q, "compensation": compensation},
        kernel=compensated_rhs, kernel_args=all_args,
    )
