"""What the solver layer needs from a system: the contract every assembled model fulfils (the systems layer builds
it: :func:`swashplate.systems.ode_system.to_ode_system`)."""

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
    auto_method: the backend that ``SolverOptions(method="auto")`` resolves to for this system, chosen by the
    system's builder from the benchmarks (None: the package default, ROS34PW2 for a compiled kernel).
    auto_atol_scale: multiplies every absolute tolerance when ``auto`` resolves to ``auto_method`` (the mechanism
    alone: Rodas4 at atol x 0.3, where at its own atol it is atol-limited on the nut deflection).
    composed_jacobian: the composition's chain-rule Jacobian kernel (the ``jac_kernel`` form; compiled on first
    use, once per model shape). A backend that needs a fresh Jacobian every step (Rodas4) uses it where
    ``jac_kernel`` is None; the others keep their in-loop differences and compile nothing more.
    autonomous: the right-hand side does not change with ``t`` between the breakpoints (every block's kernels
    ignore ``t``, the sources are held: :attr:`~swashplate.systems.compose.System.autonomous`), so the compiled
    integrators take ``f_t = 0`` instead of differencing it (the difference would be exactly zero).
    inplace_kernels: ``(evaluate, jacobian_into, n_work)`` of a composed system: ``kernel`` and
    ``composed_jacobian`` in place, writing into caller-owned buffers (``n_work`` the length of the signal
    scratch ``w``), which the compiled integrators call instead (no arrays allocated per call, and the Jacobian
    after an accepted step reuses the outputs of the right-hand side there). The same numbers.
    before_inplace_jacobian: called by a compiled backend before it first runs ``inplace_kernels`` with a Jacobian
    (the composed models wait there for a background compilation of their Jacobian:
    :func:`swashplate.systems.specialise.await_shape_jacobian`).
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
    auto_method: str | None = None
    composed_jacobian: Callable | None = None
    auto_atol_scale: float = 1.0
    autonomous: bool = False
    inplace_kernels: tuple | None = None
    before_inplace_jacobian: Callable[[], None] | None = None
