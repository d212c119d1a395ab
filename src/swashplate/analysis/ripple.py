"""Ripple and spectra of periodic pump signals, over whole shaft revolutions after the start-up transient.

* :func:`revolution_window` selects the samples of whole revolutions (by the shaft angle) after a settling
  count, so a periodic signal is cut at the same phase at both ends.
* :func:`ripple` gives mean, peak-to-peak and peak-to-peak over |mean|.
* :func:`spectrum` gives the single-sided amplitude spectrum (numpy FFT; rectangular window by default, which is
  leakage-free for a signal periodic in the window; any :func:`scipy.signal.get_window` name otherwise).
* :func:`fundamental` picks the strongest non-DC line: the ripple's dominant frequency.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import DataError

__all__ = ["RippleStats", "revolution_window", "ripple", "spectrum", "fundamental"]


@dataclass(frozen=True)
class RippleStats:
    mean: float
    peak_to_peak: float
    ratio: float  # peak-to-peak / |mean| (nan for a zero mean)
    minimum: float
    maximum: float


def revolution_window(shaft_angle_rad: np.ndarray, settle_revs: float, max_revs: int | None = None) -> np.ndarray:
    """Boolean mask of the samples within whole revolutions after ``settle_revs`` revolutions.

    Revolutions are counted from the first sample's angle; the window starts at the first whole revolution
    at or after ``settle_revs`` and ends at the last complete one. Raises :class:`DataError` if none is left.
    """
    phi = np.asarray(shaft_angle_rad, dtype=float)
    revs = (phi - phi[0]) / (2 * math.pi)
    start = math.ceil(settle_revs - 1e-9)
    end = math.floor(revs[-1] + 1e-9)
    if max_revs is not None:
        end = min(end, start + max_revs)
    if end - start < 1:
        raise DataError(
            f"only {revs[-1]:.3g} revolutions simulated: need at least {start + 1} (settling {start}) "
            "for whole-revolution ripple; increase the duration"
        )
    return (revs >= start - 1e-9) & (revs < end - 1e-9)


def ripple(x: np.ndarray, mask: np.ndarray | None = None) -> RippleStats:
    """Mean, peak-to-peak and peak-to-peak/|mean| of ``x`` (over ``mask``)."""
    x = np.asarray(x, dtype=float)
    if mask is not None:
        x = x[mask]
    mean = float(np.mean(x))
    lo, hi = float(np.min(x)), float(np.max(x))
    pp = hi - lo
    ratio = pp / abs(mean) if abs(mean) > 1e-12 * max(abs(lo), abs(hi), 1e-300) else math.nan
    return RippleStats(mean=mean, peak_to_peak=pp, ratio=ratio, minimum=lo, maximum=hi)


def spectrum(t: np.ndarray, x: np.ndarray, window: str = "boxcar", detrend: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum ``(f_hz, amplitude)`` of uniformly sampled ``x(t)``.

    The amplitude of a sinusoid ``a cos(2π f t)`` at a bin frequency is ``a`` (window-gain corrected).
    The mean is removed first when ``detrend``.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.size < 4:
        raise DataError("spectrum: need at least 4 samples")
    dt = np.diff(t)
    if np.max(np.abs(dt - dt.mean())) > 1e-6 * dt.mean():
        raise DataError("spectrum: samples must be uniformly spaced in time")
    if detrend:
        x = x - x.mean()
    n = x.size
    if window == "boxcar":
        w = np.ones(n)
    else:
        from scipy.signal import get_window

        w = get_window(window, n)
    X = np.fft.rfft(x * w)
    amp = np.abs(X) / w.sum()
    amp[1:] *= 2.0
    if n % 2 == 0:
        amp[-1] /= 2.0
    f = np.fft.rfftfreq(n, dt.mean())
    return f, amp


def fundamental(f_hz: np.ndarray, amplitude: np.ndarray, f_min_hz: float = 0.0) -> float:
    """Frequency of the strongest spectral line above ``f_min_hz`` (DC excluded)."""
    sel = (f_hz > max(f_min_hz, 0.0)) & (f_hz > 0)
    if not np.any(sel):
        raise DataError("fundamental: no spectral line above f_min_hz")
    k = int(np.argmax(np.where(sel, amplitude, -1.0)))
    return float(f_hz[k])
