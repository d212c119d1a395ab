"""What the solver layer needs from a system: the contract every assembled model fulfils (it lives with the
systems, which do not import the solver layer; ``swashplate.solve`` re-exports it)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

__all__ = ["OdeSystem", "to_ode_system"]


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


def to_ode_system(system, *, y0=None, u=None, name: str | None = None, aliases=None, breakpoints=(),
                  check=None, metadata=None, fd_jacobian: bool = False, jacobian: bool = False,
                  compiled_jacobian: bool = False, auto_method: str | None = None, auto_atol_scale: float = 1.0):
    """The :class:`OdeSystem` the solver layer integrates for a composed
    :class:`~swashplate.systems.compose.System` (re-exported there): the composed kernel with
    its arguments ``(u, p, po)``; outputs by qualified name (every block output and state) and under ``aliases``
    (``{name: (qualified output, scale)}``), with units. ``jacobian``: set ``OdeSystem.jac`` (and ``jac_kernel``) to the composed
    chain-rule Jacobian (:mod:`swashplate.systems.jacobian`: the blocks' analytic Jacobians, block-local central
    differences for the others; one compiled call); ``fd_jacobian``: to the generated compiled forward-difference
    one instead (n + 1 right-hand sides in one compiled call). ``compiled_jacobian``: the chain-rule Jacobian as
    ``jac_kernel`` only, for the compiled integrators (``jac``, which the scipy backends use, as the other two
    flags say). ``auto_method``, ``auto_atol_scale``: :attr:`OdeSystem.auto_method`, :attr:`OdeSystem.auto_atol_scale`."""
    uvec = system._u(u)
    args = (uvec, system.p, system.po)
    k = system.kernels
    aliases = dict(aliases or {})
    idx = {n: i for i, n in enumerate(system.output_names)}
    units = dict(system.output_units)
    units.update(dict(zip(system.state_names, system.state_units, strict=True)))
    for a, (q, scale) in aliases.items():
        units[a] = "deg" if scale != 1.0 and units[q] == "rad" else units[q]

    def rhs(t, y):
        return k.rhs(t, y, *args)

    def jac(t, y):
        return k.jacobian(t, np.ascontiguousarray(y, dtype=float), *args)

    def jac_fd(t, y):
        return k.jacobian_fd(t, np.ascontiguousarray(y, dtype=float), *args)

    def outputs(ts, ys):
        ys = np.ascontiguousarray(ys)
        res = k.sample(np.ascontiguousarray(ts, dtype=float), ys, *args)
        d = {n: res[i] for n, i in idx.items()}
        d.update({n: ys[i] for i, n in enumerate(system.state_names)})
        for a, (q, scale) in aliases.items():
            d[a] = d[q] * scale if scale != 1.0 else d[q]
        return d

    return OdeSystem(
        name=name or system.name,
        rhs=rhs,
        y0=system.x0 if y0 is None else np.asarray(y0, dtype=float),
        atol=system.atol.copy(),
        state_names=system.state_names,
        state_units=system.state_units,
        outputs=outputs,
        output_units=units,
        breakpoints=tuple(breakpoints),
        check=check,
        metadata={"system": system, **(metadata or {})},
        kernel=k.rhs,
        kernel_args=args,
        jac=jac if jacobian else (jac_fd if fd_jacobian else None),
        jac_kernel=k.jacobian if jacobian or compiled_jacobian else None,
        auto_method=auto_method,
        auto_atol_scale=auto_atol_scale,
        composed_jacobian=k.jacobian,
        autonomous=system.autonomous,
        inplace_kernels=(k.evaluate, k.jacobian_into, k.NW),
    )
