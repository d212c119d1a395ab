"""The typer application and the options every command shares (config, solver)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # help rendered as written: "[load]" is a section name, not markup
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
    from ..solve import SolverOptions

    return SolverOptions(method=method, rtol=rtol, sample_rate_hz=sample_rate_hz)


def registry_option(experiment: str, name: str, prefix: str = ""):
    """A command option declared by the experiment registry: its type, flag, and help (with unit and default)."""
    from ..experiments.registry import EXPERIMENTS

    o = EXPERIMENTS[experiment].option[name]
    kind = o.kind if o.default is not None else o.kind | None
    return Annotated[kind, typer.Option(o.flag, help=f"{prefix}{o.doc}." if prefix else o.help)]


def registry_defaults(experiment: str) -> dict:
    """The registry's default of every option of ``experiment``, by name."""
    from ..experiments.registry import EXPERIMENTS

    return {o.name: o.default for o in EXPERIMENTS[experiment].options}


def load_checked(config):
    """The parameter file (validated) and every CSV it references checked as UTF-8 text, before any work."""
    from ..params import load_parameters
    from .checks import check_config_files

    params = load_parameters(config)
    check_config_files(params)
    return params
