"""The compiled Rodas4 backend: stiff references (Van der Pol, linear y' = A y), order, dense output, failures,
and the pump against LSODA."""

import math

import numpy as np
import pytest
import scipy.linalg
from numba import njit
from scipy.integrate import solve_ivp

from swashplate.errors import SolverError
from swashplate.solve import BACKENDS, OdeSystem, SolverOptions, simulate
from swashplate.solve import _driver as D
from swashplate.solve import rosenbrock as R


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
def linear_jac(t, y, u, p, po):
    n = y.shape[0]
    return p[: n * n].reshape(n, n).copy()


@njit(cache=True)
def nan_kernel(t, y, u, p, po):
    t_bad = p[0]
    return np.full(y.shape[0], np.nan) if t > t_bad else -y


@njit(cache=True)
def decay(t, y):
    """Not in the composed form: the per-kernel entry points (generated, process)."""
    return -y


def _stiff_matrix():
    """A non-normal matrix with eigenvalues -1, -10, -1e3, -1e6 (stiffness ratio 1e6)."""
    rng = np.random.default_rng(1)
    S = np.eye(4) + 0.3 * rng.standard_normal((4, 4))
    return np.ascontiguousarray(S @ np.diag([-1.0, -10.0, -1e3, -1e6]) @ np.linalg.inv(S))


def test_registered_and_documented():
    assert "Rodas4" in BACKENDS
    assert "rodas.f" in R.__doc__ and "Hairer" in R.__doc__


@pytest.fixture(scope="module")
def vdp_reference():
    mu, T = 1e3, 2000.0
    y0 = np.array([2.0, 0.0])
    args = _args(mu)
    ref = solve_ivp(lambda t, y: vdp(t, y, *args), (0, T), y0, method="Radau", rtol=1e-10, atol=1e-10,
                    jac=lambda t, y: np.array([[0.0, 1.0], [-2 * mu * y[0] * y[1] - 1, mu * (1 - y[0] ** 2)]]),
                    dense_output=True)
    return mu, T, y0, ref


def test_van_der_pol_error_scales_with_tolerance(vdp_reference):
    mu, T, y0, ref = vdp_reference
    tols = [1e-5, 1e-6, 1e-7, 1e-8]
    errs, steps = [], []
    tq = np.linspace(0, T, 2001)
    for tol in tols:
        ts, sol, nfev, njev, nrej, status, msg = R.solve(vdp, 0.0, T, y0, tol, tol, args=_args(mu))
        assert status == 0, msg
        errs.append(np.max(np.abs(sol(T) - ref.y[:, -1])))
        steps.append(len(ts) - 1)
        # dense output along the whole trajectory (relaxation jumps included): within a few hundred tol
        assert np.max(np.abs(sol(tq)[0] - ref.sol(tq)[0])) < 1e3 * tol
    errs = np.array(errs)
    assert np.all(errs < 30 * np.array(tols)), errs
    slope = np.polyfit(np.log(tols), np.log(errs), 1)[0]
    assert 0.75 < slope < 1.3, (slope, errs)  # tolerance proportionality
    # L-stable and stiff: a few hundred steps per relaxation cycle, not the ~1e6 of an explicit method
    assert steps[1] < 2000 and steps[-1] > steps[0]


@pytest.mark.parametrize("nonautonomous", [False, True])
def test_fourth_order_with_fixed_steps(nonautonomous):
    # fixed steps: huge tolerances accept every step, max_step = first_step = h
    A = np.array([[-1.0, 2.0], [-2.0, -1.0]])
    b = np.array([1.0, 0.5]) if nonautonomous else np.zeros(2)
    y0 = np.array([1.0, 0.0])
    args = _linear_args(A, b, 3.0)
    ref = solve_ivp(lambda t, y: linear(t, y, *args), (0, 2), y0, method="DOP853", rtol=1e-13, atol=1e-13)
    errs = []
    hs = [0.1, 0.05, 0.025]
    for h in hs:
        ts, sol, *_ = R.solve(linear, 0.0, 2.0, y0, 0.1, 1e10, args=args, max_step=h, first_step=h)
        assert np.allclose(np.diff(ts), h)
        errs.append(np.max(np.abs(sol(2.0) - ref.y[:, -1])))
    order = np.log(errs[0] / errs[-1]) / np.log(hs[0] / hs[-1])
    assert 3.6 < order < 4.6, (order, errs)


def test_linear_stiff_problem_against_expm_and_dense_output():
    A = _stiff_matrix()
    y0 = np.array([1.0, -0.5, 0.25, 2.0])
    args = _linear_args(A, np.zeros(4), 0.0)
    T = 2.0
    ts, sol, nfev, njev, nrej, status, msg = R.solve(linear, 0.0, T, y0, 1e-8, 1e-10, args=args)
    assert status == 0, msg
    # points between the steps (midpoints and quarter points), past the fast transient
    mid = np.concatenate([ts[:-1] + f * np.diff(ts) for f in (0.25, 0.5, 0.75)])
    mid = np.sort(mid[mid > 1e-4])
    exact = np.column_stack([scipy.linalg.expm(A * t) @ y0 for t in mid])
    scale = np.max(np.abs(exact))
    assert np.max(np.abs(sol(mid) - exact)) < 1e-6 * scale
    assert np.max(np.abs(sol(T) - scipy.linalg.expm(A * T) @ y0)) < 1e-7 * scale
    # L-stability: a step far beyond 1/|lambda_max| = 1e-6 s is taken without blowing up
    assert np.max(np.diff(ts)) > 1e-3
    # the compiled analytic Jacobian gives the same answer with fewer right-hand side calls
    ts2, sol2, nfev2, njev2, *_ = R.solve(linear, 0.0, T, y0, 1e-8, 1e-10, args=args, jac_kernel=linear_jac)
    assert np.max(np.abs(sol2(mid) - exact)) < 1e-6 * scale
    assert nfev2 < nfev and njev2 > 0


def _system(kernel, args, y0, name="test", jac_kernel=None):
    y0 = np.asarray(y0, dtype=float)
    return OdeSystem(name, lambda t, y: kernel(t, y, *args), y0, np.full(len(y0), 1e-9),
                     tuple(f"y{i}" for i in range(len(y0))), ("-",) * len(y0),
                     lambda t, Y: {f"y{i}": Y[i] for i in range(len(y0))}, {f"y{i}": "-" for i in range(len(y0))},
                     kernel=kernel, kernel_args=args, jac_kernel=jac_kernel)


def test_through_simulate_matches_exact_solution():
    A = _stiff_matrix()
    y0 = np.array([1.0, -0.5, 0.25, 2.0])
    res = simulate(_system(linear, _linear_args(A, np.zeros(4), 0.0), y0), 1.0,
                   SolverOptions(method="Rodas4", rtol=1e-8, sample_rate_hz=200, progress=False))
    exact = np.column_stack([scipy.linalg.expm(A * t) @ y0 for t in res.time_s])
    assert np.max(np.abs(res.states - exact)) < 1e-6
    assert res.stats.method == "Rodas4" and res.stats.steps > 0 and res.stats.jacobian_evals > 0


def test_non_finite_right_hand_side_fails_cleanly():
    ts, sol, nfev, njev, nrej, status, msg = R.solve(nan_kernel, 0.0, 1.0, np.ones(2), 1e-6, 1e-9, args=_args(0.3))
    assert status == R.STATUS_NONFINITE and "not finite" in msg
    assert 0.29 < ts[-1] <= 0.3 and np.all(np.isfinite(sol(ts)))
    with pytest.raises(SolverError, match=r"nan: Rodas4 failed at t = 0\.3.*not finite"):
        simulate(_system(nan_kernel, _args(0.3), [1.0, 1.0], name="nan"), 1.0,
                 SolverOptions(method="Rodas4", progress=False))


def test_step_cap_and_bad_options_and_missing_kernel():
    ts, sol, nfev, njev, nrej, status, msg = R.solve(vdp, 0.0, 100.0, np.array([2.0, 0.0]), 1e-8, 1e-8,
                                                     args=_args(1e3), max_steps=10)
    assert status == R.STATUS_MAX_STEPS and "max_steps = 10" in msg and len(ts) == 11
    with pytest.raises(SolverError, match="max_steps"):
        simulate(_system(vdp, _args(1e3), [2.0, 0.0], name="capped"), 100.0,
                 SolverOptions(method="Rodas4", progress=False, backend_options={"max_steps": 10}))
    with pytest.raises(SolverError, match="not understood by Rodas4"):
        simulate(_system(vdp, _args(1e3), [2.0, 0.0]), 1.0,
                 SolverOptions(method="Rodas4", progress=False, backend_options={"order": 5}))
    no_kernel = OdeSystem("plain", lambda t, y: -y, np.ones(1), np.full(1, 1e-9), ("y",), ("-",),
                          lambda t, Y: {"y": Y[0]}, {"y": "-"})
    with pytest.raises(SolverError, match=r"plain: .*Rodas4.*needs the system's compiled.*use --method LSODA"):
        simulate(no_kernel, 1.0, SolverOptions(method="Rodas4", progress=False))


def test_importable_kernels_get_a_cached_entry_point_and_closures_fall_back():
    # the composed form (u, p, po) gets the one shared entry point, with or without a Jacobian kernel
    assert D.runner(vdp, None, _args(1e3))[1] == "shared"
    assert D.runner(linear, linear_jac, _linear_args(np.eye(2), np.zeros(2), 0.0))[1] == "shared"
    # any other form: a generated entry module per importable kernel (compiled on its first call, not here)
    run, kind = D.runner(decay, None, ())
    assert kind == "generated" and run.__module__.startswith("_swashplate_rosenbrock_")  # generated, cache=True

    def not_importable():
        @njit
        def k(t, y):
            return -y

        return k

    k = not_importable()
    run2, kind2 = D.runner(k)
    assert kind2 == "process" and not run2.__module__.startswith("_swashplate_rosenbrock_")
    ts, sol, *_ = R.solve(k, 0.0, 1.0, np.ones(1), 1e-8, 1e-12)
    assert abs(sol(1.0)[0] - math.exp(-1.0)) < 1e-7


def test_pump_agrees_with_lsoda():
    from swashplate.experiments.pump import pump_system_with_jacobian, summarise_pump
    from swashplate.params import default_parameters
    from swashplate.systems.models.pump import SwashInput, pump_model, pump_system

    model = pump_model(default_parameters(), swash=SwashInput.constant(math.radians(18)),
                       speed_rad_s=1500 * math.pi / 30, delivery_pressure_pa=35e6)
    system = pump_system(model)
    assert system.kernel is not None
    ref = simulate(pump_system_with_jacobian(model), 0.1, SolverOptions(progress=False))
    # OdeSystem.jac is a Python callable: Rodas4 ignores it and computes its own Jacobian in compiled code
    res = simulate(pump_system_with_jacobian(model), 0.1, SolverOptions(method="Rodas4", progress=False))
    a, _ = summarise_pump(model, res, settle_revs=1)
    b, _ = summarise_pump(model, ref, settle_revs=1)
    assert abs(a["mean_flow_l_min"] / b["mean_flow_l_min"] - 1) < 0.002
    assert abs(a["flow_ripple_pct"] / b["flow_ripple_pct"] - 1) < 0.02
    assert abs(a["mean_swash_moment_nm"] / b["mean_swash_moment_nm"] - 1) < 0.01
    assert abs(a["mean_delivery_pressure_mpa"] / b["mean_delivery_pressure_mpa"] - 1) < 1e-3


@pytest.mark.parametrize("module", ["rosenbrock", "rosw"])
def test_autonomous_skips_the_time_difference_and_changes_no_number(module):
    """y' = A y (no t): f_t = 0 given instead of differenced (exactly zero) gives the same steps and states to the
    last bit, one right-hand side call fewer per Jacobian; a time-dependent kernel must not take the shortcut."""
    from swashplate.solve import rosw as W

    solve = {"rosenbrock": R.solve, "rosw": W.solve}[module]
    A = _stiff_matrix()
    args = _linear_args(A, np.zeros(4), 0.0)
    y0 = np.array([1.0, -0.5, 0.25, 2.0])
    runs = [solve(linear, 0.0, 1.0, y0, 1e-7, 1e-10, args=args, jac_kernel=linear_jac, autonomous=a)
            for a in (False, True)]
    (ts0, sol0, nfev0, njev0, *_), (ts1, sol1, nfev1, njev1, *_) = runs
    assert np.array_equal(ts0, ts1) and np.array_equal(sol0(ts0), sol1(ts1))
    assert njev0 == njev1 > 0 and nfev0 - nfev1 == njev0
    # forced (depends on t): the difference matters, so "autonomous" would change the answer
    forced = _linear_args(A, np.ones(4), 50.0)
    a, b = (solve(linear, 0.0, 1.0, y0, 1e-7, 1e-10, args=forced, jac_kernel=linear_jac, autonomous=x)[1](1.0)
            for x in (False, True))
    assert not np.array_equal(a, b)
