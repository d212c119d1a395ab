"""Solver options that must not change the numbers: the progress display, the Jacobian's route, the stats."""

import math

import numpy as np
import pytest
from numba import njit

from swashplate.errors import SolverError
from swashplate.solve import OdeSystem, SolverOptions, simulate


@njit(cache=True)
def vdp_kernel(t, y, u, p, po):  # the composed form of every model: one shared integrator entry point
    mu = p[0]
    return np.array([y[1], mu * (1.0 - y[0] ** 2) * y[1] - y[0]])


def _vdp(mu=100.0, jac=None):
    args = (np.zeros(1), np.array([mu], dtype=float), np.zeros(1, dtype=np.int64))

    def rhs(t, y):
        return vdp_kernel(t, y, *args)

    return OdeSystem("vdp", rhs, np.array([2.0, 0.0]), np.full(2, 1e-8), ("x", "v"), ("-", "-"),
                     lambda t, Y: {"x": Y[0], "v": Y[1]}, {"x": "-", "v": "-"}, jac=jac,
                     kernel=vdp_kernel, kernel_args=args)


@pytest.mark.parametrize("method", ["LSODA", "Radau", "ROS34PW2"])
def test_progress_display_takes_the_same_steps(method):
    sys_ = _vdp()
    quiet = simulate(sys_, 300.0, SolverOptions(method=method, progress=False, sample_rate_hz=20))
    shown = simulate(sys_, 300.0, SolverOptions(method=method, progress=True, sample_rate_hz=20))
    auto = simulate(sys_, 300.0, SolverOptions(method=method, progress=None, sample_rate_hz=20))
    for r in (shown, auto):
        assert r.stats.steps == quiet.stats.steps and r.stats.rhs_calls == quiet.stats.rhs_calls
        assert r.stats.segments == 1
        np.testing.assert_array_equal(r.states, quiet.states)


def test_mechanism_step_same_steps_with_and_without_progress():
    from swashplate.experiments.step import run_step
    from swashplate.params import default_parameters

    p = default_parameters()
    a = run_step(p, target_deg=18.0, duration_s=0.05, options=SolverOptions(progress=False))
    b = run_step(p, target_deg=18.0, duration_s=0.05, options=SolverOptions(progress=True))
    assert a.result.stats.steps == b.result.stats.steps
    np.testing.assert_array_equal(a.result["swash_angle_rad"], b.result["swash_angle_rad"])


def test_jacobian_comes_from_the_system_not_backend_options():
    mu = 100.0
    calls = []

    def jac(t, y):
        calls.append(t)
        return np.array([[0.0, 1.0], [-2 * mu * y[0] * y[1] - 1.0, mu * (1.0 - y[0] ** 2)]])

    fd = simulate(_vdp(mu), 200.0, SolverOptions(method="Radau", progress=False, sample_rate_hz=20))
    an = simulate(_vdp(mu, jac=jac), 200.0, SolverOptions(method="Radau", progress=False, sample_rate_hz=20))
    assert len(calls) == an.stats.jacobian_evals > 0  # the system's Jacobian was the one used
    np.testing.assert_allclose(an.states, fd.states, atol=1e-3)
    with pytest.raises(SolverError, match=r"jac= is not accepted.*OdeSystem.jac"):
        simulate(_vdp(mu), 1.0, SolverOptions(progress=False, backend_options={"jac": jac}))


@pytest.mark.parametrize("method", ["Rodas4", "ROS34PW2"])
def test_rejected_steps_are_counted(method):
    res = simulate(_vdp(1000.0), 3000.0, SolverOptions(method=method, progress=False, sample_rate_hz=2))
    s = res.stats
    assert s.rejected_steps is not None and s.rejected_steps > 0
    n = 2
    if method == "ROS34PW2":
        # every attempt costs 3 stage calls, an accepted one 1 more, each Jacobian n + 1 (FD in y and t),
        # plus f(t0) and the first-step estimate: the books balance only with the right rejection count
        assert s.rhs_calls == 2 + 3 * (s.steps + s.rejected_steps) + s.steps + (n + 1) * s.jacobian_evals
    else:
        # Rodas4: 5 stage calls per attempt, 1 more when accepted (and a fresh Jacobian every accepted step)
        assert s.rhs_calls == 2 + 5 * (s.steps + s.rejected_steps) + s.steps + (n + 1) * s.jacobian_evals


def test_scipy_backends_do_not_claim_a_rejection_count():
    res = simulate(_vdp(), 10.0, SolverOptions(method="LSODA", progress=False, sample_rate_hz=20))
    assert res.stats.rejected_steps is None and math.isfinite(res.stats.wall_time_s)


def test_auto_resolves_to_the_system_s_own_choice_and_an_explicit_method_wins():
    import dataclasses

    system = _vdp()
    assert SolverOptions().resolved_method(system) == "ROS34PW2"  # the package default for a compiled kernel
    own = dataclasses.replace(system, auto_method="Rodas4")
    assert SolverOptions().resolved_method(own) == "Rodas4"
    assert SolverOptions(method="LSODA").resolved_method(own) == "LSODA"
    plain = dataclasses.replace(system, kernel=None, auto_method="Rodas4")
    assert SolverOptions().resolved_method(plain) == "LSODA"  # no compiled kernel: nothing compiled to run
    res = simulate(own, 0.5, SolverOptions(progress=False, rtol=1e-8))
    ref = simulate(system, 0.5, SolverOptions(progress=False, rtol=1e-8, method="LSODA"))
    assert res.stats.method == "Rodas4"
    assert res["x"][-1] == pytest.approx(ref["x"][-1], rel=1e-5)


def test_the_pump_alone_runs_rodas4_with_the_composed_jacobian(paper_params):
    from swashplate.systems.models.pump import PUMP_AUTO_METHOD, SwashInput, pump_model, pump_system

    model = pump_model(paper_params, swash=SwashInput.constant(math.radians(18)), speed_rad_s=150.0,
                       delivery_pressure_pa=20e6)
    s = pump_system(model)
    assert PUMP_AUTO_METHOD == "Rodas4" and SolverOptions().resolved_method(s) == "Rodas4"
    assert s.jac_kernel is s.metadata["system"].kernels.jacobian
    y = np.asarray(s.y0, dtype=float)
    jk = s.jac_kernel(0.0, y, *s.kernel_args)
    np.testing.assert_allclose(jk, s.metadata["system"].kernels.jacobian_fd(0.0, y, *s.kernel_args),
                               rtol=1e-3, atol=1e-6 * np.abs(jk).max())


def test_rodas4_on_the_mechanism_uses_its_composed_jacobian_and_ros34pw2_does_not(paper_params):
    """Rodas4 needs a fresh Jacobian every step: on a composed model without a jac_kernel it takes the composition's
    chain-rule Jacobian (the blocks' hand-derived ones, one compiled call, no right-hand side: the step model is
    autonomous, so f_t = 0 is not differenced) instead of n + 1 right-hand sides; ROS34PW2, which holds its
    Jacobian, keeps the in-loop differences (n right-hand sides each)."""
    from swashplate.experiments.step import run_step

    n = 12
    runs = {m: run_step(paper_params, target_deg=18.0, duration_s=0.05,
                        options=SolverOptions(progress=False, method=m)).result for m in ("Rodas4", "ROS34PW2")}
    s = runs["Rodas4"].stats
    assert runs["Rodas4"].metadata["system"].n_states == n
    assert s.method == "Rodas4" and s.jacobian_evals == s.steps
    assert runs["Rodas4"].metadata["system"].autonomous
    assert s.rhs_calls == 2 * s.segments + 5 * (s.steps + s.rejected_steps) + s.steps
    w = runs["ROS34PW2"].stats
    # ROS34PW2: 3 stage calls per attempt, 1 more when accepted, n per (held) Jacobian
    assert w.rhs_calls == 2 * w.segments + 3 * (w.steps + w.rejected_steps) + w.steps + n * w.jacobian_evals
    a, b = runs["Rodas4"]["swash_angle_deg"], runs["ROS34PW2"]["swash_angle_deg"]
    assert np.max(np.abs(a - b)) < 1e-3 * np.max(np.abs(b))  # the same step response, two integrators
