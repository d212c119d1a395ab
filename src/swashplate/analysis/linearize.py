"""Linearisation of a right-hand side at an operating point: numerical Jacobian -> LTI state space.

    dx/dt = f(x, u) ~ A dx + B du,   y = h(x) ~ C dx,   A = df/dx, B = df/du, C = dh/dx

by central differences with a per-state step scaled by the state's absolute tolerance (so a nanometre state
gets a nanometre-scale step). The LTI model is a python-control ``StateSpace``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["numerical_jacobian", "lti_from_functions", "linearize_mechanism"]


def numerical_jacobian(f, x0: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """Central-difference Jacobian of f: R^n -> R^m at x0 with per-component steps."""
    x0 = np.asarray(x0, dtype=float)
    f0 = np.asarray(f(x0))
    jac = np.empty((f0.size, x0.size))
    for k in range(x0.size):
        h = steps[k]
        xp = x0.copy()
        xm = x0.copy()
        xp[k] += h
        xm[k] -= h
        jac[:, k] = (np.asarray(f(xp)) - np.asarray(f(xm))) / (2.0 * h)
    return jac


def lti_from_functions(f_x, f_u, h_x, x0: np.ndarray, steps: np.ndarray, du: float, x_u: np.ndarray | None = None):
    """``control.StateSpace`` from dx/dt = f(x, u), y = h(x): A = df_x/dx at x0, B = df_u/du (at ``x_u``, default
    x0, with step ``du``), C = dh/dx; states that never move (zero rows of A and B, e.g. the integrator of a loop
    configured without integral action) are removed. Returns ``(sys, keep)`` with ``keep`` the kept-state mask."""
    import control

    a = numerical_jacobian(f_x, x0, steps)
    b = numerical_jacobian(f_u, np.zeros(1), np.array([du]))
    c = numerical_jacobian(h_x, x0, steps)
    keep = ~((np.abs(a).max(axis=1) == 0.0) & (np.abs(b).max(axis=1) == 0.0))
    return control.ss(a[np.ix_(keep, keep)], b[keep], c[:, keep], np.zeros((1, 1))), keep


def linearize_mechanism(params, angle_rad: float = 0.0, friction: bool = True, step_scale: float = 100.0):
    """LTI model of the electromechanical mechanism at rest at ``angle_rad``: input command (rad),
    output swash angle (rad). Returns ``(sys, x0)`` with ``sys`` a ``control.StateSpace`` over the states that
    move (a loop configured without integral action contributes a constant state, which is removed)."""
    from ..systems.legacy_mechanism import (
        OUTPUT_NAMES,
        STATE_ATOL,
        MechanismInputs,
        build_electromechanical,
        electromechanical_outputs,
        electromechanical_rhs,
        load_moment_signal,
        lumped_args,
    )
    from ..systems.signals import Signal

    load = load_moment_signal(params)
    pz = Signal.constant(params.piezo_preload.force_n)
    system = build_electromechanical(
        params, MechanismInputs(Signal.constant(angle_rad), load, pz), initial_angle_rad=angle_rad, friction=friction
    )
    p = system.metadata["parameter_vector"]
    x0 = np.asarray(system.y0, dtype=float)
    steps = STATE_ATOL * step_scale
    k_out = OUTPUT_NAMES.index("swash_angle_rad")
    lump = lumped_args()

    def f_x(x):
        return electromechanical_rhs(0.0, x, p, Signal.constant(angle_rad).args(), load.args(), pz.args(), lump)

    def f_u(u):
        return electromechanical_rhs(0.0, x0, p, Signal.constant(angle_rad + u[0]).args(), load.args(), pz.args(),
                                    lump)

    def h_x(x):
        return electromechanical_outputs(np.zeros(1), x.reshape(-1, 1).copy(), p, Signal.constant(angle_rad).args(),
                                         load.args(), pz.args(), lump)[k_out]

    sys_, keep = lti_from_functions(f_x, f_u, h_x, x0, steps, math.radians(1e-3))
    return sys_, x0[keep]
