"""The solver layer: every backend, convergence, failures as SolverError, exports."""

import math

import numpy as np
import pytest
import scipy.io
from numba import njit

from swashplate.errors import SolverError
from swashplate.io import read_csv_columns
from swashplate.solve import BACKENDS, OdeSystem, SolverOptions, simulate
from swashplate.systems.models.electromechanical import MECHANISM_AUTO_ATOL_SCALE


# compiled kernels in the composed form (t, y, u, p, po) of every model: one shared integrator entry point
@njit(cache=True)
def _oscillator_kernel(t, y, u, p, po):  # compiled form of the oscillator, for backends that need one (Rodas4)
    zeta, wn = p[0], p[1]
    return np.array([y[1], -2 * zeta * wn * y[1] - wn**2 * y[0]])


@njit(cache=True)
def _broken_kernel(t, y, u, p, po):
    return np.array([np.nan]) if t > 0.5 else np.array([1.0])


def _args(*p):
    """``(u, p, po)`` of a composed-form kernel with the parameters ``p``."""
    return np.zeros(1), np.array(p, dtype=float), np.zeros(1, dtype=np.int64)


def _oscillator(zeta=0.05, wn=2 * math.pi * 10):
    def rhs(t, y):
        return np.array([y[1], -2 * zeta * wn * y[1] - wn**2 * y[0]])

    def outputs(t, y):
        return {"x_m": y[0], "v_m_s": y[1]}

    return OdeSystem("oscillator", rhs, np.array([1.0, 0.0]), np.array([1e-9, 1e-9]), ("x", "v"), ("m", "m/s"),
                     outputs, {"x_m": "m", "v_m_s": "m/s"}, kernel=_oscillator_kernel, kernel_args=_args(zeta, wn))


@pytest.mark.parametrize("method", sorted(BACKENDS))
def test_every_backend_solves_a_damped_oscillator(method):
    zeta, wn = 0.05, 2 * math.pi * 10
    res = simulate(_oscillator(zeta, wn), 0.5, SolverOptions(method=method, rtol=1e-8, sample_rate_hz=2000))
    wd = wn * math.sqrt(1 - zeta**2)
    t = res.time_s
    exact = np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))
    assert np.max(np.abs(res["x_m"] - exact)) < 1e-5
    assert res.stats.rhs_calls > 0 and res.stats.steps > 0 and res.stats.method == method


@pytest.mark.parametrize("method", sorted(BACKENDS))
def test_non_finite_right_hand_side_raises_solver_error(method):
    def rhs(t, y):
        return np.array([np.nan]) if t > 0.5 else np.array([1.0])

    sys_ = OdeSystem("broken", rhs, np.array([1.0]), np.array([1e-9]), ("y",), ("-",), lambda t, y: {"y": y[0]},
                     {"y": "-"}, kernel=_broken_kernel, kernel_args=_args())
    with pytest.raises(SolverError, match=r"broken: .*(failed|non-finite)"):
        simulate(sys_, 2.0, SolverOptions(method=method, progress=False))


def test_divergence_guard_raises_solver_error():
    sys_ = OdeSystem("growth", lambda t, y: y, np.array([1.0]), np.array([1e-9]), ("y",), ("-",),
                     lambda t, y: {"y": y[0]}, {"y": "-"}, check=lambda t, y: "too big" if y.max() > 100 else None)
    with pytest.raises(SolverError, match="growth: too big"):
        simulate(sys_, 10.0, SolverOptions(progress=False))


def test_bad_options():
    from swashplate.errors import ConfigError

    with pytest.raises(ConfigError, match="solver.method"):
        SolverOptions(method="Euler")
    with pytest.raises(ConfigError, match="solver.rtol"):
        SolverOptions(rtol=-1)


def test_csv_and_mat_export_round_trip(tmp_path):
    res = simulate(_oscillator(), 0.1, SolverOptions(sample_rate_hz=1000))
    res.to_csv(tmp_path / "t.csv")
    cols = read_csv_columns(tmp_path / "t.csv", ("time_s", "x_m", "v_m_s"))
    np.testing.assert_allclose(cols["x_m"], res["x_m"], rtol=1e-9, atol=1e-12)
    res.to_mat(tmp_path / "t.mat")
    mat = scipy.io.loadmat(tmp_path / "t.mat")
    np.testing.assert_allclose(mat["v_m_s"].ravel(), res["v_m_s"], rtol=1e-15)
    assert not list(tmp_path.glob("*.tmp"))


def test_breakpoints_restart_integration():
    # dy/dt = step input: exact ramp after the breakpoint, a kink the solver must not smear
    def rhs(t, y):
        return np.array([1.0 if t >= 0.3 else 0.0])

    sys_ = OdeSystem("ramp", rhs, np.array([0.0]), np.array([1e-12]), ("y",), ("-",), lambda t, y: {"y": y[0]},
                     {"y": "-"}, breakpoints=(0.3,))
    res = simulate(sys_, 1.0, SolverOptions(progress=False, sample_rate_hz=100))
    np.testing.assert_allclose(res["y"], np.maximum(res.time_s - 0.3, 0), atol=1e-9)


def test_auto_is_the_compiled_ros34pw2_for_a_compiled_model_and_lsoda_without_a_kernel():
    from dataclasses import replace

    assert SolverOptions().method == "auto"
    sys_ = _oscillator()
    assert simulate(sys_, 0.05, SolverOptions(progress=False)).stats.method == "ROS34PW2"
    plain = replace(sys_, kernel=None, kernel_args=())
    assert simulate(plain, 0.05, SolverOptions(progress=False)).stats.method == "LSODA"
    with pytest.raises(Exception, match="allowed auto, BDF, LSODA"):
        SolverOptions(method="lsoda")


def test_default_solver_agrees_with_the_lsoda_and_radau_cross_checks_on_the_mechanism_step():
    """The default (auto: Rodas4 at atol x MECHANISM_AUTO_ATOL_SCALE) against LSODA and Radau at the same rtol, over a 0 -> 18 deg step's first
    60 ms (the current-limited rise, the approach, the settling): the swash angle within 2e-6 rad everywhere and the
    metrics read off it (rise time one 10 kHz sample) as the cross-checks give them."""
    from swashplate.experiments.step import run_step
    from swashplate.params import default_parameters

    p = default_parameters()
    runs = {m: run_step(p, target_deg=18.0, duration_s=0.06, options=SolverOptions(method=m, progress=False))
            for m in ("auto", "LSODA", "Radau")}
    assert runs["auto"].result.stats.method == "Rodas4" and runs["auto"].result.stats.atol_scale == pytest.approx(MECHANISM_AUTO_ATOL_SCALE)
    a = runs["auto"].result["swash_angle_rad"]
    for m in ("LSODA", "Radau"):
        np.testing.assert_allclose(a, runs[m].result["swash_angle_rad"], rtol=0, atol=2e-6)
        assert abs(runs["auto"].metrics["rise_time_s"] - runs[m].metrics["rise_time_s"]) <= 1.01e-4


def test_nonfinite_output_names_the_first_bad_signal_whatever_shares_its_buffer():
    """simulate's output check reads each underlying buffer once: a NaN in a row names that row's signal (the first
    in order), a NaN outside every signal's view of the buffer names none, and signals of their own are checked too."""
    from swashplate.solve.simulate import _nonfinite_output

    base = np.arange(12.0).reshape(3, 4)
    sig = {"a": base[0], "b": base[1], "own": np.ones(4)}
    assert _nonfinite_output(sig) is None
    base[2, 1] = np.nan  # in the buffer, in no signal
    assert _nonfinite_output(sig) is None
    base[1, 3] = np.inf
    assert _nonfinite_output(sig) == "b"
    base[1, 3] = 0.0
    sig["own"][2] = np.nan
    assert _nonfinite_output(sig) == "own"
    sig["scalar_list"] = [1.0, 2.0]
    sig["own"][2] = 0.0
    assert _nonfinite_output(sig) is None
