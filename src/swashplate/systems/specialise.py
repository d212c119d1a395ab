"""Which kernels a composed system runs on, and the background compilation of a shape's own module.

Two sets of kernels compute the same numbers, bit for bit (``tests/test_runtime.py``):

* the **run-time composition** (:mod:`~swashplate.systems.runtime`): compiled once per install for every system
  of the package's blocks; nothing to compile for a new model shape;
* a **module generated for the shape** (:meth:`~swashplate.systems.compose.System.generated_kernels`): compiled
  once per shape, then faster per integration step (no dispatch on the block kind, constant slices).

``SWASHPLATE_KERNELS`` chooses (:func:`policy`):

* ``auto`` (the default): the shape's module if numba's disk cache holds it; else the run-time composition if the
  cache holds it, while a child process compiles the shape's module for the next run; else (the first run after
  install) the shape's module compiled here (one shape compiles in a few seconds, the whole library in ~30), while
  the child compiles the run-time composition for the next new shape; in a run of many shapes (``reproduce``:
  :func:`many_shapes`) the run-time composition, compiled here, and the child compiles the shapes' modules. The child runs at the lowest CPU priority,
  one per cache directory, working through a queue of marker files; a long run in one process (a study) takes its
  work up for the systems it builds once it is done;
* ``runtime``: the run-time composition only, compiled here when not cached, no child (the test suite,
  ``tests/conftest.py``);
* ``generated``: the shape's module, compiled in this process when not cached.

A system with a block of its own (not in the package's library) always gets its generated module.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
from pathlib import Path

from ..compile import (
    KERNELS_ENV,
    MANY_SHAPES_ENV,
    POLICIES,
    cache_dir,
    compile_lock,
    kernel_policy,
    load_generated,
    lock_held,
    many_shapes_run,
    numba_cached,
    run_while_waiting,
    start_child,
)
from ..compile.background import enabled as background_enabled
from ..errors import ConfigError

__all__ = ["KERNELS_ENV", "POLICIES", "policy", "many_shapes", "many_shapes_run", "is_specialised", "specialise_in_background", "compile_queue",
           "compile_module", "wait_for_background", "block_jacobians_in_background", "block_jacobian_types",
           "compile_block_jacobians", "compile_shape_jacobian", "await_shape_jacobian", "jacobian_lock"]

#: the functions of a generated module a run calls (the compiled integrators' in-place kernels, the outputs'
#: sampling): all needed before it is used. The child compiles ``rhs`` and ``jacobian`` too (the Python side's: the
#: scipy cross-checks, ``System.f``); a run that calls them first compiles them itself.
FUNCTIONS = ("evaluate", "jacobian_into", "sample")


def policy() -> str:
    """``SWASHPLATE_KERNELS`` (:func:`swashplate.compile.kernel_policy`); anything else is refused in one line."""
    try:
        return kernel_policy()
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


@contextlib.contextmanager
def many_shapes():
    """For a run of many model shapes (``reproduce``, and its pool workers, which inherit the environment): under
    ``auto``, the run-time composition (compiled once, beside the run's other work) for every shape whose own module
    is not compiled yet, instead of compiling each shape's module in turn. The shapes' modules are queued during the
    run and the child that compiles them starts when it is over (beside the run it would slow it down)."""
    set_here = MANY_SHAPES_ENV not in os.environ
    if set_here:
        os.environ[MANY_SHAPES_ENV] = "1"
    try:
        yield
    finally:
        if set_here:
            os.environ.pop(MANY_SHAPES_ENV, None)
            d = cache_dir("systems")
            if background_enabled() and any(d.glob(f"*{_QUEUE_SUFFIX}")):
                _start_child(d)


_SPECIALISED: set = set()


def is_specialised(path: Path) -> bool:
    """Whether numba's disk cache holds every function of the generated module ``path`` that a run calls (a yes is
    remembered for the process: a cache does not lose its entries under a running command; a no is asked again,
    since a child may be filling it)."""
    if path in _SPECIALISED:
        return True
    ok = path.is_file() and numba_cached(path, *FUNCTIONS)
    if ok:
        _SPECIALISED.add(path)
    return ok


_STARTED: dict = {}
_AT_EXIT: set = set()
_QUEUE_SUFFIX = ".wanted"
_FAILED_SUFFIX = ".failed"


def specialise_in_background(path: Path, at_exit: bool = False) -> bool:
    """Ask for the generated module ``path`` (already written) to be compiled into numba's disk cache: a marker file
    beside it, and a child that compiles every marked module of the directory, one after the other, unless one is
    at work there already (it picks the marker up). True if a child was started. ``at_exit``: start the child when
    this process exits instead (it would slow this process's own compilation). Nothing in a child, or with the JIT
    disabled."""
    from numba.core import config

    if config.DISABLE_JIT or path.with_suffix(_FAILED_SUFFIX).exists():
        return False
    try:
        path.with_suffix(_QUEUE_SUFFIX).touch()
    except OSError:
        return False
    if not background_enabled() or many_shapes_run():  # a child, a user who wants none, or a run of many
        return False  # shapes (its end starts the child): the marker waits
    if at_exit:
        import atexit

        if path.parent not in _AT_EXIT:
            _AT_EXIT.add(path.parent)
            atexit.register(_start_child, path.parent)
        return False
    return _start_child(path.parent)


def _start_child(directory: Path) -> bool:
    lock = directory / "specialise.lock"
    running = _STARTED.get(directory)
    if (running is not None and running.poll() is None) or lock_held(lock):
        return False
    proc = start_child("from swashplate.systems.specialise import compile_queue; "
                       f"compile_queue({str(directory)!r})", nice=19)
    if proc is None:
        return False
    _STARTED[directory] = proc
    return True


def compile_queue(directory: str) -> None:
    """The child's work (it runs at the lowest CPU priority): holding the directory's lock (leave at once if another
    child holds it), compile every module marked by :func:`specialise_in_background` (newest first, until none is
    left; a module that fails to compile is dropped from the queue and marked, so that no run queues it again)."""
    d = Path(directory)
    lock = d / "specialise.lock"
    if lock_held(lock):
        return
    with compile_lock(lock):
        while True:
            marks = sorted(d.glob(f"*{_QUEUE_SUFFIX}"), key=lambda m: m.stat().st_mtime if m.exists() else 0.0,
                           reverse=True)
            if not marks:
                return
            for mark in marks:
                module = mark.with_suffix(".py")
                try:
                    if module.is_file() and not is_specialised(module):
                        compile_module(module)
                except Exception:  # noqa: BLE001 - a module that does not compile stays generic; the run is unaffected
                    module.with_suffix(_FAILED_SUFFIX).touch()  # and is not queued again
                mark.unlink(missing_ok=True)


def compile_module(path: Path) -> None:
    """Compile the functions a run calls of the generated module at ``path``, at the types a run calls them with,
    into numba's disk cache (then any process loads them)."""
    import importlib.util

    from numba import types

    from ..solve._shared import EVALUATE_SIGNATURE, JAC_INTO_SIGNATURE, JAC_SIGNATURE, RHS_SIGNATURE

    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[path.stem] = module
    spec.loader.exec_module(module)
    v, m, iv = types.float64[::1], types.float64[:, ::1], types.int64[::1]
    # the integrator calls the in-place forms (evaluate, jacobian_into); rhs and jacobian serve the Python side
    for disp, sig in ((module.evaluate, EVALUATE_SIGNATURE), (module.jacobian_into, JAC_INTO_SIGNATURE),
                      (module.rhs, RHS_SIGNATURE), (module.jacobian, JAC_SIGNATURE)):
        disp.compile(sig)
    module.sample.compile((v, m, v, v, iv))


_JACOBIANS_ASKED: set = set()


def block_jacobians_in_background(system) -> bool:
    """Before this process compiles ``system``'s generated module (outputs, then the right-hand side, then the
    Jacobian, which calls the blocks' Jacobian kernels last), start a child that compiles those block kernels into
    numba's disk cache at the types the module calls them with (:func:`compile_block_jacobians`), on the other
    core: when this process gets to them it loads them instead (numba looks in its disk cache before compiling). The
    child's work is never wasted (any later shape loads them too) and never needed: should it be late, this process
    compiles a kernel itself. True if started.
    Not under ``SWASHPLATE_KERNELS=runtime`` (the tests), in a child, or with the JIT disabled."""
    from ..solve._codegen import importable_name

    if not background_enabled() or policy() == "runtime":
        return False
    kernels = {getattr(b.spec, "jacobian_kernel", None) for b in system.blocks} - {None}
    names = sorted(":".join(n) for n in map(importable_name, kernels) if n)
    if not names or set(names) <= _JACOBIANS_ASKED:  # a process building many new shapes asks once per kernel
        return False
    _JACOBIANS_ASKED.update(names)
    path = system._generated_path()
    proc = start_child("from swashplate.systems.specialise import compile_shape_jacobian; "
                       f"compile_shape_jacobian({str(path)!r}, {names!r}, {os.getpid()})", nice=0)
    if proc is None:
        return False
    _JACOBIAN_CHILDREN[str(path)] = proc
    return True


def block_jacobian_types() -> tuple:
    """The argument types of the composed Jacobians' calls of a block Jacobian kernel: ``t`` a float, ``x``, ``u``,
    ``p``, ``y`` contiguous vectors (slices of contiguous ones), the four matrices strided views
    (:func:`~swashplate.systems.jacobian.block_view`, the run-time composition's slices of ``J``, ``D`` and ``S``)."""
    from numba import types

    v, m = types.float64[::1], types.Array(types.float64, 2, "A")
    return (types.float64, v, v, v, v, m, m, m, m)


def compile_block_jacobians(names: list[str]) -> None:
    """Compile (or load) each block Jacobian kernel ``"module:name"`` at :func:`block_jacobian_types`."""
    import importlib

    for name in names:
        mod, fn = name.split(":")
        getattr(importlib.import_module(mod), fn).compile(block_jacobian_types())


#: how long the child waits for the parent's ``outputs`` in numba's cache, and the parent for the child's Jacobian
SHAPE_JACOBIAN_WAIT_S = 180.0


def jacobian_lock(module_path: Path) -> Path:
    """The lock a child holds while it compiles the shape module's ``jacobian_into`` (:func:`compile_shape_jacobian`)."""
    return Path(module_path).with_suffix(".jac.lock")


def compile_shape_jacobian(module_path: str, names: list[str], parent_pid: int) -> None:
    """The child of :func:`block_jacobians_in_background`: under :func:`jacobian_lock`, the blocks' Jacobian kernels
    (:func:`compile_block_jacobians`) and the module's ``chain_rule`` (the Jacobian at given outputs), then, once
    the parent's ``outputs`` of the shape's module is in numba's cache (``jacobian_into`` calls both; compiling the
    outputs here too would double that work), the module's ``jacobian_into`` at the integrators' signature. The
    parent compiles the right-hand side meanwhile and then waits for this lock (:func:`await_shape_jacobian`)
    instead of compiling the Jacobian itself, on the other core. Gives up on the Jacobian (the parent compiles it) if
    ``outputs`` does not come within :data:`SHAPE_JACOBIAN_WAIT_S` or the parent is gone."""
    import time

    from ..solve._shared import JAC_INTO_SIGNATURE

    path = Path(module_path)
    with compile_lock(jacobian_lock(path)):
        compile_block_jacobians(names)
        module = load_generated(path, path.read_text())
        chain = getattr(module, "chain_rule", None)  # the Jacobian apart from the outputs: no need to wait for them
        if chain is not None:  # at the types jacobian_into calls it with: its own but have_w
            args = JAC_INTO_SIGNATURE.args
            chain.compile(args[:6] + args[7:])
        t_end = time.monotonic() + SHAPE_JACOBIAN_WAIT_S
        while not numba_cached(path, "outputs"):
            if time.monotonic() > t_end or not _alive(parent_pid):
                return
            time.sleep(0.1)
        module.jacobian_into.compile(JAC_INTO_SIGNATURE)


def _compile_while_the_child_works(module) -> None:
    """What the run needs besides the Jacobian and does not share with it: the dense output and the module's outputs
    sampling, at the types the solver layer calls them with (compiled here while the child works, not after it)."""
    from numba import types

    from ..solve import _driver

    _driver.dense_eval_compiled()
    sample = getattr(module, "sample", None)
    if sample is not None and hasattr(sample, "compile"):
        v, m = types.float64[::1], types.float64[:, ::1]
        sample.compile((v, m, v, v, types.int64[::1]))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


_JACOBIAN_READY: set = set()
#: module path -> the child of :func:`block_jacobians_in_background` compiling its Jacobian (this process's)
_JACOBIAN_CHILDREN: dict = {}


def await_shape_jacobian(evaluate, jacobian_into) -> None:
    """Before this process compiles a generated module's ``jacobian_into``: if a child is compiling it
    (:func:`compile_shape_jacobian` holds :func:`jacobian_lock`), compile ``evaluate`` here first (its ``outputs`` is
    what the child waits for), then wait for the child, at most :data:`SHAPE_JACOBIAN_WAIT_S`; numba then loads the
    child's work from its disk cache. Nothing to do (one set look-up) for a Jacobian compiled or loaded already, or
    one of the run-time composition."""
    if jacobian_into in _JACOBIAN_READY:
        return
    import time

    from ..solve._shared import EVALUATE_SIGNATURE, JAC_INTO_SIGNATURE

    module = sys.modules.get(getattr(getattr(jacobian_into, "py_func", None), "__module__", ""), None)
    file = getattr(module, "__file__", None)
    if JAC_INTO_SIGNATURE.args in getattr(jacobian_into, "overloads", {}) or not file:
        _JACOBIAN_READY.add(jacobian_into)
        return
    lock = jacobian_lock(Path(file))
    child = _JACOBIAN_CHILDREN.get(str(Path(file)))
    if child is None and not (lock.is_file() and lock_held(lock)):  # no child of ours, nor another process's
        return
    evaluate.compile(EVALUATE_SIGNATURE)
    _compile_while_the_child_works(module)
    t_take = time.monotonic() + 5.0  # a child of ours just started takes the lock within its first second or two
    while child is not None and child.poll() is None and not lock_held(lock) and time.monotonic() < t_take:
        time.sleep(0.05)
    if lock_held(lock):

        run_while_waiting()
    t_end = time.monotonic() + SHAPE_JACOBIAN_WAIT_S
    while lock_held(lock) and time.monotonic() < t_end:
        time.sleep(0.05)


def wait_for_background(timeout_s: float | None = None, directory: Path | None = None) -> bool:
    """Wait for this process's children, and (``directory``: a cache directory's ``systems``) until that
    directory's queue is empty and no child holds its lock (another process's child); True if it is. For a benchmark
    that wants the specialised modules next."""
    import time


    t_end = None if timeout_s is None else time.monotonic() + timeout_s
    for proc in list(_STARTED.values()):
        try:
            proc.wait(timeout=None if t_end is None else max(t_end - time.monotonic(), 0.0))
        except subprocess.TimeoutExpired:
            return False
    if directory is None:
        return True
    while any(directory.glob(f"*{_QUEUE_SUFFIX}")) or lock_held(directory / "specialise.lock"):
        if t_end is not None and time.monotonic() > t_end:
            return False
        time.sleep(0.5)
    return True
