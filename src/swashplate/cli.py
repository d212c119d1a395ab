"""Command-line interface: thin over the library. Parses, calls, prints, exits.

Every user-facing error (:class:`~swashplate.errors.SwashplateError`) becomes one line on stderr and exit
code 2, with no traceback and no output file written.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from .errors import SwashplateError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help=(
        "swashplate: simulate, identify and control the electronically controlled variable displacement "
        "mechanism of a swash plate axial piston pump (servo motor, ball screw, piezo-preloaded double nut, "
        "9-piston pump), with the paper of Zhang, Ma & Lin (Materials 2025, 18, 520) as the worked example. "
        "Every command takes --config FILE (a TOML parameter file; 'swashplate params --dump FILE' writes "
        "the template) and writes its results into --out DIR."
    ),
)

ConfigOpt = Annotated[
    Path | None,
    typer.Option("--config", help="TOML parameter file (default: the paper's example, paper.toml)."),
]
MethodOpt = Annotated[
    str,
    typer.Option("--method", help="Integrator: LSODA (default), BDF, Radau, or Rodas4 (compiled; compiles once per "
                                   "model, then cached)."),
]
RtolOpt = Annotated[float, typer.Option("--rtol", help="Relative tolerance of the integrator.")]
RateOpt = Annotated[float, typer.Option("--sample-rate-hz", help="Rate at which the trace is sampled (Hz).")]


def solver_options(method: str, rtol: float, sample_rate_hz: float = 10_000.0):
    """The solver options the commands' --method/--rtol/--sample-rate-hz describe (validated)."""
    from .solve import SolverOptions

    return SolverOptions(method=method, rtol=rtol, sample_rate_hz=sample_rate_hz)


def _register_subcommands() -> None:
    """Import the command modules, each of which adds its commands to :data:`app`."""
    from . import cli_mechanism  # noqa: F401

    for optional in ("cli_piezo", "cli_pump", "cli_reproduce", "cli_frequency", "cli_calibrate", "cli_study"):
        try:
            __import__(f"{__package__}.{optional}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__package__}.{optional}":
                raise


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the CLI and turn library errors into one-line messages with exit code 2."""
    _register_subcommands()
    try:
        app(args=argv, standalone_mode=False)
    except SwashplateError as exc:
        typer.echo(f"error: {exc}", err=True)
        return 2
    except KeyboardInterrupt:
        typer.echo("interrupted: no partial output was written", err=True)
        return 130
    except typer.Exit as exc:
        return exc.exit_code
    except SystemExit as exc:
        return int(exc.code or 0)
    except Exception as exc:  # the CLI framework's usage errors (typer vendors click: no import of it here)
        if hasattr(exc, "show") and isinstance(getattr(exc, "exit_code", None), int):
            exc.show()
            return exc.exit_code
        if type(exc).__name__ == "Abort":
            return 1
        raise
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
