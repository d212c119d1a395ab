"""Calibration of the assumed values against the paper's reported results, with the project's improved PSO.

The paper leaves the lever, the controller and the valve design open (all ``[A]`` in paper.toml). We fit them,
within plausible bounds, to what it reports:

* the electromechanical 0 -> 18 deg step "reaches the target angle in about 0.06 s" (we read it as the 2 %
  settling time, against the pump's mean moment at 35 MPa);
* the -3 dB cutoffs 5.9 Hz (electromechanical) and 2.65 Hz (valve-controlled), which our model reaches only in a
  large-signal test (the swing +-18 deg about 0 deg): the residual is the gain at the paper's cutoff frequency
  minus -3 dB.

The switching overshoot (31.8 % without compensation) is *not* a calibration target: no plausible stiffness
makes it (see :func:`overshoot_reach`, which evaluates the corners of the plausible box of the mechanical
stiffness and damping values and reports the largest overshoot they give).
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

__all__ = ["CALIBRATED", "TARGETS", "calibrate", "evaluate", "overshoot_reach", "apply"]

#: (name, lower, upper, why the bounds are plausible)
CALIBRATED = (
    ("swash_plate.lever_m", 0.08, 0.12, "pivot-to-nut lever of an 18 deg, ~110 cm3 pump (parameters.md)"),
    ("controller.position_bandwidth_hz", 8.0, 30.0, "a servo position loop 3-10x below its 80 Hz speed loop"),
    ("controller.speed_integral_time_s", 0.005, 0.05, "speed-loop PI zero between 1/2.5 and 1/25 of crossover"),
    ("valve.rated_flow_m3_s", 1.667e-4, 6.667e-4, "10-40 L/min proportional/servo valve for a pump control"),
    ("valve_controller.crossover_hz", 4.0, 20.0, "below the 60 Hz spool with gain margin"),
)
#: the paper's results used as targets
TARGETS = {"em_settling_time_s": 0.06, "em_cutoff_hz": 5.9, "valve_cutoff_hz": 2.65}
SWING_DEG = 18.0


def apply(params, x) -> object:
    """Parameters with the calibrated values ``x`` (order of :data:`CALIBRATED`); the valve cylinder's stroke
    follows the lever so it still covers the plate's travel."""
    changes = {name: float(v) for (name, *_), v in zip(CALIBRATED, x, strict=True)}
    lever = changes["swash_plate.lever_m"]
    travel = lever * math.tan(params.swash_plate.max_angle_rad)
    changes["valve_cylinder.half_stroke_m"] = max(params.valve_cylinder.half_stroke_m, travel + 0.0015)
    return params.replaced(**changes)


@dataclass(frozen=True)
class Evaluation:
    em_settling_time_s: float
    em_gain_db_at_target: float
    valve_gain_db_at_target: float

    def residuals(self) -> np.ndarray:
        return np.array([
            (self.em_settling_time_s - TARGETS["em_settling_time_s"]) / TARGETS["em_settling_time_s"],
            (self.em_gain_db_at_target + 3.0) / 3.0,
            (self.valve_gain_db_at_target + 3.0) / 3.0,
        ])


def evaluate(params, moment_nm: float) -> Evaluation:
    """The three measured quantities for one parameter set (a step and two sine tests)."""
    from ..analysis.frequency import sine_test
    from ..solve import SolverOptions
    from .step import run_step

    q = SolverOptions(progress=False)
    loaded = params.replaced(**{"load.kind": "constant", "load.moment_nm": moment_nm})
    step = run_step(loaded, target_deg=18.0, duration_s=0.2, options=q).metrics
    amp = math.radians(SWING_DEG)
    em = sine_test(params, "electromechanical", 0.0, amp, TARGETS["em_cutoff_hz"], q)
    va = sine_test(params, "valve", 0.0, amp, TARGETS["valve_cutoff_hz"], q)
    settle = step["settling_time_s"] if math.isfinite(step["settling_time_s"]) else 1.0
    return Evaluation(settle, 20 * math.log10(max(em.gain, 1e-9)), 20 * math.log10(max(va.gain, 1e-9)))


def _cost_one(args) -> float:
    params, x, moment = args
    try:
        return float(np.sum(evaluate(apply(params, x), moment).residuals() ** 2))
    except Exception:  # a failed solve or an invalid combination is a bad point, not a crash
        return 1e3


def calibrate(params, *, moment_nm: float, n_particles: int = 8, n_iterations: int = 6, seed: int = 0,
              workers: int = 2, progress=None) -> dict:
    """Improved PSO over :data:`CALIBRATED` within their bounds. Returns the fit, residuals and history."""
    from ..identify import pso

    lower = np.array([c[1] for c in CALIBRATED])
    upper = np.array([c[2] for c in CALIBRATED])
    settings = pso.PsoSettings.from_params(params.pso, "improved", n_particles=n_particles, n_iterations=n_iterations)
    pool = ProcessPoolExecutor(max_workers=workers) if workers > 1 else None
    t0 = time.perf_counter()
    try:
        def cost(swarm: np.ndarray) -> np.ndarray:
            jobs = [(params, x, moment_nm) for x in swarm]
            vals = list(pool.map(_cost_one, jobs)) if pool else [_cost_one(j) for j in jobs]
            if progress:
                progress()
            return np.array(vals)

        res = pso.minimize(cost, lower, upper, settings, seed=seed)
    finally:
        if pool:
            pool.shutdown()
    x0 = np.array([_current(params, name) for name, *_ in CALIBRATED])
    before = evaluate(params, moment_nm)
    after = evaluate(apply(params, res.x), moment_nm)
    return {
        "x": res.x, "x_before": x0, "cost": float(res.fitness), "history": np.asarray(res.history),
        "before": before, "after": after, "evaluations": res.evaluations, "wall_time_s": time.perf_counter() - t0,
        "settings": {"n_particles": n_particles, "n_iterations": n_iterations, "seed": seed, "variant": "improved"},
    }


def _current(params, dotted: str) -> float:
    sec, fld = dotted.split(".")
    return float(getattr(getattr(params, sec), fld))


#: corners of the plausible box of the mechanical stiffness / damping values for the overshoot question
STIFFNESS_BOX = (
    ("double_nut.base_preload_n", 113.0, 1130.0, "1-10 % of the load rating C"),
    ("coupling.torsional_stiffness_nm_per_rad", 1.0e3, 1.0e4, "bellows/disc couplings (parameters.md)"),
    ("ball_screw.axial_damping_n_s_per_m", 200.0, 5000.0, "0.5-12 % modal damping of the axial mode"),
)


def overshoot_reach(params, duration_s: float = 0.15, workers: int = 2) -> dict:
    """Largest switching overshoot (no compensation) over the corners of :data:`STIFFNESS_BOX`."""
    import itertools

    corners = list(itertools.product(*[(lo, hi) for _, lo, hi, _ in STIFFNESS_BOX]))
    jobs = [(params, {n: v for (n, *_), v in zip(STIFFNESS_BOX, c, strict=True)}, duration_s) for c in corners]
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            vals = list(pool.map(_overshoot_one, jobs))
    else:
        vals = [_overshoot_one(j) for j in jobs]
    best = int(np.argmax([v["overshoot_pct"] for v in vals]))
    return {"corners": [{"values": j[1], **v} for j, v in zip(jobs, vals, strict=True)], "max": vals[best],
            "max_at": jobs[best][1], "paper_pct": 31.8}


def _overshoot_one(args) -> dict:
    from ..solve import SolverOptions
    from .switching import run_switching

    params, changes, duration = args
    m = run_switching(params.replaced(**changes), compensation=False, duration_s=duration,
                      options=SolverOptions(progress=False)).metrics
    return {"overshoot_pct": m["overshoot_pct"], "settling_time_s": m["settling_time_s"],
            "excess_variation_deg": m["excess_variation_deg"]}
