"""Solver options: one frozen dataclass, orthogonal to the system being solved."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import ConfigError
from ._constants import (
    AUTO_FALLBACK,
    AUTO_METHOD,
    DEFAULT_ATOL_SCALE,
    DEFAULT_METHOD,
    DEFAULT_RTOL,
    DEFAULT_SAMPLE_RATE_HZ,
)

__all__ = ["SolverOptions"]


@dataclass(frozen=True)
class SolverOptions:
    """How to integrate.

    method: ``auto`` (default: the system's own choice, Rodas4 for the models with the per-chamber pump, else the
    compiled ROS34PW2 for a system with a compiled kernel, else LSODA) or a backend
    name from :data:`swashplate.solve.backends.BACKENDS` (``LSODA``, ``BDF``, ``Radau``, ``Rodas4``, ``ROS34PW2``).
    rtol: relative tolerance. atol_scale: multiplies each system's per-state absolute tolerance.
    max_step_s: largest step the integrator may take (``inf``: no limit).
    sample_rate_hz: rate at which the dense output is sampled into the result.
    progress: show a progress bar (None: automatically, when the run takes more than a couple of seconds).
    backend_options: passed through to the backend unchanged.
    """

    method: str = DEFAULT_METHOD
    rtol: float = DEFAULT_RTOL
    atol_scale: float = DEFAULT_ATOL_SCALE
    max_step_s: float = math.inf
    sample_rate_hz: float = DEFAULT_SAMPLE_RATE_HZ
    progress: bool | None = None
    backend_options: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        from .backends import BACKENDS

        if self.method not in BACKENDS and self.method != "auto":
            raise ConfigError(f"solver.method = {self.method!r}: allowed auto, {', '.join(sorted(BACKENDS))}")
        for name in ("rtol", "atol_scale", "max_step_s", "sample_rate_hz"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and v > 0 and not math.isnan(v)):
                raise ConfigError(f"solver.{name} = {v!r}: must be a positive number")
        if self.rtol > 0.1:
            raise ConfigError(f"solver.rtol = {self.rtol}: must be at most 0.1 (try 1e-6)")

    def resolved_method(self, system) -> str:
        """The backend that integrates ``system``: ``auto`` is the system's own choice
        (:attr:`~swashplate.solve.OdeSystem.auto_method`: Rodas4 for the models with the per-chamber pump), else
        ROS34PW2 where ``system`` has a compiled kernel, else LSODA."""
        if self.method != "auto":
            return self.method
        if not hasattr(getattr(system, "kernel", None), "py_func"):
            return AUTO_FALLBACK
        return getattr(system, "auto_method", None) or AUTO_METHOD
