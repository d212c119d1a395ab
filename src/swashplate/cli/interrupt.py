"""SIGINT / SIGTERM: stop every worker process, leave no partial output, exit 130 / 143 with one line.

While a command runs, :func:`handle_signals` replaces the two handlers. The first signal terminates every child
process of this one (process pools, parallel sine tests, a study's embedded Dask cluster: SIGTERM, then SIGKILL
after 1.5 s), ignores further signals and raises :class:`Interrupted` in the main thread, so staging folders are
removed on the way out (:mod:`swashplate.cli.output`). A watchdog makes sure the process is gone within 5 s even if
the unwinding blocks (a pool or cluster waiting for its dead workers): it removes the staging folders, kills what
is left and exits. A process forked meanwhile (the parallel sine tests' pool) ignores SIGINT, which a terminal sends
to the whole process group, and dies at once on SIGTERM, even inside compiled code.
"""

from __future__ import annotations

import logging
import os
import shutil
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["Interrupted", "handle_signals", "stop_children", "message", "keeps"]

#: Seconds the main thread has to unwind after a signal before the watchdog exits the process.
UNWIND_S = 2.0
#: Seconds a worker has between SIGTERM and SIGKILL.
GRACE_S = 1.0

#: The pid whose command is running under :func:`handle_signals` (None: none).
_OWNER: int | None = None


def _forked_child_defaults() -> None:
    """In a child forked while a command runs: SIGINT ignored (the owner stops its workers), SIGTERM the default
    (immediate, even in a numba kernel that a Python-level handler would only see once it returns)."""
    global _OWNER
    if _OWNER is None:
        return
    _OWNER = None
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
    except (ValueError, OSError):  # pragma: no cover - not the main thread of the child
        pass


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forked_child_defaults)


class Interrupted(BaseException):
    """Raised in the main thread on SIGINT / SIGTERM (a BaseException: no ``except Exception`` swallows it)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum
        self.exit_code = 128 + signum


#: What an interrupted command keeps, when it is not "nothing" (a study keeps its finished cases): see :func:`keeps`.
_KEPT: list[str] = []


def keeps(what: str) -> None:
    """Declare, for the command running now, what an interruption keeps (said instead of "no partial output")."""
    _KEPT[:] = [what]


def message(signum: int) -> str:
    kept = _KEPT[0] if _KEPT else "no partial output was written (files already in --out are untouched)"
    return f"interrupted ({signal.Signals(signum).name}): stopped all worker processes; {kept}"


_SAID = threading.Lock()


def say(signum: int, prefix: str = "") -> bool:
    """Write :func:`message` to stderr unless it was written already in this process: the main thread and the
    watchdog of :func:`handle_signals` may both get there when the unwinding takes about ``UNWIND_S`` (the line
    would then be written twice). True if this call wrote it."""
    if not _SAID.acquire(blocking=False):
        return False
    sys.stderr.write(prefix + message(signum) + "\n")
    sys.stderr.flush()
    return True


def _is_resource_tracker(proc) -> bool:
    """multiprocessing's resource tracker: it exits by itself with this process and cleans up after the workers
    (killing it first would leak their semaphores and print its tracebacks). Matched on the code it runs: a
    worker's command line names the module too when a ``-W ...:multiprocessing.resource_tracker`` filter was
    inherited (:func:`swashplate.cli._quiet_resource_tracker`), and a worker must not be spared."""
    try:
        return "from multiprocessing.resource_tracker import main" in " ".join(proc.cmdline())
    except Exception:
        return False


def stop_children(grace_s: float = GRACE_S) -> None:
    """Terminate every descendant process, then kill what is left after ``grace_s`` (0: kill at once)."""
    try:
        import psutil
    except ModuleNotFoundError:  # pragma: no cover - psutil comes with distributed
        return
    try:
        kids = [k for k in psutil.Process().children(recursive=True) if not _is_resource_tracker(k)]
    except psutil.Error:
        return
    alive = kids
    if grace_s > 0:
        for k in kids:
            try:
                k.terminate()
            except psutil.Error:
                pass
        _, alive = psutil.wait_procs(kids, timeout=grace_s)
    for k in alive:
        try:
            k.kill()
        except psutil.Error:
            pass
    psutil.wait_procs(alive, timeout=1.0)


def _quiet_libraries() -> None:
    """Once interrupted, the workers we stop make distributed's scheduler (in this process) log errors about tasks
    it cannot gather: expected, and not the one line the user gets."""
    if "distributed" in sys.modules:
        logging.getLogger("distributed").setLevel(logging.CRITICAL + 1)


def _remove_staging() -> None:
    from .output import STAGING

    for p in list(STAGING):
        shutil.rmtree(p, ignore_errors=True)


@contextmanager
def handle_signals() -> Iterator[None]:
    """Install the handlers for the duration of a command (main thread only; otherwise a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    finished = threading.Event()

    def watchdog(signum: int) -> None:
        if finished.wait(UNWIND_S):
            return
        _remove_staging()
        stop_children(0)
        bar_open = bool(getattr(getattr(sys.modules.get("tqdm"), "tqdm", None), "_instances", ()))
        say(signum, "\n" if bar_open else "")  # not glued to an unclosed bar
        os._exit(128 + signum)

    owner = os.getpid()

    def handler(signum, frame):
        if os.getpid() != owner:  # a forked worker inherited this handler: the owner stops it
            if signum == signal.SIGTERM:
                os._exit(128 + signum)
            return  # SIGINT from the terminal reaches the whole group: the owner terminates its workers
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        threading.Thread(target=watchdog, args=(signum,), daemon=True).start()
        _quiet_libraries()
        stop_children()
        raise Interrupted(signum)

    global _OWNER, _SAID
    _KEPT.clear()  # nothing kept unless the command says so (keeps)
    _SAID = threading.Lock()  # this command's line not written yet
    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    _OWNER = owner
    try:
        yield
    finally:
        _OWNER = None
        finished.set()
        for s, h in old.items():
            signal.signal(s, h)
