"""Composite force control (Fig. 6): exact inverse, PID anti-windup, the four-mode comparison."""

from __future__ import annotations

import numpy as np
import pytest

from swashplate.control.pid import PID
from swashplate.control.piezo_control import CompositeController, simulate_tracking, voltage_for_reference
from swashplate.experiments.piezo import control_comparison
from swashplate.params import load_parameters
from swashplate.params.piezo import bouc_wen_theta
from swashplate.physics import piezo as pz


@pytest.fixture(scope="module")
def params():
    return load_parameters(None)


@pytest.fixture(scope="module")
def comparison(params):
    return control_comparison(params)


def test_feedforward_exact_when_plant_is_model(comparison):
    m = comparison["metrics"]["nominal"]
    for ref in ("sine", "step"):
        assert m[ref]["ff"]["peak_error_n"] < 1e-6
        assert m[ref]["ff+pid"]["peak_error_n"] < 1e-6
        assert m[ref]["open_loop"]["rms_error_n"] > 5.0  # hysteresis left uncompensated


def test_composite_beats_each_part_under_mismatch(comparison):
    m = comparison["metrics"]["mismatch"]
    for ref in ("sine", "step"):
        ffpid = m[ref]["ff+pid"]["rms_error_n"]
        assert ffpid < 0.3 * m[ref]["ff"]["rms_error_n"]
        assert ffpid < 0.3 * m[ref]["pid"]["rms_error_n"]
        assert ffpid < 0.3 * m[ref]["open_loop"]["rms_error_n"]


def test_voltage_within_stack_range(params):
    pc = params.piezo_control.__class__(**{**params.piezo_control.__dict__, "sine_amplitude_n": 3000.0})
    th = bouc_wen_theta(params.piezo)
    yref = 1000 + 3000 * np.sin(2 * np.pi * 10 * np.arange(2000) / 1e4)
    r = simulate_tracking(yref, 1e-4, th, th, pc, params.piezo, mode="ff+pid")
    assert r["voltage_v"].max() <= 120.0 and r["voltage_v"].min() >= -20.0
    assert r["saturated"].any()


def test_pid_anti_windup():
    """After a long saturated stretch the clamped integrator recovers at once; a naive one would not."""
    pid = PID(kp=0.0, ki=10.0, u_min=-1.0, u_max=1.0)
    for _ in range(1000):
        pid.update(1.0, 0.01)  # demands far beyond the limit
    assert pid.integral <= 1.0 + 0.1 + 1e-12
    u = pid.update(-1.0, 0.01)
    assert u < 1.0  # leaves saturation on the first reversed-error sample


def test_pid_pi_step_response_closed_form():
    """PI on an integrator-free static gain g with one-sample delay: steady state reaches the set point."""
    pid = PID(kp=0.02, ki=300.0)
    y, g = 0.0, 10.0
    for _ in range(2000):
        u = pid.update(100.0 - y, 1e-4)
        y = g * u
    assert y == pytest.approx(100.0, rel=1e-9)


def test_per_step_api_and_sampled_reference(params):
    th = bouc_wen_theta(params.piezo)
    t = np.arange(1000) / 1e4
    yref = 200 + 100 * np.sin(2 * np.pi * 20 * t)
    u_ff = voltage_for_reference(yref, th, -20, 120)
    y, _ = pz.bouc_wen_force(np.concatenate([[0.0], u_ff]), th)
    np.testing.assert_allclose(y[1:], yref, atol=1e-8)
    ctrl = CompositeController(th, kp=0.02, ki=300.0, u_min=-20, u_max=120, mode="ff+pid")
    u = [ctrl.step(r, 0.0 if k == 0 else y[k], 1e-4) for k, r in enumerate(yref)]
    np.testing.assert_allclose(u, u_ff, atol=1e-9)  # the measurement equals the reference: PID stays at zero
