"""Checks the commands make before any simulation: seeds, referenced text files (the trace-memory check is made
by :func:`swashplate.solve.simulate` on the signals its system records, before it integrates).

Each failure is one :class:`~swashplate.errors.ConfigError` line naming the flag or field and the fix.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import ConfigError
from ..io import MAX_TRACE_BYTES, check_trace_memory  # the trace-size check: at the run, on its real signals

__all__ = ["MAX_TRACE_BYTES", "check_seed", "check_trace_memory", "check_utf8", "check_config_files"]

#: Parameter fields that name a CSV file: (section, field, the section's ``kind`` that uses it, or None: always)
FILE_FIELDS = (("load", "table_csv", "table"), ("valve_plate", "table_csv", "table"),
               ("circuit", "speed_table_csv", None))


def check_seed(seed: int, flag: str = "--seed") -> None:
    if seed < 0 or seed >= 2**63:
        raise ConfigError(f"{flag} {seed}: must be a non-negative integer below 2**63 (e.g. 0)")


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
