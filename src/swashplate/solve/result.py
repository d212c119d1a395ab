"""The result of a simulation: named signals in SI units, their units, and solver statistics."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .. import io

__all__ = ["SolverStats", "SimulationResult"]


@dataclass(frozen=True)
class SolverStats:
    method: str
    rhs_calls: int
    jacobian_evals: int
    steps: int
    segments: int
    wall_time_s: float
    rtol: float
    #: error-test (and non-finite) rejections; None where the backend does not report them (scipy's LSODA,
    #: BDF and Radau do not expose their step failures)
    rejected_steps: int | None = None
    #: the factor on the system's absolute tolerances the run used (``SolverOptions.atol_scale``, times the
    #: system's ``auto_atol_scale`` where ``auto`` chose its method)
    atol_scale: float | None = None

    def as_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass(frozen=True)
class SimulationResult:
    """Sampled solution: ``time_s`` plus one array per named signal (all SI), states included."""

    name: str
    time_s: np.ndarray
    signals: Mapping[str, np.ndarray]
    units: Mapping[str, str]
    states: np.ndarray
    state_names: tuple[str, ...]
    stats: SolverStats
    metadata: Mapping[str, object] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time_s":
            return self.time_s
        return self.signals[name]

    def columns(self, names: list[str] | None = None) -> dict[str, np.ndarray]:
        """time_s first, then the chosen (default: all) signals, in order."""
        names = list(self.signals) if names is None else names
        return {"time_s": self.time_s, **{n: self.signals[n] for n in names}}

    def to_csv(self, path: str | os.PathLike, names: list[str] | None = None) -> None:
        io.write_csv(path, self.columns(names))

    def units_of(self, names: list[str] | None = None) -> dict[str, str]:
        """Unit of each column of :meth:`columns` (``time_s``: s)."""
        return {n: ("s" if n == "time_s" else self.units.get(n, "")) for n in self.columns(names)}

    def to_mat(self, path: str | os.PathLike, names: list[str] | None = None, info: Mapping | None = None) -> None:
        """MAT file that MATLAB loads as one struct: time_s, the signals, ``units``, ``signal_names``, ``info``."""
        io.write_mat(path, self.columns(names), self.units_of(names), {"result": self.name, **(info or {})})

    def to_pandas(self, names: list[str] | None = None):
        """A time-indexed DataFrame (index ``time_s``, one column per signal) with the units in ``.attrs``.

        ``df.attrs["units"]`` maps each column (and ``time_s``) to its unit; ``df.attrs["solver"]`` holds the
        solver statistics and ``df.attrs["name"]`` the system's name.
        """
        import pandas as pd

        cols = self.columns(names)
        index = pd.Index(np.asarray(cols.pop("time_s"), dtype=float), name="time_s")
        df = pd.DataFrame({n: np.asarray(v) for n, v in cols.items()}, index=index)
        df.attrs["units"] = self.units_of(names)
        df.attrs["solver"] = self.stats.as_dict()
        df.attrs["name"] = self.name
        return df
