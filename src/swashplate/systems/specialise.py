"""Which kernels a composed system runs on, and the background compilation of a shape's own module.

Two sets of kernels compute the same numbers, bit for bit (``tests/test_runtime.py``):

* the **run-time composition** (:mod:`~swashplate.systems.runtime`): compiled once per install for every system
  of the package's blocks; nothing to compile for a new model shape;
* a **module generated for the shape** (:meth:`~swashplate.systems.compose.System.generated_kernels`): 10-25 s
  of compilation per shape, then 15-25 % less time per integration step (no dispatch on the block kind, constant
  slices).

``SWASHPLATE_KERNELS`` chooses (:func:`policy`):

* ``auto`` (the default): the shape's module if numba's disk cache holds it, else the run-time composition, while
  a child process (at the lowest CPU priority, one at a time per machine) compiles the shape's module for the next
  run; a long run in one process (a study) takes it up for the systems it builds after the child is done;
* ``runtime``: the run-time composition only, no child (the test suite: ``tests/conftest.py``);
* ``generated``: the shape's module, compiled in this process when not cached (before the run-time composition).

A system with a block of its own (not in the package's library) always gets its generated module.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

__all__ = ["KERNELS_ENV", "POLICIES", "policy", "is_specialised", "specialise_in_background", "compile_module",
           "wait_for_background"]

KERNELS_ENV = "SWASHPLATE_KERNELS"
POLICIES = ("auto", "runtime", "generated")
#: the functions of a generated module a run calls (compiled by the child, all needed before it is used)
FUNCTIONS = ("rhs", "sample", "jacobian", "evaluate")


def policy() -> str:
    """``SWASHPLATE_KERNELS`` (module docstring); anything else is refused in one line."""
    v = os.environ.get(KERNELS_ENV, "auto").strip().lower() or "auto"
    if v not in POLICIES:
        from ..errors import ConfigError

        raise ConfigError(f"{KERNELS_ENV}={os.environ[KERNELS_ENV]!r}: use one of {', '.join(POLICIES)}")
    return v


def is_specialised(path: Path) -> bool:
    """Whether numba's disk cache holds every function of the generated module ``path`` that a run calls."""
    from ..solve._codegen import numba_cached

    return path.is_file() and all(numba_cached(path, fn) for fn in FUNCTIONS)


_STARTED: dict = {}


def specialise_in_background(path: Path) -> bool:
    """Start a child that compiles the generated module ``path`` (already written) into numba's disk cache; True if
    started. Not when one is running for it already (this process's, or another's: its lock), nor in a child."""
    from ..solve._codegen import lock_held
    from ..solve._shared import NO_BACKGROUND_ENV

    if path in _STARTED or os.environ.get(NO_BACKGROUND_ENV) or lock_held(path.with_suffix(".lock")):
        return False
    from numba.core import config

    if config.DISABLE_JIT:
        return False
    env = {**os.environ, NO_BACKGROUND_ENV: "1"}
    code = f"from swashplate.systems.specialise import compile_module; compile_module({str(path)!r})"
    try:
        _STARTED[path] = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.DEVNULL,
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
                                          start_new_session=True)
    except OSError:
        return False
    return True


def compile_module(path: str) -> None:
    """The child's work: at the lowest CPU priority and one child at a time on the machine (a lock in the cache
    directory), compile the functions a run calls of the generated module at ``path``, at the types a run calls them
    with, into numba's disk cache (then any process loads them). Leaves quietly if another child has done it."""
    import importlib.util

    from numba import types

    from ..solve._codegen import compile_lock
    from ..solve._shared import JAC_SIGNATURE, RHS_SIGNATURE

    p = Path(path)
    try:
        os.nice(19)
    except OSError:
        pass
    with compile_lock(p.with_suffix(".lock")), compile_lock(p.parent / "specialise.lock"):
        if is_specialised(p):
            return
        spec = importlib.util.spec_from_file_location(p.stem, p)
        module = importlib.util.module_from_spec(spec)
        sys.modules[p.stem] = module
        spec.loader.exec_module(module)
        v, m, iv = types.float64[::1], types.float64[:, ::1], types.int64[::1]
        module.rhs.compile(RHS_SIGNATURE.args)
        module.jacobian.compile(JAC_SIGNATURE.args)
        module.sample.compile((v, m, v, v, iv))
        module.evaluate.compile((types.float64, v, v, v, iv, v, v))


def wait_for_background(timeout_s: float | None = None) -> None:
    """Wait for this process's children (a benchmark that wants the specialised modules next)."""
    for proc in list(_STARTED.values()):
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            pass
