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

    def to_mat(self, path: str | os.PathLike, names: list[str] | None = None) -> None:
        io.write_mat(path, self.columns(names))

    def to_pandas(self):  # pragma: no cover - optional dependency
        import pandas as pd

        return pd.DataFrame(self.columns())
