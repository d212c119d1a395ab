"""The compiled Rosenbrock-W backend ROS34PW2: order 3 with exact and with wrong Jacobians (the W property),
Van der Pol and the pump against Radau at tight tolerance, Jacobian reuse, failures."""

import math

import numpy as np
import pytest
from numba import njit
from scipy.integrate import solve_ivp

from swashplate.errors import SolverError
from swashplate.solve import BACKENDS, OdeSystem, SolverOptions, simulate
from swashplate.solve import rosw as W


# The kernels take the composed form (t, y, u, p, po) of every model of the package (u, p float vectors, po an
# int64 vector): they share the one compiled integrator entry point (_shared) instead of a copy per kernel.
def _args(*p):
    """``(u, p, po)`` with the parameters ``p``."""
    return np.zeros(1), np.array(p, dtype=float), np.zeros(1, dtype=np.int64)


def _linear_args(A, b, w):
    """``(u, p, po)`` of :func:`linear`: ``p = [A (row-major), b, w]``."""
    return _args(*np.ravel(A), *b, w)


@njit(cache=True)
def vdp(t, y, u, p, po):
    mu = p[0]
    return np.array([y[1], mu * (1.0 - y[0] ** 2) * y[1] - y[0]])


@njit(cache=True)
def linear(t, y, u, p, po):
    """y' = A y + b sin(w t), p = [A (n*n, row-major), b (n), w]."""
    n = y.shape[0]
    A = p[: n * n].reshape(n, n)
    b = p[n * n: n * n + n]
    w = p[n * n + n]
    return A @ y + b * math.sin(w * t)


@njit(cache=True)
def wrong_jac(t, y, u, p, po):
    """A deliberately poor Jacobian: 60 % of A plus a coupling A does not have."""
    n = y.shape[0]
    J = 0.6 * p[: n * n].reshape(n, n)
    J[0, 1] += 0.5
    return J


@njit(cache=True)
def nan_kernel(t, y, u, p, po):
    t_bad = p[0]
    return np.full(y.shape[0], np.nan) if t > t_bad else -y


def test_registered_and_documented():
    assert "ROS34PW2" in BACKENDS
    assert "Rang & Angermann" in W.__doc__ and "W-method" in W.__doc__


def test_tableau_is_stiffly_accurate_and_consistent():
    a, c, m, me, ci, d = W.TABLEAU
    assert m == pytest.approx(np.append(a[3, :3], 1.0))  # y_new = last stage's argument + its own increment
    assert ci[3] == pytest.approx(1.0) and ci[0] == 0.0
    assert d[0] == pytest.approx(W.GAMMA)


@pytest.mark.parametrize("jac", [None, wrong_jac], ids=["fd-jacobian", "wrong-jacobian"])
def test_third_order_with_fixed_steps_even_with_a_wrong_jacobian(jac):
    # fixed steps: huge tolerances accept every step; one Jacobian for the whole run (jac_max_age huge)
    A = np.array([[-1.0, 2.0], [-2.0, -1.0]])
    b = np.array([1.0, 0.5])
    y0 = np.array([1.0, 0.0])
    args = _linear_args(A, b, 3.0)
    ref = solve_ivp(lambda t, y: linear(t, y, *args), (0, 2), y0, method="DOP853", rtol=1e-13, atol=1e-13)
    errs, hs = [], [0.1, 0.05, 0.025, 0.0125]
    for h in hs:
        ts, sol, nfev, njev, *_ = W.solve(linear, 0.0, 2.0, y0, 0.1, 1e10, args=args, max_step=h,
                                          first_step=h, jac_kernel=jac, jac_max_age=10**9)
        assert np.allclose(np.diff(ts), h) and njev == 1
        errs.append(np.max(np.abs(sol(2.0) - ref.y[:, -1])))
    order = np.log(errs[0] / errs[-1]) / np.log(hs[0] / hs[-1])
    assert 2.7 < order < 3.5, (order, errs)


def test_van_der_pol_against_radau_and_jacobian_reuse():
    mu, T = 1e3, 2000.0
    y0 = np.array([2.0, 0.0])
    args = _args(mu)
    ref = solve_ivp(lambda t, y: vdp(t, y, *args), (0, T), y0, method="Radau", rtol=1e-10, atol=1e-10,
                    jac=lambda t, y: np.array([[0.0, 1.0], [-2 * mu * y[0] * y[1] - 1, mu * (1 - y[0] ** 2)]]),
                    dense_output=True)
    tq = np.linspace(0, T, 2001)
    errs = []
    for tol in (1e-6, 1e-8):
        ts, sol, nfev, njev, nrej, status, msg, nlu = W.solve(vdp, 0.0, T, y0, tol, tol, args=args)
        assert status == 0, msg
        errs.append(np.max(np.abs(sol(T) - ref.y[:, -1])))
        assert errs[-1] < 100 * tol
        # dense output along the whole trajectory, relaxation jumps included (there a tiny shift in time is a
        # large pointwise difference)
        assert np.max(np.abs(sol(tq)[0] - ref.sol(tq)[0])) < max(1e3 * tol, 1e-4)
        # the Jacobian is reused over many steps and the LU factors over some
        assert njev < 0.2 * (len(ts) - 1) and nlu < len(ts) - 1 + nrej
    assert errs[1] < errs[0]


def _system(kernel, args, y0, name="test", jac_kernel=None):
    y0 = np.asarray(y0, dtype=float)
    return OdeSystem(name, lambda t, y: kernel(t, y, *args), y0, np.full(len(y0), 1e-9),
                     tuple(f"y{i}" for i in range(len(y0))), ("-",) * len(y0),
                     lambda t, Y: {f"y{i}": Y[i] for i in range(len(y0))}, {f"y{i}": "-" for i in range(len(y0))},
                     kernel=kernel, kernel_args=args, jac_kernel=jac_kernel)


def test_non_finite_right_hand_side_raises_solver_error_with_the_time():
    ts, sol, nfev, njev, nrej, status, msg, _ = W.solve(nan_kernel, 0.0, 1.0, np.ones(2), 1e-6, 1e-9, args=_args(0.3))
    assert status == W.STATUS_NONFINITE and "not finite" in msg
    assert 0.29 < ts[-1] <= 0.3 and np.all(np.isfinite(sol(ts)))
    with pytest.raises(SolverError, match=r"nan: ROS34PW2 failed at t = 0\.3.*not finite"):
        simulate(_system(nan_kernel, _args(0.3), [1.0, 1.0], name="nan"), 1.0,
                 SolverOptions(method="ROS34PW2", progress=False))
    with pytest.raises(SolverError, match="not understood by ROS34PW2"):
        simulate(_system(vdp, _args(1e3), [2.0, 0.0]), 1.0,
                 SolverOptions(method="ROS34PW2", progress=False, backend_options={"order": 5}))


@pytest.mark.slow
def test_pump_against_radau_at_tight_tolerance():
    from swashplate.experiments.pump import pump_system_with_jacobian
    from swashplate.params import default_parameters
    from swashplate.systems.models.pump import SwashInput, pump_model

    model = pump_model(default_parameters(), swash=SwashInput.constant(math.radians(18)),
                       speed_rad_s=1500 * math.pi / 30, delivery_pressure_pa=35e6)
    system = pump_system_with_jacobian(model)
    T = 0.01  # a quarter revolution: every chamber passes a port transition
    ref = simulate(system, T, SolverOptions(method="Radau", rtol=1e-9, atol_scale=1e-2, progress=False))
    res = simulate(system, T, SolverOptions(method="ROS34PW2", progress=False))
    z = model.z
    dp = np.max(np.abs(res.states[1: z + 3] - ref.states[1: z + 3]))  # chamber and line pressures, Pa
    assert dp < 2e-4 * 35e6, dp
    # the port flows are steep functions of small pressure differences across the valve-plate transitions:
    # pointwise within 1 % of the peak flow, the mean (what the pump delivers) within 0.1 %
    q, q_ref = res["port_a_flow_m3_s"], ref["port_a_flow_m3_s"]
    assert np.max(np.abs(q - q_ref)) < 1e-2 * np.max(np.abs(q_ref))
    assert abs(np.mean(q) / np.mean(q_ref) - 1) < 1e-3
