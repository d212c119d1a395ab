"""Background compilation: one launcher for the child processes that compile into the disk cache while a command
does its own work, and the work a command does while it waits for one.

A child is ``python -c CODE`` at a lower CPU priority, output discarded, with ``SWASHPLATE_NO_BACKGROUND_COMPILE``
set (a child starts no children). It writes only to the cache directory and is never needed: should it fail or
be late, the parent compiles what it needs itself. Setting the variable turns every child off.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys

__all__ = ["NO_BACKGROUND_ENV", "enabled", "start_child", "WHILE_WAITING", "run_while_waiting"]

NO_BACKGROUND_ENV = "SWASHPLATE_NO_BACKGROUND_COMPILE"


def enabled() -> bool:
    """Whether this process may start children: not in a child, not where the user set
    ``SWASHPLATE_NO_BACKGROUND_COMPILE``, not with numba's JIT disabled."""
    from numba.core import config

    return not (config.DISABLE_JIT or os.environ.get(NO_BACKGROUND_ENV))


def start_child(code: str, nice: int, *, own_session: bool = True):
    """Start ``python -c code`` at ``nice`` (the child sets it first); the ``Popen``, or None where it cannot start.
    ``own_session``: the child outlives a parent that is interrupted (its work is for the next run)."""
    env = {**os.environ, NO_BACKGROUND_ENV: "1"}
    try:
        return subprocess.Popen([sys.executable, "-c", f"import os; os.nice({int(nice)}); {code}"],
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                env=env, start_new_session=own_session)
    except OSError:
        return None


#: Callables run once each when this process is about to wait for a child's compilation: work the command needs
#: later that needs no compiled code (the CLI's: importing its figure modules).
WHILE_WAITING: list = []


def run_while_waiting() -> None:
    """Run (and forget) the :data:`WHILE_WAITING` callables; a failing one is skipped (its work is redone later)."""
    while WHILE_WAITING:
        fn = WHILE_WAITING.pop(0)
        with contextlib.suppress(Exception):
            fn()
