"""The Python side of the compiled Rosenbrock integrators: which compiled entry point runs a kernel
(:func:`runner`), the driver that calls it in pauses and returns the dense output (:func:`solve`), and the dense
output's evaluation (:func:`dense_eval`). The stepping loop itself is :mod:`._engine`'s."""

from __future__ import annotations

import math

import numpy as np

from ..compile import njit
from ..physics.search import last_at_or_before
from ._engine import (
    _PARAMS,
    F_H,
    F_T,
    F_TFAIL,
    I_M,
    I_NFEV,
    I_NJEV,
    I_NLU,
    I_NREJ,
    I_STATUS,
    N_FST,
    N_IST,
    STATUS_MESSAGES,
    STATUS_OK,
    STATUS_RUNNING,
    advance,
    advance_inline,
    no_jac,
)

__all__ = ["dense_eval", "dense_eval_compiled", "runner", "solve"]


@njit(cache=True)
def dense_eval(ts, ys, q1s, q2s, m, tq):
    """The dense output (module docstring) at times ``tq`` (clamped to the steps' range): array ``(n, len(tq))``.

    The step holding each time is found by bisection (:func:`~swashplate.physics.search.last_at_or_before`), the
    rest in element loops: numba's ``np.searchsorted`` and slice assignment would compile much generic code here."""
    n = ys.shape[1]
    nt = tq.shape[0]
    out = np.empty((n, nt))
    for k in range(nt):
        tk = tq[k]
        if m == 0:
            for j in range(n):
                out[j, k] = ys[0, j]
            continue
        i = last_at_or_before(ts, 0, m, tk)  # the step [ts[i], ts[i + 1]] holding tk (clamped to the run)
        s = min(max((tk - ts[i]) / (ts[i + 1] - ts[i]), 0.0), 1.0)
        s1 = 1.0 - s
        for j in range(n):
            out[j, k] = ys[i, j] * s1 + s * (ys[i + 1, j] + s1 * (q1s[i, j] + s * q2s[i, j]))
    return out


def dense_eval_compiled() -> None:
    """Compile (or load) :func:`dense_eval` at the types :func:`solve` calls it with."""
    from numba import types

    v, m = types.float64[::1], types.float64[:, ::1]
    dense_eval.compile((v, m, m, m, types.int64, v))


_RUNNERS: dict = {}


def runner(kernel, jac_kernel=None, args=None, inplace=None):
    """``(run, kind)``: the compiled entry point for ``kernel``, shared by every tableau.

    ``kind`` ``"shared"``: kernel arguments ``args`` in the composed form ``(u, p, po)`` (every model of the
    package): the one entry point of :mod:`._shared`, compiled once for every model (the kernel is called through a
    function pointer). ``"generated"``: another importable kernel gets a generated, disk-cached entry module with
    the kernel inlined (:mod:`._codegen`). ``"process"``: others (closures, ``__main__``) fall back to
    :data:`advance`, compiled per process.

    ``inplace``: ``(evaluate, jacobian_into)`` of a composed system (its in-place forms, :func:`_advance`), used by
    the shared entry point instead of ``kernel`` and ``jac_kernel`` (``jacobian_into`` the same Jacobian as
    ``jac_kernel``); the other entry points ignore it."""
    from numba.core import config

    from . import _shared
    from ._codegen import generated_entry

    shared = args is not None and _shared.accepts(tuple(args)) and not config.DISABLE_JIT
    inplace = tuple(inplace) if shared and inplace is not None else None
    key = (kernel, jac_kernel, shared, inplace)
    r = _RUNNERS.get(key)
    if r is not None:
        return r
    jac = no_jac if jac_kernel is None else jac_kernel
    use_jac = jac_kernel is not None
    if shared:
        ip = inplace is not None
        if ip:  # the in-place forms' entry point: nothing of the model compiled that the run never calls
            fns = _shared.by_address(inplace[0], _shared.no_jac_into if jac_kernel is None else inplace[1], True)
        else:
            fns = _shared.by_address(kernel, _shared.no_jac if jac_kernel is None else jac_kernel, False)

        def run(*a):
            return _shared.entry(ip)(*fns, use_jac, *a)

        r = _RUNNERS[key] = (run, "shared")
        return r
    run = generated_entry("_swashplate_rosenbrock_", advance_inline, _PARAMS, kernel, jac_kernel)
    kind = "generated"
    if run is None:
        kind = "process"

        def run(*a):
            return advance(kernel, jac, use_jac, None, None, False, *a)

    r = _RUNNERS[key] = (run, kind)
    return r


def solve(name: str, tab: tuple, kernel, t0, t1, y0, rtol, atol, *, args=(), jac_kernel=None, max_step=math.inf,
          first_step=None, max_steps=None, jac_max_age=1, autonomous=False, inplace=None, progress=None,
          pauses: int = 100):
    """Integrate with tableau ``tab``; ``(t_steps, sol, nfev, njev, n_rejected, status, message, n_lu)``.

    ``autonomous``: the kernel does not depend on ``t`` (between the caller's breakpoints), so ``f_t = 0`` and its
    forward difference, which would be exactly zero, is not computed (one right-hand side call per Jacobian).

    ``inplace``: ``(evaluate, jacobian_into, n_work)`` of a composed system (:func:`runner`; ``n_work`` the length of
    its signal scratch).

    ``sol(t)`` evaluates the dense output: shape ``(n,)`` for a scalar ``t``, else ``(n, len(t))``.
    ``progress(t)``, if given, is called ``pauses`` times along the run (the steps do not depend on it).
    """
    from ._constants import ROSENBROCK_MAX_STEPS

    max_steps = ROSENBROCK_MAX_STEPS if max_steps is None else int(max_steps)
    y = np.array(y0, dtype=float)
    n = y.shape[0]
    atol = np.array(np.broadcast_to(np.asarray(atol, dtype=float), y.shape))  # writeable: the entry's type
    run, kind = runner(kernel, jac_kernel, tuple(args), None if inplace is None else inplace[:2])
    w = np.empty(int(inplace[2]) if inplace is not None and kind == "shared" else 0)
    ist = np.zeros(N_IST, dtype=np.int64)
    fst = np.zeros(N_FST)
    fst[F_T] = t0
    fst[F_H] = 0.0 if first_step is None else float(first_step)
    ist[I_STATUS] = STATUS_RUNNING
    cap = 256
    ts, ys, q1s, q2s = np.empty(cap), np.empty((cap, n)), np.empty((cap, n)), np.empty((cap, n))
    ts[0] = t0
    ys[0] = y
    f0, ft = np.empty(n), np.empty(n)
    J, E = np.empty((n, n)), np.empty((n, n))
    piv = np.empty(n, dtype=np.int64)
    marks = [t0 + (t1 - t0) * k / pauses for k in range(1, pauses)] if progress is not None else []
    for t_pause in [*marks, math.inf]:
        ts, ys, q1s, q2s = run(tuple(args), tab, float(t1), float(rtol), atol, float(max_step), max_steps,
                               int(jac_max_age), bool(autonomous), float(t_pause), ist, fst, y, f0, J, ft, E, piv, w, ts, ys, q1s, q2s)
        if progress is not None:
            progress(float(fst[F_T]))
        if ist[I_STATUS] != STATUS_RUNNING:
            break
    m, status = int(ist[I_M]), int(ist[I_STATUS])
    ts, ys, q1s, q2s = ts[: m + 1].copy(), ys[: m + 1].copy(), q1s[:m].copy(), q2s[:m].copy()

    def sol(t):
        tq = np.asarray(t, dtype=float)
        out = dense_eval(ts, ys, q1s, q2s, m, np.ascontiguousarray(np.atleast_1d(tq).ravel()))
        return out[:, 0] if tq.ndim == 0 else out

    msg = STATUS_MESSAGES[status].format(max_steps=max_steps)
    if status != STATUS_OK:
        msg = f"{name}: {msg} (t = {fst[F_TFAIL]:.9g} s, {m} steps accepted, {int(ist[I_NREJ])} rejected)"
    return ts, sol, int(ist[I_NFEV]), int(ist[I_NJEV]), int(ist[I_NREJ]), status, msg, int(ist[I_NLU])
