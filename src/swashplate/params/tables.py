"""Tables the pump reads from CSV files named in a parameter set: the valve-plate opening areas and a recorded
shaft speed. Files are read here (and in :mod:`swashplate.io`) only; the systems get arrays. The paths come from
:func:`swashplate.params.files.referenced_files` (relative to the parameter file)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import DataError
from ..io import read_csv_columns

__all__ = ["read_valve_plate_table", "read_speed_table"]


def read_valve_plate_table(path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(angle_rad, area_port_a_m2, area_port_b_m2)`` from a CSV with columns angle_deg, area_suction_m2,
    area_delivery_m2 (port A delivers at a positive swash angle)."""
    cols = read_csv_columns(path, ("angle_deg", "area_suction_m2", "area_delivery_m2"))
    ang = np.deg2rad(cols["angle_deg"])
    if np.any(np.diff(ang) <= 0) or ang[0] < 0 or ang[-1] >= 2 * math.pi:
        raise DataError(f"{path}: angle_deg must increase strictly within [0, 360)")
    if np.any(cols["area_suction_m2"] < 0) or np.any(cols["area_delivery_m2"] < 0):
        raise DataError(f"{path}: areas must be >= 0 m^2")
    return (np.ascontiguousarray(ang), np.ascontiguousarray(cols["area_delivery_m2"]),
            np.ascontiguousarray(cols["area_suction_m2"]))


def read_speed_table(path) -> tuple[np.ndarray, np.ndarray]:
    """``(time_s, speed_rad_s)`` from a CSV with columns time_s, speed_rpm."""
    cols = read_csv_columns(path, ("time_s", "speed_rpm"))
    if len(cols["time_s"]) < 2 or np.any(np.diff(cols["time_s"]) <= 0):
        raise DataError(f"{path}: time_s must increase strictly (at least 2 rows)")
    return np.ascontiguousarray(cols["time_s"]), np.ascontiguousarray(cols["speed_rpm"] * math.pi / 30.0)
