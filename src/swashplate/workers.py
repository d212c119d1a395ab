"""Worker processes that leave a terminal's Ctrl-C to their parent.

A terminal sends SIGINT to its whole foreground process group: to the command and to every worker process it has
started. A worker that takes it raises ``KeyboardInterrupt`` wherever it is (importing numpy, inside a task) and
prints a traceback, while the parent, which stops its workers itself (:mod:`swashplate.cli.interrupt`), has one
line to say. A blocked signal is inherited through ``fork`` and ``exec``, and a blocked SIGINT never reaches the
Python handler that the new interpreter installs, so a process created while the creating thread blocks SIGINT
ignores the terminal from its first instruction, with no window before a handler could be set. SIGTERM, by which
the parent stops its workers, stays deliverable. CPython starts its resource tracker the same way
(``multiprocessing.resource_tracker``, bpo-33613).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator
from typing import TypeVar

__all__ = ["ctrl_c_blocked", "start_deaf_to_ctrl_c"]

T = TypeVar("T")


def _start_resource_tracker() -> None:
    """Start multiprocessing's resource tracker now: starting it unblocks SIGINT in the thread that does so."""
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()


@contextlib.contextmanager
def ctrl_c_blocked() -> Iterator[None]:
    """Block SIGINT in this thread meanwhile: every process (and thread) started here inherits the block. A SIGINT
    that arrives meanwhile is delivered when the block ends (nothing is lost); keep the block short."""
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - not POSIX
        yield
        return
    _start_resource_tracker()
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def start_deaf_to_ctrl_c(start: Callable[..., T], *args) -> T:
    """``start(*args)`` in a thread that blocks SIGINT, for a long start whose threads go on creating processes
    (a Dask cluster: its event loop thread starts the worker processes and restarts dead ones). The calling thread
    keeps SIGINT and stays responsive meanwhile; whatever ``start`` raises is raised here."""
    box: dict = {}

    def target() -> None:
        try:
            with ctrl_c_blocked():
                box["value"] = start(*args)
        except BaseException as exc:  # handed to the caller
            box["error"] = exc

    t = threading.Thread(target=target, name="swashplate-deaf-start", daemon=True)
    t.start()
    while t.is_alive():
        t.join(0.1)  # short waits: a signal handler of the calling (main) thread runs between them
    if "error" in box:
        raise box["error"]
    return box["value"]
