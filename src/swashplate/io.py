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

from .errors import ConfigError, DataError

__all__ = [
    "atomic_write",
    "current_umask",
    "public_mode",
    "make_temp_dir",
    "write_csv",
    "read_csv_columns",
    "write_mat",
    "mat_name",
    "unit_from_name",
    "write_json",
    "read_toml",
    "run_record",
    "set_command_line",
    "MAX_TRACE_BYTES",
    "check_trace_memory",
]

#: Largest trace a run may hold in memory: samples x (recorded signals + time) x 8 bytes (float64), 2 GiB.
MAX_TRACE_BYTES = 2 * 1024**3


def check_trace_memory(duration_s: float, sample_rate_hz: float, n_signals: int, flag: str = "--sample-rate-hz"
                       ) -> None:
    """Refuse a trace whose size (duration x rate + 1 samples) x (``n_signals`` + the time vector) x 8 bytes
    exceeds :data:`MAX_TRACE_BYTES`, naming ``flag`` and the largest rate that fits. ``n_signals``: what the run
    records (:func:`swashplate.solve.simulate` passes its system's outputs and states)."""
    if not (math.isfinite(sample_rate_hz) and sample_rate_hz > 0):
        raise ConfigError(f"{flag} {sample_rate_hz}: must be a positive number of samples per second (e.g. 10000)")
    if not math.isfinite(duration_s):
        return  # the duration's own check names it
    per_sample = (n_signals + 1) * 8
    need = (duration_s * sample_rate_hz + 1) * per_sample
    if need > MAX_TRACE_BYTES:
        most = (MAX_TRACE_BYTES / per_sample - 1) / max(duration_s, 1e-12)
        raise ConfigError(
            f"{flag} {sample_rate_hz:g}: {duration_s:g} s x {sample_rate_hz:g} Hz x {n_signals + 1} signals "
            f"(with time) x 8 bytes = {need / 1024**3:.3g} GiB, above the {MAX_TRACE_BYTES / 1024**3:.0f} GiB "
            f"limit; use at most {most:.4g} Hz or a shorter --duration-s")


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


def read_csv_columns(
    path: str | os.PathLike,
    required: tuple[str, ...],
    *,
    max_rows: int | None = None,
    limit_hint: str = "",
    progress: bool | None = None,
) -> dict[str, np.ndarray]:
    """Read a CSV with a header row and return the ``required`` columns as float arrays.

    Raises :class:`DataError` naming the file, column and row for a missing file, a missing column,
    a non-numeric cell, a NaN/inf value or bytes that are not UTF-8. Other columns are ignored.

    The file is streamed line by line: ``max_rows`` stops reading at the first row beyond it with an error that
    states the limit (``limit_hint`` says why it exists and what to do); ``progress`` shows a bar over the file's
    bytes (``None``: for files above 5 MB).
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: file not found")
    size = path.stat().st_size
    show = size > 5_000_000 if progress is None else progress
    with open(path, encoding="utf-8-sig", newline="") as fh:
        lineno = 1
        try:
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
            bar = None
            if show:
                from tqdm.auto import tqdm

                bar = tqdm(total=size, unit="B", unit_scale=True, desc=f"reading {path.name}", leave=False)
            done = len(header_line.encode("utf-8"))
            try:
                for lineno, line in enumerate(fh, start=2):
                    if bar is not None and lineno % 20000 == 0:
                        pos = fh.buffer.tell() if hasattr(fh, "buffer") else done
                        bar.update(max(pos - bar.n, 0))
                    if not line.strip():
                        continue
                    if max_rows is not None and len(rows) >= max_rows:
                        raise DataError(
                            f"{path}: more than {max_rows} data rows (row {lineno}); the limit is {max_rows}"
                            + (f": {limit_hint}" if limit_hint else "")
                        )
                    cells = line.rstrip("\r\n").split(",")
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
            finally:
                if bar is not None:
                    bar.close()
        except UnicodeDecodeError:
            raise DataError(
                f"{path}: not UTF-8 text (after line {lineno}); save the file as UTF-8 (or plain ASCII) CSV"
            ) from None
    if not rows:
        raise DataError(f"{path}: no data rows after the header")
    arr = np.array(rows, dtype=float)
    return {c: arr[:, k] for k, c in enumerate(required)}


#: Variables of a MAT file besides the signals (so no signal may take these names).
MAT_META = ("units", "signal_names", "info")


def mat_name(name: str) -> str:
    """A valid MATLAB identifier (letter first, letters/digits/underscores, at most 63 characters)."""
    import re

    out = re.sub(r"\W", "_", name)
    if not out or not out[0].isalpha():
        out = "s_" + out
    return out[:63]


#: Name suffix -> unit, longest first: the naming convention of every signal and column (unit in the name).
_UNIT_SUFFIXES = (
    ("_n_per_m", "N/m"), ("_n_s_per_m", "N*s/m"), ("_nm_s_per_rad", "N*m*s/rad"), ("_rad_s", "rad/s"),
    ("_deg_s", "deg/s"), ("_m3_s", "m^3/s"), ("_m_s", "m/s"), ("_l_min", "L/min"), ("_mpa", "MPa"),
    ("_pa", "Pa"), ("_nm", "N*m"), ("_deg", "deg"), ("_rad", "rad"), ("_rpm", "rpm"), ("_hz", "Hz"),
    ("_db", "dB"), ("_pct", "%"), ("_m3", "m^3"), ("_m", "m"), ("_n", "N"), ("_a", "A"), ("_v", "V"),
    ("_w", "W"), ("_s", "s"),
)


def unit_from_name(name: str) -> str:
    """The unit a column's name states by its suffix (``swash_angle_deg`` -> ``deg``; ``''`` if none).

    A trailing case tag (``swash_angle_deg_with_friction``) is looked through: the last unit suffix that is
    followed only by lowercase words counts.
    """
    import re

    base = name.split(".")[-1].lower()
    parts = base.split("_")
    for end in range(len(parts), 0, -1):
        stem = "_" + "_".join(parts[:end])
        for suffix, unit in _UNIT_SUFFIXES:
            if stem.endswith(suffix) and re.fullmatch(r"[a-z0-9_]*", base):
                return unit
    return ""


def write_mat(
    path: str | os.PathLike,
    columns: Mapping[str, np.ndarray],
    units: Mapping[str, str] | None = None,
    info: Mapping | None = None,
) -> None:
    """Write signals to a MATLAB .mat file (v5) that ``s = load('trace.mat')`` opens as one struct.

    ``s.time_s`` and one column vector per signal (SI, the same names as the CSV), ``s.units`` a struct of unit
    strings per signal, ``s.signal_names`` a cell array in column order, ``s.info`` a struct saying what made
    the file (package version, config, command line; :func:`run_record`'s scalar fields). ``info`` adds to it.
    """
    from scipy.io import savemat

    names = {n: mat_name(n) for n in columns}
    clash = [n for n in names.values() if n in MAT_META]
    if clash or len(set(names.values())) != len(names):
        raise DataError(f"{path}: signal name {clash[0] if clash else 'collision'} cannot be stored in a MAT file")
    units = {n: unit_from_name(n) for n in columns} | dict(units or {})
    rec = run_record()
    meta = {k: str(v) for k, v in rec.items() if isinstance(v, str | int | float)}
    meta["command_line"] = " ".join(rec["command_line"])
    meta.update({k: (v if isinstance(v, int | float) else str(v)) for k, v in (info or {}).items()})
    mdict: dict = {m: np.asarray(columns[n], dtype=float).reshape(-1, 1) for n, m in names.items()}
    mdict["units"] = {m: units.get(n, "s" if n == "time_s" else "") for n, m in names.items()}
    mdict["signal_names"] = np.array(list(columns), dtype=object).reshape(-1, 1)
    mdict["info"] = meta
    with atomic_write(path, "wb") as fh:
        savemat(fh, mdict, long_field_names=True, do_compression=True)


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


#: The command line of this process as the CLI received it (set by ``swashplate.cli.main``).
_COMMAND_LINE: list[str] | None = None


def set_command_line(argv: list[str] | None) -> None:
    """Record the command line that every :func:`run_record` reports (the CLI calls this once per run)."""
    global _COMMAND_LINE
    _COMMAND_LINE = None if argv is None else ["swashplate", *map(str, argv)]


def _sha256(path: Path) -> str | None:
    import hashlib

    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


def _options_dict(options) -> dict | None:
    if options is None:
        return None
    if isinstance(options, Mapping):
        return dict(options)
    import dataclasses

    out = {}
    for f in dataclasses.fields(options):
        v = getattr(options, f.name)
        if f.name == "backend_options":  # may hold callables (a Jacobian): record only which keys were passed
            v = sorted(v)
        out[f.name] = v
    return out


def run_record(params=None, *, seed: int | None = None, options=None, stats=None, **extra) -> dict:
    """Where a result came from: package version, config (path, sha256, the full resolved parameters), the
    command line, the seed, the solver options and the solver's statistics. Every JSON result carries one
    (:func:`write_json` adds it under ``"run_record"``); pass what the command knows.

    ``params``: a :class:`~swashplate.params.Parameters` (its ``source`` is the config path; ``paper.toml`` is
    the embedded example). ``stats``: a ``SolverStats`` or a mapping, or a list of them (several simulations).
    """
    import datetime
    import platform
    import sys

    from . import __version__

    rec: dict = {
        "package": "swashplate",
        "version": __version__,
        "python": platform.python_version(),
        "created_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "command_line": list(_COMMAND_LINE) if _COMMAND_LINE is not None else list(sys.argv),
    }
    if params is not None:
        source = Path(params.source)
        embedded = not source.is_file()
        if embedded:
            from importlib import resources

            text = resources.files("swashplate.params").joinpath("paper.toml").read_bytes()
            import hashlib

            digest = hashlib.sha256(text).hexdigest()
        rec["config"] = {
            "path": "paper.toml (embedded default)" if embedded else str(source.resolve()),
            "sha256": digest if embedded else _sha256(source),
            "parameters": params.as_dict(),
        }
    rec["seed"] = seed
    rec["solver"] = _options_dict(options)

    def _stats(s):
        return s.as_dict() if hasattr(s, "as_dict") else dict(s)

    if stats is None:
        rec["solver_stats"] = None
    elif isinstance(stats, list | tuple):
        rec["solver_stats"] = [_stats(s) for s in stats]
    elif isinstance(stats, Mapping) and stats and all(hasattr(v, "as_dict") for v in stats.values()):
        rec["solver_stats"] = {k: _stats(v) for k, v in stats.items()}
    else:
        rec["solver_stats"] = _stats(stats)
    rec.update(extra)
    return rec


def write_json(path: str | os.PathLike, data: Mapping, run: Mapping | None = None) -> None:
    """Write a mapping as pretty JSON, atomically. numpy values are converted; NaN and inf become null.

    The file carries a run record under ``"run_record"``: ``run`` if given (see :func:`run_record`), else the
    minimal one (version, command line); a ``"run_record"`` already in ``data`` is kept.
    """
    data = dict(data)
    if "run_record" not in data or run is not None:
        data["run_record"] = dict(run) if run is not None else run_record()
    with atomic_write(path, "w") as fh:
        json.dump(_finite(data), fh, indent=2, default=_json_default, allow_nan=False)
        fh.write("\n")
