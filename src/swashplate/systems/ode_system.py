"""A composed system as the solver layer's :class:`~swashplate.solve.ode_system.OdeSystem`."""

from __future__ import annotations

import functools

import numpy as np

from ..solve.ode_system import OdeSystem
from .specialise import await_shape_jacobian

__all__ = ["OdeSystem", "to_ode_system"]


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
        before_inplace_jacobian=functools.partial(await_shape_jacobian, k.evaluate, k.jacobian_into),
    )
