"""What the solver layer needs from a system: the contract every assembled model fulfils (it lives with the
systems, which do not import the solver layer; ``swashplate.solve`` re-exports it)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

__all__ = ["OdeSystem"]


@dataclass(frozen=True)
class OdeSystem:
    """An assembled model ready to integrate.

    rhs(t, y) -> dy/dt: the right-hand side (a compiled kernel behind a thin wrapper).
    y0: initial state. atol: per-state absolute tolerance in the state's own unit.
    state_names / state_units: the state layout.
    outputs(t, Y) -> {name: array}: named signals (SI) computed from the sampled states ``Y`` of shape
    ``(n_states, n_t)``; it must include every signal a user may want, not just the states.
    output_units: unit of each output signal.
    breakpoints: times at which an input is discontinuous; the integration restarts there.
    check(t, Y) -> message | None: a divergence guard applied to the sampled solution (e.g. a position
    far outside the mechanism's travel). Returning a message makes the solve fail with SolverError.
    jac(t, y) -> (n, n) array: optional analytic Jacobian for the implicit backends (None: finite differences).
    kernel, kernel_args: optional compiled form of the right-hand side for backends that integrate entirely in
    compiled code: ``kernel(t, y, *kernel_args) -> dy`` must be a numba ``@njit`` function computing the same
    derivative as ``rhs`` (``jac_kernel(t, y, *kernel_args) -> (n, n)`` likewise, optional).
    """

    name: str
    rhs: Callable[[float, np.ndarray], np.ndarray]
    y0: np.ndarray
    atol: np.ndarray
    state_names: tuple[str, ...]
    state_units: tuple[str, ...]
    outputs: Callable[[np.ndarray, np.ndarray], Mapping[str, np.ndarray]]
    output_units: Mapping[str, str]
    breakpoints: tuple[float, ...] = ()
    check: Callable[[np.ndarray, np.ndarray], str | None] | None = None
    metadata: Mapping[str, object] = field(default_factory=dict)
    jac: Callable[[float, np.ndarray], np.ndarray] | None = None
    kernel: Callable | None = None
    kernel_args: tuple = ()
    jac_kernel: Callable | None = None
