"""One compiled entry point of the Rosenbrock loop for every model in the composed-kernel form, cached on disk.

Every composed system (:mod:`swashplate.systems.compose`) has the same right-hand side signature,
``rhs(t, x, u, p, po) -> dx`` with ``t`` a float, ``x``, ``u``, ``p`` contiguous float arrays and ``po`` a
contiguous int64 array, and the same Jacobian signature (returning a contiguous ``(n, n)`` array). The stepping loop
(:func:`swashplate.solve._engine.advance_inline`) is compiled **once** with the kernel and the Jacobian kernel as
*first-class function* arguments of those signatures (numba ``types.FunctionType``: the loop calls the model through
a function pointer), instead of once per model with the kernel inlined (:mod:`._codegen`). The entry point has an
explicit signature and lives in a small module generated into ``<cache>/rosenbrock``, cached by numba under its
dependency stamp (:mod:`swashplate.compile.cache`: an edit of the loop recompiles it), so it is compiled once per
install and integrator version and loaded by every later process whatever the model: a new model shape compiles
only its own kernels. The indirect call costs nanoseconds against the microseconds of a right-hand side.

The Rodas4 and ROS34PW2 tableaus have the same types, so both methods share it.

:func:`compile_in_background` starts its compilation in a child process at the start of a command (the CLI calls
it), so that it runs on the second core while the command imports its libraries and compiles the model's own
kernels; the command then waits at most for the rest, under the same lock, and loads the result from the disk
cache. Should the child fail, the command compiles the entry point itself: the child only ever saves time.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from numba import typeof, types
from numba.core.types.function_type import WrapperAddressProtocol
from numba.core.typing.typeof import typeof_impl
from numba.experimental.function_type import _get_wrapper_address

from ..compile import (
    cache_dir,
    load_generated,
    lock_held,
    njit,
    numba_cached,
    run_while_waiting,
    start_child,
    text_digest,
)

__all__ = ["accepts", "background_started", "by_address", "compile_in_background", "compiling_elsewhere", "entry", "is_cached",
           "no_jac", "no_jac_into", "signature", "RHS_SIGNATURE", "JAC_SIGNATURE",
           "EVALUATE_SIGNATURE", "JAC_INTO_SIGNATURE"]

_VEC = types.float64[::1]
_IVEC = types.int64[::1]
_MAT = types.float64[:, ::1]
#: ``rhs(t, x, u, p, po) -> dx`` of every composed system.
RHS_SIGNATURE = _VEC(types.float64, _VEC, _VEC, _VEC, _IVEC)
#: ``jacobian(t, x, u, p, po) -> J``.
JAC_SIGNATURE = _MAT(types.float64, _VEC, _VEC, _VEC, _IVEC)
#: ``evaluate(t, x, u, p, po, w, dx)``: the right-hand side in place (``w`` the system's signal scratch).
EVALUATE_SIGNATURE = types.none(types.float64, _VEC, _VEC, _VEC, _IVEC, _VEC, _VEC)
#: ``jacobian_into(t, x, u, p, po, w, have_w, J)``: the Jacobian in place; ``have_w``: ``w`` holds the outputs at
#: ``(t, x)`` already.
JAC_INTO_SIGNATURE = types.none(types.float64, _VEC, _VEC, _VEC, _IVEC, _VEC, types.boolean, _MAT)


# Stand-ins for the forms a run does not call (use_jac False, or the in-place forms instead of the others)
@njit(cache=True)
def no_jac(t, x, u, p, po):  # pragma: no cover - placeholder, never called
    """Stand-in for a missing ``jac_kernel`` in the composed form (the integrator then uses finite differences)."""
    return np.empty((0, 0))






@njit(cache=True)
def no_jac_into(t, x, u, p, po, w, have_w, J):  # pragma: no cover - placeholder, never called
    pass


class _Address(WrapperAddressProtocol):
    """A kernel handed to the entry point by its compiled wrapper's address, looked up once (numba's wrapper address
    protocol). A dispatcher passed as a first-class function argument is resolved again on every call (its compile
    result and two function addresses) and this object is not. The address is looked up (the kernel compiled if need
    be) at the first call, where numba would have done it for the dispatcher."""

    __slots__ = ("kernel", "_signature", "_address", "numba_type")

    def __init__(self, kernel, signature):
        self.kernel, self._signature, self._address = kernel, signature, None
        self.numba_type = types.FunctionType(signature)  # what typeof gives (below), built once

    def __wrapper_address__(self) -> int:
        if self._address is None:
            self._address = _get_wrapper_address(self.kernel, self._signature)
        return self._address

    def signature(self):
        return self._signature


@typeof_impl.register(_Address)
def _typeof_address(val, c):
    """The entry point's dispatcher types an ``_Address`` argument by calling ``typeof`` on every call (it is no
    array or scalar): the type built once, instead of numba's ``FunctionType(val.signature())`` each time."""
    return val.numba_type


_ADDRESSES: dict = {}


def by_address(kernel, jac, inplace: bool) -> tuple:
    """The entry point's two kernels (right-hand side, Jacobian: the in-place forms for ``inplace``) as
    :class:`_Address` objects, one per kernel and signature for the process."""
    sigs = (EVALUATE_SIGNATURE, JAC_INTO_SIGNATURE) if inplace else (RHS_SIGNATURE, JAC_SIGNATURE)
    out = []
    for f, sig in zip((kernel, jac), sigs, strict=True):
        key = (f, sig)
        out.append(_ADDRESSES.get(key) or _ADDRESSES.setdefault(key, _Address(f, sig)))
    return tuple(out)


_PREFIX = "_swashplate_shared_rosenbrock_"
_TEMPLATE = '''\
"""Generated by swashplate.solve._shared: the Rosenbrock loop for every composed model; do not edit."""
from swashplate.compile import njit
from swashplate.solve._engine import advance_inline
from swashplate.solve._shared import signature


@njit(signature({inplace}), cache=True)
def run(kernel, jac, use_jac, {params}):
    return advance_inline({call}, {params})
'''


def accepts(args) -> bool:
    """Whether the kernel arguments after ``(t, x)`` are in the composed form ``(u, p, po)`` (contiguous, writeable
    float, float and int64 vectors; anything else takes the per-kernel entry points)."""
    if not isinstance(args, tuple) or len(args) != 3:
        return False
    kinds = (np.float64, np.float64, np.int64)
    return all(isinstance(a, np.ndarray) and a.ndim == 1 and a.dtype == k and a.flags.c_contiguous
               and a.flags.writeable for a, k in zip(args, kinds, strict=True))  # numba types read-only apart


def signature(inplace: bool = True) -> tuple:
    """The argument types of an entry point: ``(kernel, jac, use_jac, args, tab, t1, rtol, atol, max_step, max_steps,
    jac_max_age, autonomous, t_pause, ist, fst, y, f0, J, ft, E, piv, w, ts, ys, q1s, q2s)``, the two kernels the
    in-place forms (``inplace``) or the forms that return arrays."""
    from .rosw import ENGINE_TABLEAU

    sigs = (EVALUATE_SIGNATURE, JAC_INTO_SIGNATURE) if inplace else (RHS_SIGNATURE, JAC_SIGNATURE)
    return (types.FunctionType(sigs[0]), types.FunctionType(sigs[1]), types.boolean,
            types.Tuple((_VEC, _VEC, _IVEC)), typeof(ENGINE_TABLEAU), types.float64, types.float64, _VEC,
            types.float64, types.int64, types.int64, types.boolean, types.float64, _IVEC, _VEC, _VEC, _VEC, _MAT, _VEC, _MAT,
            _IVEC, _VEC, _VEC, _MAT, _MAT, _MAT)


def _kind(inplace: bool) -> str:
    return "inplace_" if inplace else "arrays_"


_SOURCES: dict = {}


def _source(inplace: bool) -> tuple[Path, str]:
    """An entry module's file (in ``<cache>/rosenbrock``, named by a hash of its source) and its source."""
    hit = _SOURCES.get(inplace)
    if hit is not None and hit[0].parent == cache_dir("rosenbrock"):
        return hit
    from ._engine import _PARAMS

    # the loop inlined at numba IR level; the kernels of the form not passed are None, which numba types away
    # (``_engine._call_typed``)
    call = "None, None, use_jac, kernel, jac, True" if inplace else "kernel, jac, use_jac, None, None, False"
    src = _TEMPLATE.format(inplace=bool(inplace), call=call, params=_PARAMS)
    hit = _SOURCES[inplace] = (cache_dir("rosenbrock") / f"{_PREFIX}{_kind(inplace)}{text_digest(src)}.py", src)
    return hit


def _path(inplace: bool = True) -> Path:
    return _source(inplace)[0]


def is_cached(inplace: bool = True) -> bool:
    """Whether numba's disk cache holds the compiled entry point of this integrator version (True at once when this
    process has loaded it)."""
    if inplace in _ENTRY:
        return True
    p = _path(inplace)
    return p.is_file() and numba_cached(p, "run")


_ENTRY: dict = {}


def entry(inplace: bool = True):
    """The compiled ``run(kernel, jac, use_jac, args, tab, ...)``: written and compiled (or loaded from numba's
    cache) on the first call in a process. Two of them: ``inplace`` takes a composed system's in-place kernels
    (``evaluate``, ``jacobian_into``: every model of the package), the other kernels that return arrays (a user's
    kernel in the composed form). Each compiles only its own calls (the other form is ``None`` to the loop, its
    branches typed away): ~30 % less compilation than one entry point taking both."""
    run = _ENTRY.get(inplace)
    if run is not None:
        return run
    path, src = _source(inplace)
    # under a lock: one process compiles, the others wait and load its cache
    module = load_generated(path, src, lock=True, before_waiting=run_while_waiting)
    run = _ENTRY[inplace] = module.run
    return run


_BACKGROUND: dict = {}


def compile_in_background() -> bool:
    """Start compiling the entry point in a child process when numba's disk cache lacks it; True if started.

    The child takes :func:`entry`'s lock before this process can need it (a command spends seconds on imports and
    on its model's kernels first). Nothing happens when the entry point is cached (a file check), when another
    process is compiling it already (pytest's controller started a child: its workers' in-process CLI calls start
    none), or where :func:`swashplate.compile.background.enabled` says no. The child outlives a command that ends
    early (a bad input) and finishes the compilation for the next one."""
    from ..compile.background import enabled

    if _BACKGROUND or True in _ENTRY or not enabled() or is_cached() or compiling_elsewhere():
        return False
    # at nice 10: on a first run the command's own kernels (and the blocks' Jacobians, compiled by another child:
    # systems.specialise) are what it waits for; this entry point is needed only once they are compiled
    proc = start_child("from swashplate.solve._shared import entry; entry()", nice=10, own_session=False)
    if proc is None:
        return False
    _BACKGROUND.update(process=proc, started=time.perf_counter())
    return True


def compiling_elsewhere(inplace: bool = True) -> bool:
    """Whether another process (the background child, a parallel worker) is compiling the entry point now."""
    if inplace in _ENTRY:
        return False
    p = _path(inplace)
    return p.with_suffix(".lock").is_file() and lock_held(p.with_suffix(".lock"))


def background_started() -> float | None:
    """Seconds since this process started the background compilation, or None if it did not (or it is over)."""
    proc = _BACKGROUND.get("process")
    if proc is None or proc.poll() is not None:
        return None
    return time.perf_counter() - _BACKGROUND["started"]
