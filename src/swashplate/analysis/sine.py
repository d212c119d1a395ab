"""Sine tests on the nonlinear model (paper Fig. 10 (b)): one point per frequency, points in parallel processes.

Method of one point (:func:`sine_test`): the mechanism, from rest at the offset, follows
``offset + A sin(2 pi f t)``; the fundamental of the swash angle is fitted by least squares over whole periods
(offset + a sin + b cos) -> gain sqrt(a^2 + b^2)/A and phase atan2(b, a). The transient is discarded by a
periodic steady-state detector (the run stops when successive single-period fits agree; shooting-free version of
the classical "run until periodic" test, cf. Aprille & Trick, Proc. IEEE 60 (1972) 108, for the idea of
detecting the periodic regime) or by a fixed settling length. :func:`run_parallel` runs the points in
worker processes, longest first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..solve import SolverOptions, simulate
from ..systems.signals import Signal

__all__ = ["SinePoint", "fit_fundamental", "sine_test", "run_parallel", "sine_cost", "STEADY_TOL_DB", "STEADY_TOL_DEG"]

#: Integrator of a sine test given no solver options: the compiled Rosenbrock-W backend, several times faster than
#: LSODA per point on both mechanisms, its answer within 0.001 dB / 0.01 deg of LSODA's (at 0.5, 5 and 40 Hz,
#: 1 and 18 deg) — far inside the sine test's own 0.2 dB / 2 deg. Explicit options are used as given.
SINE_TEST_METHOD = "ROS34PW2"
#: Shortest transient discarded before fitting by the fixed-length test (s): several times the slowest
#: closed-loop time constant.
SETTLE_MIN_S = 0.4


def _check_mechanism(mechanism: str) -> None:
    from .frequency import _check_mechanism as check

    check(mechanism)


def fit_fundamental(time_s, y, frequency_hz: float) -> tuple[float, float, float, float]:
    """Least-squares fit y ~ c + a sin(w t) + b cos(w t): (amplitude, phase_rad, offset, residual RMS)."""
    t = np.asarray(time_s, float)
    w = 2 * np.pi * frequency_hz
    m = np.column_stack([np.ones_like(t), np.sin(w * t), np.cos(w * t)])
    coef, *_ = np.linalg.lstsq(m, np.asarray(y, float), rcond=None)
    res = np.asarray(y, float) - m @ coef
    return float(math.hypot(coef[1], coef[2])), float(math.atan2(coef[2], coef[1])), float(coef[0]), float(
        np.sqrt(np.mean(res**2))
    )


@dataclass(frozen=True)
class SinePoint:
    frequency_hz: float
    gain: float  # |fundamental of angle| / command amplitude
    phase_deg: float  # in (-180, 180]
    distortion: float  # residual RMS after the fit / fundamental amplitude
    duration_s: float
    wall_time_s: float


def _build(params, mechanism: str, command: Signal, initial_angle_rad: float):
    from ..systems.models.electromechanical import MechanismInputs, build_electromechanical, load_moment_signal

    load = load_moment_signal(params)
    if mechanism == "electromechanical":
        inputs = MechanismInputs(command, load, Signal.constant(params.piezo_preload.force_n))
        return build_electromechanical(params, inputs, initial_angle_rad=initial_angle_rad)
    from ..params import check_valve_baseline
    from ..systems.models.valve_controlled import ValveInputs, build_valve_controlled

    check_valve_baseline(params)
    return build_valve_controlled(params, ValveInputs(command, load), initial_angle_rad=initial_angle_rad)


def sine_test(
    params,
    mechanism: str,
    offset_rad: float,
    amplitude_rad: float,
    frequency_hz: float,
    options: SolverOptions | None = None,
    *,
    measure_periods: int | None = None,
    steady_state: bool = True,
) -> SinePoint:
    """One point of (b): gain and phase of the fundamental of the swash angle for a sine command.

    ``steady_state=True`` (default): a periodic steady-state detector. The run advances in chunks of whole
    periods (the solver continues from the last state); the fundamental is fitted over each period, and the run
    stops once the gain and phase of :data:`STEADY_PERIODS` successive periods differ by less than
    :data:`STEADY_TOL_DB` and :data:`STEADY_TOL_DEG` (or after :data:`STEADY_MAX_S` of simulated time); the
    answer is the fit over the last two periods. A transient that decays by a factor ``ρ`` per period leaves an
    error of about ``ρ / (1 - ρ)`` times the last difference: the tolerances are a tenth of the 0.2 dB / 2 deg
    the answer may differ from the fixed-length test by. ``steady_state=False``: the fixed-length test —
    ``max(3, SETTLE_MIN_S f)`` settling periods, then the fit over ``measure_periods`` (3 below 10 Hz, else 6).
    ``options=None``: the compiled :data:`SINE_TEST_METHOD` (LSODA for a system without a compiled kernel).
    """
    import dataclasses
    import time

    _check_mechanism(mechanism)
    period = 1.0 / frequency_hz
    rate = max(2000.0, 200.0 * frequency_hz)
    system = _build(params, mechanism, Signal.sine(offset_rad, amplitude_rad, frequency_hz), offset_rad)
    if options is None:
        options = SolverOptions(progress=False, method=SINE_TEST_METHOD if system.kernel is not None else "LSODA")
    opts = dataclasses.replace(options, sample_rate_hz=rate, progress=False)
    wall = time.perf_counter()
    if not steady_state:
        n_settle = max(3, math.ceil(SETTLE_MIN_S / period))
        n_meas = measure_periods or (3 if frequency_hz < 10 else 6)
        duration = (n_settle + n_meas) * period
        res = simulate(system, duration, opts)
        mask = res.time_s >= n_settle * period - 1e-12
        t_fit, y_fit = res.time_s[mask], res["swash_angle_rad"][mask]
    else:
        t_fit, y_fit, duration = _run_to_steady_state(system, opts, frequency_hz)
    wall = time.perf_counter() - wall
    amp, ph, _off, rms = fit_fundamental(t_fit, y_fit, frequency_hz)
    return SinePoint(frequency_hz, amp / amplitude_rad, math.degrees(ph), rms / max(amp, 1e-300), duration, wall)


#: Periodic steady-state detector of :func:`sine_test`: successive single-period fits within these tolerances ...
STEADY_TOL_DB = 0.02
STEADY_TOL_DEG = 0.2
#: ... for this many successive pairs of periods (so at least STEADY_PERIODS + 1 periods are simulated)
STEADY_PERIODS = 2
#: Simulated time per solver call while waiting for the steady state (whole periods, at least one).
STEADY_CHUNK_S = 0.05
#: Longest sine test (s of simulated time); a run that has not settled by then is fitted as it is.
STEADY_MAX_S = 3.0


def _run_to_steady_state(system, opts, frequency_hz: float):
    """Simulate whole periods until the fundamental settles (see :func:`sine_test`): (t, angle, duration)."""
    import dataclasses

    period = 1.0 / frequency_hz
    per_chunk = max(1, round(STEADY_CHUNK_S / period))
    max_periods = max(STEADY_PERIODS + 1, math.ceil(STEADY_MAX_S / period))
    ts, ys, fits = [], [], []
    k = 0  # periods simulated
    sysk = system
    while k < max_periods:
        n = min(per_chunk, max_periods - k)
        res = simulate(sysk, n * period, opts, t_start_s=k * period)
        t, y = res.time_s, res["swash_angle_rad"]
        sysk = dataclasses.replace(system, y0=res.states[:, -1].copy())
        for j in range(n):
            m = (t >= (k + j) * period - 1e-12) & (t <= (k + j + 1) * period + 1e-12)
            amp, ph, _o, _r = fit_fundamental(t[m], y[m], frequency_hz)
            fits.append((20 * math.log10(max(amp, 1e-300)), math.degrees(ph)))
        ts.append(t if k == 0 else t[1:])
        ys.append(y if k == 0 else y[1:])
        k += n
        if _settled(fits):
            break
    t, y = np.concatenate(ts), np.concatenate(ys)
    m = t >= (k - 2) * period - 1e-12
    return t[m], y[m], k * period


def _settled(fits) -> bool:
    last = fits[-(STEADY_PERIODS + 1):]
    if len(last) < STEADY_PERIODS + 1:
        return False
    for (g0, p0), (g1, p1) in zip(last[:-1], last[1:], strict=True):
        dp = (p1 - p0 + 180.0) % 360.0 - 180.0
        if abs(g1 - g0) > STEADY_TOL_DB or abs(dp) > STEADY_TOL_DEG:
            return False
    return True


def _sine_worker(args):
    params, mechanism, offset_rad, amplitude_rad, f, options = args[:6]
    steady = args[6] if len(args) > 6 else True
    return sine_test(params, mechanism, offset_rad, amplitude_rad, f, options, steady_state=steady)


def sine_cost(job) -> float:
    """Expected simulated seconds of a :func:`_sine_worker` job: a few periods, or the closed-loop transient."""
    return max((STEADY_PERIODS + 1) / float(job[4]), 0.2)


def run_parallel(fn, jobs: list, *, workers: int = 2, progress: bool = True, desc: str = "", cost=None) -> list:
    """``[fn(j) for j in jobs]``, in ``workers`` processes when there is more than one job (order kept).

    ``cost(job)``: an estimate of each job's run time; the dearest are submitted first (longest processing time
    first, Graham 1969), so that the pool does not wait for one long job at the end.
    """
    from tqdm import tqdm

    results = [None] * len(jobs)
    bar = tqdm(total=len(jobs), desc=desc, disable=not progress, leave=False, unit="pt")
    try:
        if workers <= 1 or len(jobs) <= 1:
            for k, j in enumerate(jobs):
                results[k] = fn(j)
                bar.update(1)
        else:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor, as_completed

            # fork (Linux): workers inherit the compiled kernels, so they start at once; elsewhere spawn, and
            # the numba cache makes the re-import fast
            ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
            with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=ctx) as ex:
                order = sorted(range(len(jobs)), key=lambda k: -cost(jobs[k])) if cost else range(len(jobs))
                futs = {ex.submit(fn, jobs[k]): k for k in order}
                for fut in as_completed(futs):
                    results[futs[fut]] = fut.result()
                    bar.update(1)
    finally:
        bar.close()
    return results


