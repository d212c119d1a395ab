"""The CSV files a parameter file refers to: open and check each one before any simulation.

:func:`check_referenced_files` reads every file a parameter set names that its settings use (the load's moment
table, the valve plate's area table, the shaft-speed table), with the columns and the ordering the models
need, and raises :class:`~swashplate.errors.DataError` naming the field, the file and the fix. ``params
--config`` calls it, so "valid" means every referenced file is usable too.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import DataError

__all__ = ["REFERENCED_FILES", "referenced_files", "check_referenced_files"]

#: field -> (the columns it needs, the column that must increase strictly, when it is used).
REFERENCED_FILES: dict[str, tuple[tuple[str, ...], str, str]] = {
    "load.table_csv": (("time_s", "moment_nm"), "time_s", 'load.kind = "table"'),
    "valve_plate.table_csv": (("angle_deg", "area_suction_m2", "area_delivery_m2"), "angle_deg",
                              'valve_plate.kind = "table"'),
    "circuit.speed_table_csv": (("time_s", "speed_rpm"), "time_s", "speed_table_csv is not empty"),
}


def _resolve(path_str: str, source: str) -> Path:
    """A relative path is relative to the parameter file (as the models resolve it)."""
    p = Path(path_str)
    if not p.is_absolute() and source and Path(source).is_file():
        p = Path(source).parent / p
    return p


def referenced_files(params) -> dict[str, Path]:
    """field -> path of every CSV the parameter set uses (an empty field or an unused table is not listed)."""
    used = {
        "load.table_csv": params.load.kind == "table",
        "valve_plate.table_csv": params.valve_plate.kind == "table",
        "circuit.speed_table_csv": bool(params.circuit.speed_table_csv),
    }
    out = {}
    for key, is_used in used.items():
        section, fld = key.split(".")
        value = getattr(getattr(params, section), fld)
        if is_used and value:
            out[key] = _resolve(value, params.source)
    return out


def check_referenced_files(params) -> dict[str, int]:
    """Open and check every referenced CSV; return field -> number of data rows. Raises DataError."""
    from ..io import read_csv_columns

    rows = {}
    for key, path in referenced_files(params).items():
        columns, increasing, _ = REFERENCED_FILES[key]
        try:
            cols = read_csv_columns(path, columns)
        except DataError as exc:
            raise DataError(f"{key}: {exc}") from None
        x = cols[increasing]
        if x.size < 2 or np.any(np.diff(x) <= 0):
            raise DataError(f"{key}: {path}: {increasing} must increase strictly from row to row (at least 2 rows)")
        if key == "valve_plate.table_csv":
            if x[0] < 0 or x[-1] >= 360:
                raise DataError(f"{key}: {path}: angle_deg must lie within [0, 360)")
            if np.any(cols["area_suction_m2"] < 0) or np.any(cols["area_delivery_m2"] < 0):
                raise DataError(f"{key}: {path}: areas must be >= 0 m^2")
        if key == "circuit.speed_table_csv" and np.any(cols["speed_rpm"] < 0):
            raise DataError(f"{key}: {path}: speed_rpm must be >= 0")
        rows[key] = int(x.size)
    return rows
