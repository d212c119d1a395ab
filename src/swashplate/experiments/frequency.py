"""Frequency-response experiment of both mechanisms (paper Fig. 10): plain functions returning data.

For each mechanism: (a) the model linearised at rest at ``offset_deg`` (closed-loop Bode, -3 dB cutoff, loop
margins), and (b) sine tests on the nonlinear model at each amplitude over the frequency grid (all points of all
mechanisms and amplitudes in one pool of ``workers`` processes), with the cutoff, equivalent-linear margins and
the slew-limit estimate at that amplitude. Each sine test stops at the periodic steady state and the pool takes
the longest tests first (:mod:`swashplate.analysis.sine`). See :mod:`swashplate.analysis.frequency` for the methods.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..analysis import frequency as fq
from ..errors import ConfigError
from ..solve import SolverOptions

__all__ = ["MechanismBode", "BodeRun", "run_bode", "default_grid", "bode_columns", "bode_metrics"]


def default_grid(f_min_hz: float = 0.5, f_max_hz: float = 60.0, points: int = 14) -> np.ndarray:
    """Log-spaced frequency grid (Hz)."""
    if not (0 < f_min_hz < f_max_hz <= 1000):
        raise ConfigError(f"--f-min-hz {f_min_hz} / --f-max-hz {f_max_hz}: need 0 < f_min < f_max <= 1000 Hz")
    if not (2 <= points <= 200):
        raise ConfigError(f"--points {points}: must be in [2, 200]")
    return np.logspace(math.log10(f_min_hz), math.log10(f_max_hz), points)


@dataclass(frozen=True)
class MechanismBode:
    mechanism: str
    offset_rad: float
    linear: fq.LinearLoop
    linear_on_grid: dict  # closed_loop_response on the sine-test grid
    linear_dense: dict  # closed_loop_response on a dense grid (for plotting and the cutoff)
    linear_cutoff_hz: float | None
    linear_margins: dict
    sweeps: dict  # amplitude_deg -> SineSweep
    sweep_margins: dict  # amplitude_deg -> margins_from_closed_loop
    rate_limit: dict  # amplitude_deg -> rate_limit_cutoff_hz


@dataclass(frozen=True)
class BodeRun:
    offset_deg: float
    amplitudes_deg: tuple[float, ...]
    frequency_hz: np.ndarray
    mechanisms: dict  # name -> MechanismBode


def run_bode(
    params,
    *,
    mechanisms: Sequence[str] = fq.MECHANISMS,
    amplitudes_deg: Sequence[float] = (0.25, 1.0, 9.0),
    offset_deg: float = 9.0,
    freqs_hz: Sequence[float] | None = None,
    options: SolverOptions | None = None,
    workers: int = 2,
    progress: bool = True,
) -> BodeRun:
    """Linearised and measured frequency response of each mechanism about ``offset_deg``."""
    gmax = math.degrees(params.swash_plate.max_angle_rad)
    amps = tuple(float(a) for a in amplitudes_deg)
    if not amps:
        raise ConfigError("--amplitude-deg: give at least one amplitude")
    for a in amps:
        if not (a > 0 and abs(offset_deg) + a <= gmax + 1e-9):
            raise ConfigError(
                f"--amplitude-deg {a:g} about --offset-deg {offset_deg:g}: the swing must stay within +-{gmax:.4g} deg "
                "(swash_plate.max_angle_rad) and the amplitude be positive"
            )
    for m in mechanisms:
        fq._check_mechanism(m)
    freqs = np.sort(np.asarray(default_grid() if freqs_hz is None else freqs_hz, float))
    off = math.radians(offset_deg)
    jobs, keys = [], []
    for m in mechanisms:
        for a in amps:
            for f in freqs:
                jobs.append((params, m, off, math.radians(a), float(f), options))
                keys.append((m, a))
    points = fq.run_parallel(fq._sine_worker, jobs, workers=workers, progress=progress, desc="sine tests",
                             cost=fq.sine_cost)
    dense = np.logspace(math.log10(freqs[0]) - 0.3, math.log10(freqs[-1]) + 0.2, 400)
    out = {}
    for m in mechanisms:
        lin = fq.linear_loop(params, m, off)
        lin_dense = fq.closed_loop_response(lin, dense)
        sweeps, smargins, rates = {}, {}, {}
        rate = fq.plate_rate_limit(params, m, off)
        for a in amps:
            pts = [p for p, k in zip(points, keys, strict=True) if k == (m, a)]
            sw = fq._sweep_from_points(m, off, math.radians(a), pts)
            sweeps[a] = sw
            smargins[a] = fq.margins_from_closed_loop(sw.frequency_hz, sw.complex)
            rates[a] = fq.rate_limit_cutoff_hz(rate, math.radians(a))
        out[m] = MechanismBode(
            mechanism=m,
            offset_rad=off,
            linear=lin,
            linear_on_grid=fq.closed_loop_response(lin, freqs),
            linear_dense=lin_dense,
            linear_cutoff_hz=fq.cutoff_frequency(dense, lin_dense["gain_db"]),
            linear_margins=fq.loop_margins(lin),
            sweeps=sweeps,
            sweep_margins=smargins,
            rate_limit=rates,
        )
    return BodeRun(offset_deg, amps, freqs, out)


def _amp_key(a: float) -> str:
    return f"{a:g}deg"


def bode_columns(run: BodeRun) -> dict[str, np.ndarray]:
    """bode.csv columns: frequency_hz, then per mechanism and method gain_db and phase_deg (measured: per amplitude)."""
    cols = {"frequency_hz": run.frequency_hz}
    for m, mb in run.mechanisms.items():
        cols[f"{m}_linear_gain_db"] = mb.linear_on_grid["gain_db"]
        cols[f"{m}_linear_phase_deg"] = mb.linear_on_grid["phase_deg"]
        for a, sw in mb.sweeps.items():
            cols[f"{m}_sine_{_amp_key(a)}_gain_db"] = sw.gain_db
            cols[f"{m}_sine_{_amp_key(a)}_phase_deg"] = sw.phase_deg
    return cols


def bode_metrics(run: BodeRun) -> dict:
    """metrics.json: cutoff_hz, phase_margin_deg, gain_margin_db per mechanism / method / amplitude."""
    res: dict = {"offset_deg": run.offset_deg, "amplitudes_deg": list(run.amplitudes_deg), "mechanisms": {}}
    for m, mb in run.mechanisms.items():
        lm = mb.linear_margins
        entry = {
            "linear": {
                "cutoff_hz": mb.linear_cutoff_hz,
                "phase_margin_deg": lm["phase_margin_deg"],
                "gain_margin_db": lm["gain_margin_db"],
                "crossover_hz": lm["crossover_hz"],
                "phase_crossover_hz": lm["phase_crossover_hz"],
                "loop_broken_at": mb.linear.broken_at,
                "operating_angle_deg": math.degrees(mb.offset_rad),
            },
            "sine": {},
        }
        for a, sw in mb.sweeps.items():
            sm = mb.sweep_margins[a]
            rl = mb.rate_limit[a]
            entry["sine"][_amp_key(a)] = {
                "amplitude_deg": a,
                "cutoff_hz": sw.cutoff_hz,
                "phase_margin_deg": sm["phase_margin_deg"],
                "gain_margin_db": sm["gain_margin_db"],
                "crossover_hz": sm["crossover_hz"],
                "rate_limit_deg_s": math.degrees(rl["rate_limit_rad_s"]),
                "slew_onset_hz": rl["onset_hz"],
                "slew_limited_cutoff_hz": rl["cutoff_hz"],
                "max_distortion": float(max(p.distortion for p in sw.points)),
            }
        res["mechanisms"][m] = entry
    return res
