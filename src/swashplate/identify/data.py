"""Measured piezo data in: a CSV with a header and columns ``time_s, voltage_v, force_n`` (others ignored).

Every problem is one :class:`~swashplate.errors.DataError` line naming the file, the row (file line number,
header = line 1) and the fix: missing column, non-numeric cell, NaN/inf (via
:func:`swashplate.io.read_csv_columns`), fewer than :data:`MIN_SAMPLES` samples, time not strictly increasing,
uneven time steps (tolerance :data:`DT_TOLERANCE` of the median step), a voltage that never moves, a value
beyond :data:`MAX_ABS_VALUE` (the fit would overflow), more than :data:`MAX_SAMPLES` rows (the file is streamed
with a progress bar and reading stops at the limit).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DataError
from ..io import read_csv_columns

__all__ = ["Measurement", "read_measurement", "validate_measurement", "COLUMNS", "MIN_SAMPLES", "MAX_SAMPLES",
           "DT_TOLERANCE", "MAX_ABS_VALUE"]

COLUMNS = ("time_s", "voltage_v", "force_n")
#: at least this many samples (a loop needs a few hundred to identify six parameters)
MIN_SAMPLES = 200
#: at most this many samples: each PSO iteration simulates the whole record once per particle, so the cost grows
#: with the record's length and the default 300 iterations at this limit take minutes; beyond it, decimate the
#: record (a 1 Hz loop needs no more than a few thousand samples)
MAX_SAMPLES = 100_000
#: allowed deviation of any time step from the median step, as a fraction of the median step
DT_TOLERANCE = 0.01
#: largest magnitude of any value (s, V, N): beyond it the fit's sums of squares and products lose all precision
#: or overflow; no piezo record comes near it
MAX_ABS_VALUE = 1e9
#: smallest peak-to-peak voltage that counts as moving, V
MIN_VOLTAGE_SPAN_V = 1e-6


@dataclass(frozen=True)
class Measurement:
    time_s: np.ndarray
    voltage_v: np.ndarray
    force_n: np.ndarray
    source: str = "<memory>"

    @property
    def sample_rate_hz(self) -> float:
        return 1.0 / float(np.median(np.diff(self.time_s)))


def validate_measurement(time_s, voltage_v, force_n, source: str = "<memory>", first_row: int = 2) -> Measurement:
    """Check a record and return it as a :class:`Measurement` (raises :class:`DataError`)."""
    t = np.asarray(time_s, dtype=float)
    v = np.asarray(voltage_v, dtype=float)
    f = np.asarray(force_n, dtype=float)
    if not (t.size == v.size == f.size):
        raise DataError(f"{source}: columns have different lengths ({t.size}, {v.size}, {f.size})")
    for name, arr in zip(COLUMNS, (t, v, f), strict=True):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise DataError(f"{source}: row {bad[0] + first_row}, column {name}: value is not finite (NaN/inf); remove or fill it")
    for name, arr in zip(COLUMNS, (t, v, f), strict=True):
        big = np.flatnonzero(np.abs(arr) > MAX_ABS_VALUE)
        if big.size:
            raise DataError(f"{source}: row {big[0] + first_row}, column {name}: {arr[big[0]]:g} is beyond "
                            f"+-{MAX_ABS_VALUE:g} (s, V, N), where the fit's sums of squares overflow; a unit slip?")
    if t.size < MIN_SAMPLES:
        raise DataError(
            f"{source}: only {t.size} samples; at least {MIN_SAMPLES} are needed (record one full loop or more)"
        )
    dt = np.diff(t)
    nonpos = np.flatnonzero(dt <= 0)
    if nonpos.size:
        i = nonpos[0] + 1
        raise DataError(
            f"{source}: row {i + first_row}, column time_s: {t[i]:g} does not increase from the previous row "
            f"({t[i - 1]:g}); time must be strictly increasing (sort the file or remove duplicates)"
        )
    med = float(np.median(dt))
    uneven = np.flatnonzero(np.abs(dt - med) > DT_TOLERANCE * med)
    if uneven.size:
        i = uneven[0] + 1
        raise DataError(
            f"{source}: row {i + first_row}, column time_s: step {dt[i - 1]:g} s differs from the median step "
            f"{med:g} s by more than {DT_TOLERANCE:.0%}; resample to a uniform rate (missing or repeated samples?)"
        )
    if np.ptp(v) < MIN_VOLTAGE_SPAN_V:
        raise DataError(
            f"{source}: column voltage_v never moves (constant {v[0]:g} V from row {first_row}); "
            "identification needs a varying drive voltage"
        )
    return Measurement(t, v, f, source)


def read_measurement(path: str | os.PathLike) -> Measurement:
    """Read and validate a measured record (see the module docstring)."""
    path = Path(path)
    hint = ("identification simulates the whole record once per PSO evaluation; decimate it (e.g. keep every "
            "10th row, still >= 20 samples per loop) or keep whole loops only")
    cols = read_csv_columns(path, COLUMNS, max_rows=MAX_SAMPLES, limit_hint=hint)
    return validate_measurement(cols["time_s"], cols["voltage_v"], cols["force_n"], source=str(path))
