"""Switching metrics against closed forms: stop, overshoot beyond the command, ripple vibration."""

import math

import numpy as np
import pytest

from swashplate.experiments.switching import VIBRATION_HIGHPASS_HZ, stop_metrics, vibration_metrics


def test_vibration_metrics_recover_a_ripple_line_under_a_settling_tail():
    fs, a_deg, f_hz = 10_000.0, 3e-3, 450.0
    t = np.arange(0.0, 0.15, 1.0 / fs)
    slow = -18.0 + 0.5 * np.exp(-t / 0.02) * np.cos(2 * math.pi * 30.0 * t)  # the loop settling, below the corner
    angle = slow + a_deg * np.sin(2 * math.pi * f_hz * t)
    nut = 5e-6 * np.sin(2 * math.pi * f_hz * t + 0.3) + 1e-5 * t  # a trend does not count either
    m = vibration_metrics(t, angle, nut)
    assert m["plate_vibration_mdeg"] == pytest.approx(a_deg * 1e3 / math.sqrt(2), rel=0.02)
    assert m["nut_vibration_um"] == pytest.approx(5.0 / math.sqrt(2), rel=0.02)
    assert m["plate_vibration_hz"] == pytest.approx(f_hz, abs=1.0 / m["vibration_window_s"])
    assert VIBRATION_HIGHPASS_HZ < f_hz


def test_stop_metrics_measure_against_the_command(paper_params):
    a = np.array([18.0, 5.0, -17.0, -19.0, -18.2, -18.0])
    m = stop_metrics(paper_params, a, target_deg=-18.0, from_deg=18.0)
    assert m["overshoot_beyond_command_deg"] == pytest.approx(1.0)
    assert m["peak_abs_angle_deg"] == 19.0
    assert m["stop_hit"] == 1.0  # 19 deg > the 18.5 deg stop
    m = stop_metrics(paper_params, np.array([0.0, 10.0, 18.1, 18.0]), target_deg=18.0, from_deg=0.0)
    assert m["overshoot_beyond_command_deg"] == pytest.approx(0.1) and m["stop_hit"] == 0.0
    off = paper_params.replaced(**{"swash_plate.end_stops": False})
    assert stop_metrics(off, a, target_deg=-18.0, from_deg=18.0)["stop_hit"] == 0.0
