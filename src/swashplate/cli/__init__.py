"""Command-line interface: thin over the library. Parses, calls, prints, exits.

Every user-facing error (:class:`~swashplate.errors.SwashplateError`) becomes one line on stderr and exit
code 2, with no traceback and no output file written. One module per family of commands; each adds its
commands to :data:`~swashplate.cli.app.app`.
"""

from __future__ import annotations

import sys

import typer

from ..errors import SwashplateError, SwashplateWarning
from .app import ConfigOpt, MethodOpt, RateOpt, RtolOpt, app, solver_options

__all__ = ["ConfigOpt", "MethodOpt", "RateOpt", "RtolOpt", "app", "main", "solver_options"]

#: Command modules of this package, imported on first use of :func:`main`.
COMMAND_MODULES = ("mechanism", "piezo", "pump", "reproduce", "frequency", "calibrate", "study", "fmu")


def _register_subcommands() -> None:
    """Import the command modules, each of which adds its commands to :data:`app`."""
    import importlib

    for name in COMMAND_MODULES:
        importlib.import_module(f"{__package__}.{name}")


def _show_library_warnings_as_lines() -> None:
    """Print each distinct :class:`SwashplateWarning` once as ``warning: <message>`` (others as Python does)."""
    import warnings

    default = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, SwashplateWarning):
            typer.echo(f"warning: {message}", err=True)
        else:
            default(message, category, filename, lineno, file, line)

    warnings.showwarning = show
    warnings.simplefilter("default", SwashplateWarning)


#: multiprocessing's resource tracker (a process of its own) warns about "leaked semaphores" when an interrupted
#: run's workers are stopped: a second stderr line after the one that says what happened. It inherits this filter.
_TRACKER_FILTER = "ignore::UserWarning:multiprocessing.resource_tracker"


def _quiet_resource_tracker() -> None:
    import os

    current = os.environ.get("PYTHONWARNINGS", "")
    if _TRACKER_FILTER not in current:
        os.environ["PYTHONWARNINGS"] = f"{current},{_TRACKER_FILTER}" if current else _TRACKER_FILTER


def _interrupted(signum: int, argv: list[str] | None) -> int:
    """Say what happened in one line; as the program's entry point (``argv`` None), end the process right away.

    The workers are stopped and the staging folders gone by now. Interpreter shutdown would still run the
    libraries' exit hooks, such as Dask's ``close_clusters``, which waits for and then prints a traceback about a
    cluster whose start the signal interrupted: a second line, or a wait. Called with ``argv`` (embedded, as in
    the tests), it returns the exit code instead."""
    import os

    from .interrupt import say, stop_children

    say(signum)
    code = 128 + signum
    if argv is None:
        stop_children(0)  # normally none left (the signal handler stopped them); a bare KeyboardInterrupt did not
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(code)
    return code


#: Commands that never run the compiled integrator (nothing to compile ahead for them).
NO_INTEGRATOR_COMMANDS = frozenset({"params", "identify", "pso-compare", "fmu"})


def _compile_integrator_in_background(args: list[str]) -> None:
    """On the first run after install, start compiling the integrator on the other core at once (it then overlaps
    with the imports and with the model's own kernels: :func:`swashplate.solve._shared.compile_in_background`)."""
    cmd = next((a for a in args if not a.startswith("-")), None)
    if cmd is None or cmd in NO_INTEGRATOR_COMMANDS or "--help" in args:
        return
    from ..compile import background
    from ..solve._shared import compile_in_background

    if compile_in_background():  # a first run: it will wait for children, time enough to import what it needs last
        background.WHILE_WAITING.append(_import_late_modules)


#: Imported by a first run while it waits for its background compilations, instead of after the simulation: the
#: figures' modules (matplotlib) and python-control (the step metrics).
LATE_MODULES = ("swashplate.report.figures", "control")


def _import_late_modules() -> None:
    import importlib

    for name in LATE_MODULES:
        importlib.import_module(name)


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the CLI; return its exit code.

    A library error (:class:`~swashplate.errors.SwashplateError`) or a usage error (unknown flag, a value that is
    not a number) is one line ``error: ...`` and exit code 2; SIGINT / SIGTERM stop every worker process and exit
    130 / 143 with one line (:mod:`swashplate.cli.interrupt`).
    """
    from .interrupt import Interrupted, handle_signals

    _quiet_resource_tracker()
    _compile_integrator_in_background(sys.argv[1:] if argv is None else list(argv))
    _register_subcommands()
    import warnings

    from ..io import set_command_line

    set_command_line(sys.argv[1:] if argv is None else list(argv))
    try:
        with warnings.catch_warnings(), handle_signals():
            _show_library_warnings_as_lines()
            rv = app(args=argv, standalone_mode=False)
    except SwashplateError as exc:
        typer.echo(f"error: {exc}", err=True)
        return 2
    except Interrupted as exc:
        return _interrupted(exc.signum, argv)
    except KeyboardInterrupt:
        return _interrupted(2, argv)
    except typer.Exit as exc:
        return exc.exit_code
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    except Exception as exc:  # the CLI framework's usage errors (typer vendors click: no import of it here)
        if hasattr(exc, "format_message") and isinstance(getattr(exc, "exit_code", None), int):
            text = " ".join(str(exc.format_message()).split())
            ctx = getattr(exc, "ctx", None)
            hint = f" (see '{ctx.command_path} --help')" if ctx is not None else ""
            typer.echo(f"error: {text}{hint}", err=True)
            return 2 if exc.exit_code in (1, 2) else exc.exit_code
        if type(exc).__name__ == "Abort":
            if isinstance(exc.__cause__, KeyboardInterrupt):
                return _interrupted(2, argv)
            return 1
        raise
    return rv if isinstance(rv, int) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
