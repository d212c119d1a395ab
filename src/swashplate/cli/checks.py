"""Checks the commands make before any simulation: seeds, trace memory, referenced text files.

Each failure is one :class:`~swashplate.errors.ConfigError` line naming the flag or field and the fix.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from ..errors import ConfigError

__all__ = ["MAX_TRACE_BYTES", "TRACE_SIGNALS", "check_seed", "check_trace_memory", "check_utf8", "check_config_files"]

#: Largest trace a command may hold in memory: n_samples x n_signals x 8 bytes (float64), 2 GiB.
MAX_TRACE_BYTES = 2 * 1024**3

#: Signals of a trace, for the memory estimate: an upper bound (the largest system today records 54).
TRACE_SIGNALS = 64

#: Parameter fields that name a CSV file: (section, field, the section's ``kind`` that uses it, or None: always)
FILE_FIELDS = (("load", "table_csv", "table"), ("valve_plate", "table_csv", "table"),
               ("circuit", "speed_table_csv", None))


def check_seed(seed: int, flag: str = "--seed") -> None:
    if seed < 0 or seed >= 2**63:
        raise ConfigError(f"{flag} {seed}: must be a non-negative integer below 2**63 (e.g. 0)")


def check_trace_memory(duration_s: float, sample_rate_hz: float, n_signals: int, flag: str = "--sample-rate-hz"
                       ) -> None:
    """Refuse a trace whose estimate n_samples x n_signals x 8 bytes exceeds :data:`MAX_TRACE_BYTES`."""
    if not (math.isfinite(sample_rate_hz) and sample_rate_hz > 0):
        raise ConfigError(f"{flag} {sample_rate_hz}: must be a positive number of samples per second (e.g. 10000)")
    if not math.isfinite(duration_s):
        return  # the duration's own check names it
    n = duration_s * sample_rate_hz + 1
    need = n * n_signals * 8
    if need > MAX_TRACE_BYTES:
        most = MAX_TRACE_BYTES / (n_signals * 8 * max(duration_s, 1e-12))
        raise ConfigError(
            f"{flag} {sample_rate_hz:g}: {duration_s:g} s x {sample_rate_hz:g} Hz x {n_signals} signals x 8 bytes "
            f"= {need / 1024**3:.3g} GiB, above the {MAX_TRACE_BYTES / 1024**3:.0f} GiB limit; use at most "
            f"{most:.4g} Hz or a shorter --duration-s")


def check_utf8(path: str | os.PathLike, where: str) -> None:
    """A text file given by the user: exists, is a file and is UTF-8 (decoded in 1 MiB blocks)."""
    import codecs

    p = Path(path)
    if not p.exists():
        raise ConfigError(f"{where} {p}: file not found")
    if not p.is_file():
        raise ConfigError(f"{where} {p}: is not a file; give a CSV file")
    dec = codecs.getincrementaldecoder("utf-8")()
    offset = 0
    try:
        with open(p, "rb") as fh:
            while block := fh.read(1 << 20):
                try:
                    dec.decode(block)
                except UnicodeDecodeError as exc:
                    at = offset + exc.start
                    bad = block[exc.start:exc.start + 1].hex()
                    raise ConfigError(f"{where} {p}: byte 0x{bad} at offset {at} is not UTF-8 text; save the file "
                                      "as UTF-8 (plain CSV)") from None
                offset += len(block)
            dec.decode(b"", final=True)
    except UnicodeDecodeError:
        raise ConfigError(f"{where} {p}: ends inside a UTF-8 character; save the file as UTF-8 (plain CSV)") from None
    except OSError as exc:
        raise ConfigError(f"{where} {p}: cannot be read ({exc.strerror or exc})") from None


def check_config_files(params) -> None:
    """Every CSV the parameter file uses is UTF-8 text (a missing one is reported by its reader)."""
    for section, field, kind in FILE_FIELDS:
        sec = getattr(params, section, None)
        value = getattr(sec, field, "")
        if value and (kind is None or getattr(sec, "kind", None) == kind) and Path(value).is_file():
            check_utf8(value, f"{section}.{field} =")
