"""Step-response metrics from python-control's ``step_info`` applied to a simulated trace.

The trace is shifted and normalised so that the step goes from 0 to +|step| (python-control then reports the
overshoot as a percentage of the step size, rise time 10-90 %, settling time to 2 % of the step). The
steady-state error is target - mean(final 5 % of the trace).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["step_metrics"]


def step_metrics(time_s, angle_deg, from_deg: float, target_deg: float, current_a=None, settling_threshold=0.02) -> dict:
    """Rise time, settling time, overshoot (% of step), steady-state error (deg) and peak current."""
    import control

    t = np.asarray(time_s, dtype=float)
    y = np.asarray(angle_deg, dtype=float)
    step = target_deg - from_deg
    if step == 0:
        raise ValueError("step_metrics needs a non-zero step")
    sgn = math.copysign(1.0, step)
    yn = (y - from_deg) * sgn
    tail = y[t >= t[0] + 0.95 * (t[-1] - t[0])]
    if np.max(yn) < 0.9 * abs(step):  # never reached 90 %: no rise or settling time in this trace
        nan = float("nan")
        info = {"RiseTime": nan, "SettlingTime": nan, "Overshoot": 0.0, "PeakTime": nan}
        settled = False
    else:
        info = control.step_info(yn, timepts=t - t[0], final_output=abs(step), SettlingTimeThreshold=settling_threshold)
        settled = bool(np.all(np.abs(y[t >= t[0] + info["SettlingTime"]] - target_deg) <= settling_threshold * abs(step)))
    return {
        "rise_time_s": float(info["RiseTime"]),
        "settling_time_s": float(info["SettlingTime"]),
        "overshoot_pct": float(info["Overshoot"]),
        "steady_state_error_deg": float(target_deg - tail.mean()),
        "peak_time_s": float(info["PeakTime"]),
        "peak_current_a": float(np.max(np.abs(current_a))) if current_a is not None else float("nan"),
        "settled_within_trace": settled,
    }
