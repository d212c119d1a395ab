"""Result files in and out: CSV, MATLAB .mat and JSON, always written atomically.

Every writer goes through :func:`atomic_write`: the data is written to a temporary file in the target folder
and renamed into place, so an interrupted run never leaves a half-written result.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np

from .errors import DataError

__all__ = [
    "atomic_write",
    "current_umask",
    "public_mode",
    "make_temp_dir",
    "write_csv",
    "read_csv_columns",
    "write_mat",
    "write_json",
    "read_toml",
]


def current_umask() -> int:
    """The process's umask, read without changing it where Linux allows (``/proc/self/status``)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)  # no /proc: read it by setting it, and put it back at once
    os.umask(mask)
    return mask


def public_mode(directory: bool = False) -> int:
    """The mode a plain ``open``/``mkdir`` would give: 0666 (files) or 0777 (folders) less the umask."""
    return (0o777 if directory else 0o666) & ~current_umask()


def make_temp_dir(parent: str | os.PathLike, prefix: str) -> Path:
    """A fresh temporary folder in ``parent`` (created if needed) with the umask's mode, not mkdtemp's 0700.

    Meant to be filled and renamed into place, so the final folder is readable as any other the user makes.
    """
    parent = Path(parent)
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=prefix, dir=parent))
    os.chmod(tmp, public_mode(directory=True))
    return tmp


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike, mode: str = "w") -> Iterator:
    """Open a temporary file beside ``path``; on success rename it to ``path``, on failure delete it.

    The file gets the mode a plain ``open`` would give under the umask (0644 under umask 022), not
    ``mkstemp``'s private 0600: results are meant to be shared.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, mode) as fh:
            yield fh
        os.chmod(tmp, public_mode())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_csv(path: str | os.PathLike, columns: Mapping[str, np.ndarray]) -> None:
    """Write equal-length 1-D arrays as CSV columns with a header row (full float precision)."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    with atomic_write(path, "w") as fh:
        fh.write(",".join(names) + "\n")
        np.savetxt(fh, data, delimiter=",", fmt="%.10g")


def read_csv_columns(path: str | os.PathLike, required: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Read a CSV with a header row and return the ``required`` columns as float arrays.

    Raises :class:`DataError` naming the file, column and row for a missing file, a missing column,
    a non-numeric cell or a NaN/inf value. Other columns are ignored.
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: file not found")
    with open(path, encoding="utf-8-sig") as fh:
        header_line = fh.readline()
        if not header_line.strip():
            raise DataError(f"{path}: empty file; expected a header row with columns {', '.join(required)}")
        header = [h.strip() for h in header_line.strip().split(",")]
        try:
            float(header[0])
            raise DataError(
                f"{path}: the first row is numeric; a header row naming the columns "
                f"({', '.join(required)}) is required"
            )
        except ValueError:
            pass
        missing = [c for c in required if c not in header]
        if missing:
            raise DataError(
                f"{path}: missing column(s) {', '.join(missing)}; found {', '.join(header)}; "
                f"the header must name {', '.join(required)}"
            )
        idx = [header.index(c) for c in required]
        rows: list[list[float]] = []
        for lineno, line in enumerate(fh, start=2):
            if not line.strip():
                continue
            cells = line.rstrip("\n").split(",")
            row = []
            for c, j in zip(required, idx, strict=True):
                if j >= len(cells):
                    raise DataError(f"{path}: row {lineno} has no value in column {c}")
                cell = cells[j].strip()
                try:
                    val = float(cell)
                except ValueError:
                    raise DataError(f"{path}: row {lineno}, column {c}: {cell!r} is not a number") from None
                if not math.isfinite(val):
                    raise DataError(f"{path}: row {lineno}, column {c}: value {cell} is not finite")
                row.append(val)
            rows.append(row)
    if not rows:
        raise DataError(f"{path}: no data rows after the header")
    arr = np.array(rows, dtype=float)
    return {c: arr[:, k] for k, c in enumerate(required)}


def write_mat(path: str | os.PathLike, columns: Mapping[str, np.ndarray]) -> None:
    """Write signals to a MATLAB .mat file (v5), one variable per signal, as column vectors."""
    from scipy.io import savemat

    with atomic_write(path, "wb") as fh:
        savemat(fh, {k: np.asarray(v, dtype=float).reshape(-1, 1) for k, v in columns.items()})


def read_toml(path: str | os.PathLike, what: str, hint: str = "") -> dict:
    """Parse a TOML file; a missing file (message + ``hint``), bad TOML or bad encoding is a one-line ConfigError."""
    import tomllib

    from .errors import ConfigError

    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: {what} not found{hint}")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a UTF-8 text file") from None


def _json_default(obj):
    if isinstance(obj, np.floating | np.integer):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def _finite(obj):
    """Replace NaN and infinities by None (JSON null) recursively: 'not defined' (e.g. an infinite gain margin)."""
    if isinstance(obj, float | np.floating):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, Mapping):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [_finite(v) for v in obj.tolist()]
    return obj


def write_json(path: str | os.PathLike, data: Mapping) -> None:
    """Write a mapping as pretty JSON, atomically. numpy values are converted; NaN and inf become null."""
    with atomic_write(path, "w") as fh:
        json.dump(_finite(data), fh, indent=2, default=_json_default, allow_nan=False)
        fh.write("\n")
