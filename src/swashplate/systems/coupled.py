"""The electromechanical mechanism driving the per-chamber pump: one state vector, one right-hand side.

State layout: the mechanism's 12 states (:data:`~swashplate.systems.electromechanical.STATE_NAMES`), then the
pump's ``[shaft angle, p_1 .. p_z, p_A, p_B]`` (:mod:`swashplate.systems.pump`).

Coupling (model-spec §1.4, §3): the pump sees the mechanism's swash angle gamma = gamma(x) and rate
gamma' v; the mechanism sees the pump's moment on the plate (pressure + piston inertia + slipper friction,
positive increases gamma) plus any external moment input. The pistons' axial inertia enters through
``J_add = sum m (R cos(phi_i) / cos^2 gamma)^2`` added to the swash plate's inertia, with the kernel called at
zero swash acceleration: no algebraic loop (see ``pump_chambers``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..physics.swash_plate import angle_derivatives, angle_from_nut
from .legacy_mechanism import (
    N_OUT,
    N_STATES,
    OUTPUT_NAMES,
    OUTPUT_UNITS,
    P_KIN,
    P_LEVER,
    STATE_ATOL,
    STATE_NAMES,
    STATE_UNITS,
    MechanismInputs,
    divergence_check,
    initial_state,
    mechanism_core,
    pack_parameters,
)
from .ode_system import OdeSystem
from .pump import PumpModel, Z, pump_chambers, pump_lines, speed_input, state_atol
from .pump import initial_state as pump_initial_state
from .signals import eval_signal

__all__ = ["build_coupled", "coupled_rhs", "coupled_core", "PUMP_OUTPUTS", "N_PUMP_OUT", "pump_start"]

#: Pump signals added to the mechanism's outputs.
PUMP_OUTPUTS = (
    "shaft_angle_rad",
    "delivery_flow_m3_s",
    "port_b_flow_m3_s",
    "line_a_pressure_pa",
    "line_b_pressure_pa",
    "swash_moment_nm",
    "swash_moment_pressure_nm",
    "swash_moment_inertia_nm",
    "shaft_torque_nm",
    "piston_inertia_at_pivot_kg_m2",
)
N_PUMP_OUT = len(PUMP_OUTPUTS)
_OUT_LOAD_MOMENT = OUTPUT_NAMES.index("load_moment_nm")
_OUT_LOAD_FORCE = OUTPUT_NAMES.index("load_force_n")


@njit(cache=True)
def _coupled(t, y, p, cmd, load, pzt, P, tab_ang, tab_a, tab_b, wt, wv, dy, out, pout):
    """The coupled model with its input signals evaluated at t (see coupled_core)."""
    gamma_cmd = eval_signal(cmd[0], cmd[1], cmd[2], cmd[3], t)
    m_ext = eval_signal(load[0], load[1], load[2], load[3], t)
    f_pzt = eval_signal(pzt[0], pzt[1], pzt[2], pzt[3], t)
    coupled_core(t, y, p, gamma_cmd, m_ext, f_pzt, P, tab_ang, tab_a, tab_b, wt, wv, dy, out, pout)


@njit(cache=True)
def coupled_core(t, y, p, gamma_cmd, m_ext, f_pzt, P, tab_ang, tab_a, tab_b, wt, wv, dy, out, pout):
    """Mechanism + pump for given input values: fills dy over the mechanism's and pump's states."""
    z = int(P[Z])
    x = y[5]
    v = y[6]
    gamma = angle_from_nut(x, p[P_LEVER], p[P_KIN])
    g1, _ = angle_derivatives(x, p[P_LEVER], p[P_KIN])
    gdot = g1 * v
    omega, alpha = speed_input(t, P, wt, wv)
    o = N_STATES
    pch = y[o + 1 : o + 1 + z]
    p_a = y[o + 1 + z]
    p_b = y[o + 2 + z]
    dpch = dy[o + 1 : o + 1 + z]
    qa, qb, ql, qd, mp, mi, mf, tq, jadd, store = pump_chambers(
        y[o], omega, alpha, gamma, gdot, 0.0, pch, p_a, p_b, P, tab_ang, tab_a, tab_b, dpch
    )
    dpa, dpb, q_load, q_rel, q_ca, q_cb = pump_lines(p_a, p_b, qa, qb, P)
    dy[o] = omega
    dy[o + 1 + z] = dpa
    dy[o + 2 + z] = dpb
    m_pump = mp + mi + mf
    mechanism_core(y, p, gamma_cmd, m_ext + m_pump, f_pzt, jadd, dy, out)
    out[_OUT_LOAD_MOMENT] = m_ext + m_pump  # the total moment on the plate
    out[_OUT_LOAD_FORCE] = g1 * (m_ext + m_pump)
    pout[0] = y[o]
    pout[1] = qa
    pout[2] = qb
    pout[3] = p_a
    pout[4] = p_b
    pout[5] = m_pump
    pout[6] = mp
    pout[7] = mi
    pout[8] = tq
    pout[9] = jadd


@njit(cache=True)
def coupled_rhs(t, y, p, cmd, load, pzt, P, tab_ang, tab_a, tab_b, wt, wv):
    """dy/dt of mechanism + pump (compiled)."""
    dy = np.empty(y.shape[0])
    out = np.empty(N_OUT)
    pout = np.empty(N_PUMP_OUT)
    _coupled(t, y, p, cmd, load, pzt, P, tab_ang, tab_a, tab_b, wt, wv, dy, out, pout)
    return dy


@njit(cache=True)
def coupled_outputs(ts, ys, p, cmd, load, pzt, P, tab_ang, tab_a, tab_b, wt, wv):
    n = ts.shape[0]
    res = np.empty((N_OUT + N_PUMP_OUT, n))
    dy = np.empty(ys.shape[0])
    out = np.empty(N_OUT)
    pout = np.empty(N_PUMP_OUT)
    for k in range(n):
        _coupled(ts[k], ys[:, k].copy(), p, cmd, load, pzt, P, tab_ang, tab_a, tab_b, wt, wv, dy, out, pout)
        res[:N_OUT, k] = out
        res[N_OUT:, k] = pout
    return res


def pump_start(pump: PumpModel, angle_rad: float, t0: float) -> tuple[np.ndarray, float]:
    """The pump's near-periodic initial state and its moment on the plate at rest at ``angle_rad``."""
    z = pump.z
    y_pump = pump_initial_state(pump, t0)
    omega, alpha = speed_input(t0, pump.P, pump.speed_t, pump.speed_v)
    res = pump_chambers(y_pump[0], omega, alpha, angle_rad, 0.0, 0.0, y_pump[1 : 1 + z].copy(), y_pump[1 + z],
                        y_pump[2 + z], pump.P, pump.tab_ang, pump.tab_a, pump.tab_b, np.empty(z))
    return y_pump, float(res[4] + res[5] + res[6])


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
    p = pack_parameters(params, friction=friction)
    sig = (inputs.command_rad.args(), inputs.load_moment_nm.args(), inputs.piezo_force_n.args())
    parr = (pump.P, pump.tab_ang, pump.tab_a, pump.tab_b, pump.speed_t, pump.speed_v)
    z = pump.z
    y_pump, m_pump0 = pump_start(pump, initial_angle_rad, t0)
    m0 = m_pump0 + float(inputs.load_moment_nm(t0)[0])
    y_mech = initial_state(p, initial_angle_rad, m0, float(inputs.piezo_force_n(t0)[0]))
    y0 = np.concatenate([y_mech, y_pump])
    atol = np.concatenate([STATE_ATOL, state_atol(pump)[: 3 + z]])
    names = STATE_NAMES + pump.state_names()[: 3 + z]
    units = STATE_UNITS + ("rad",) + ("Pa",) * (z + 2)
    all_args = (p, *sig, *parr)

    def rhs(t, y):
        return coupled_rhs(t, y, *all_args)

    out_names = OUTPUT_NAMES + PUMP_OUTPUTS

    def outputs(ts, ys):
        r = coupled_outputs(np.ascontiguousarray(ts), np.ascontiguousarray(ys), *all_args)
        d = {n: r[k] for k, n in enumerate(out_names)}
        for i in range(z):
            d[f"chamber_pressure_{i + 1}_pa"] = ys[N_STATES + 1 + i]
        return d

    out_units = dict(OUTPUT_UNITS)
    out_units.update({
        "shaft_angle_rad": "rad", "delivery_flow_m3_s": "m^3/s", "port_b_flow_m3_s": "m^3/s",
        "line_a_pressure_pa": "Pa", "line_b_pressure_pa": "Pa", "swash_moment_nm": "N*m",
        "swash_moment_pressure_nm": "N*m", "swash_moment_inertia_nm": "N*m", "shaft_torque_nm": "N*m",
        "piston_inertia_at_pivot_kg_m2": "kg*m^2",
    })
    out_units.update({f"chamber_pressure_{i + 1}_pa": "Pa" for i in range(z)})
    mech_check = divergence_check(params)

    def check(ts, ys):
        return mech_check(ts, ys[:N_STATES])

    bps = tuple(sorted(set(inputs.command_rad.breakpoints + inputs.load_moment_nm.breakpoints
                           + inputs.piezo_force_n.breakpoints)))
    return OdeSystem(
        name=name, rhs=rhs, y0=y0, atol=atol, state_names=names, state_units=units, outputs=outputs,
        output_units=out_units, breakpoints=bps, check=check,
        metadata={"parameter_vector": p, "friction": friction, "pump": pump.metadata},
        kernel=coupled_rhs, kernel_args=all_args,
    )
