"""The typer application and the options every command shares (config, solver)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import typer

from ..errors import ConfigError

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
    typer.Option("--method", help="Integrator: auto (default: the compiled Rodas4 with the model's composed "
                                   "Jacobian for every model with the per-chamber pump, the compiled ROS34PW2 for "
                                   "the other compiled models, else LSODA), LSODA, BDF, Radau, Rodas4 or ROS34PW2 "
                                   "(the compiled ones compile once per model, then load from a disk cache)."),
]
RtolOpt = Annotated[float, typer.Option("--rtol", help="Relative tolerance of the integrator.")]
RateOpt = Annotated[float, typer.Option("--sample-rate-hz", help="Rate at which the trace is sampled (Hz).")]
SeedOpt = Annotated[int, typer.Option("--seed", help="Random seed (PSO, noise of the simulated rig): the same seed "
                                                     "gives the same numbers.")]


def solver_options(method: str, rtol: float, sample_rate_hz: float = 10_000.0):
    """The solver options the commands' --method/--rtol/--sample-rate-hz describe (validated)."""
    from ..solve import SolverOptions

    return SolverOptions(method=method, rtol=rtol, sample_rate_hz=sample_rate_hz)


def registry_option(experiment: str, name: str, prefix: str = ""):
    """A command option declared by the experiment registry: its type, flag, and help (with unit and default).
    A bool is the flag pair ``--name/--no-name``; a list takes the flag repeated or a comma list (None: the
    registry's default, said in the help)."""
    from ..experiments.registry import EXPERIMENTS

    o = EXPERIMENTS[experiment].option[name]
    text = f"{prefix}{o.help[0].lower()}{o.help[1:]}" if prefix else o.help
    if o.kind is bool:
        return Annotated[bool, typer.Option(f"{o.flag}/--no-{o.flag[2:]}", help=text)]
    if o.kind is list:
        shown = ", ".join(f"{v:g}" for v in o.default)
        return Annotated[list[str] | None, typer.Option(o.flag, help=f"{text} [default: {shown}]")]
    kind = o.kind if o.default is not None else o.kind | None
    return Annotated[kind, typer.Option(o.flag, help=text)]


def _numbers(flag: str, values) -> list[float]:
    """A list option's values: each a number or a comma list of numbers."""
    out = []
    for v in values:
        for part in (p.strip() for p in str(v).split(",")):
            if part:
                try:
                    out.append(float(part))
                except ValueError:
                    raise ConfigError(f"{flag} {part!r}: not a number (give e.g. 0.25,1,9)") from None
    if not out:
        raise ConfigError(f"{flag}: give at least one number")
    return out


@dataclass(frozen=True)
class SolverFlags:
    """The solver flags of a generated command (--method, --rtol, --sample-rate-hz); :meth:`options` validates."""

    method: str
    rtol: float
    sample_rate_hz: float = 10_000.0

    def options(self):
        return solver_options(self.method, self.rtol, self.sample_rate_hz)


def registry_command(experiment: str, *, solver: float | bool = False, prefix: dict[str, str] | None = None,
                     skip: tuple[str, ...] = (), arguments: dict[str, str] | None = None):
    """Register the decorated function as the CLI command of registry experiment ``experiment`` (its name is
    ``Experiment.command``). The command's flags are the experiment's options, generated from the registry
    (:func:`registry_option`: flag, type, default, help with unit), after the function's own parameters (``--out``)
    and before ``--config`` and, with ``solver``, ``--method`` and ``--rtol`` (and ``--sample-rate-hz`` when
    ``solver`` is a number: the trace's default sample rate, Hz; a command that writes no trace gives True). ``skip`` leaves options out (the command fixes them), ``arguments`` makes options
    positional arguments (name -> help), ``prefix`` puts words before an option's help.

    The function is called with its own parameters and ``options`` (by name, unchecked: a list option's comma
    lists split; it checks them with ``Experiment.check_cli``), ``config`` and, with ``solver``, ``solver``
    (:class:`SolverFlags`)."""
    import functools
    import inspect

    from ..experiments.registry import EXPERIMENTS

    e = EXPERIMENTS[experiment]
    prefix, arguments = prefix or {}, arguments or {}
    kw = inspect.Parameter.KEYWORD_ONLY
    args = [inspect.Parameter(n, inspect.Parameter.POSITIONAL_OR_KEYWORD,
                              annotation=Annotated[Path, typer.Argument(help=h)]) for n, h in arguments.items()]
    generated = [inspect.Parameter(o.name, kw, annotation=registry_option(experiment, o.name, prefix.get(o.name, "")),
                                   default=None if o.kind is list else o.default)
                 for o in e.options if o.name not in skip and o.name not in arguments]
    common = [inspect.Parameter("config", kw, annotation=ConfigOpt, default=None)]
    if solver is not False:
        common += [inspect.Parameter("method", kw, annotation=MethodOpt, default="auto"),
                   inspect.Parameter("rtol", kw, annotation=RtolOpt, default=1e-6)]
    if solver is not True and solver is not False:
        common.append(inspect.Parameter("sample_rate_hz", kw, annotation=RateOpt, default=float(solver)))
    injected = ("options", "config", "solver")

    def decorate(fn):
        own = [p.replace(kind=kw) for p in inspect.signature(fn, eval_str=True).parameters.values()
               if p.name not in injected]
        params = [*args, *own, *generated, *common]

        @functools.wraps(fn)
        def command(**values):
            options = {o.name: values.pop(o.name) for o in e.options if o.name in values}
            for o in e.options:
                if o.kind is list and o.name in options:
                    options[o.name] = list(o.default) if options[o.name] is None else _numbers(o.flag, options[o.name])
            if solver is not False:
                values["solver"] = SolverFlags(values.pop("method"), values.pop("rtol"),
                                               *([values.pop("sample_rate_hz")] if "sample_rate_hz" in values else []))
            return fn(options=options, **values)

        command.__signature__ = inspect.Signature(params)
        command.__annotations__ = {p.name: p.annotation for p in params}
        del command.__wrapped__  # typer reads the generated signature, not fn's
        return app.command(e.command)(command)

    return decorate


def prepare(experiment: str, out, options: dict, config, solver: SolverFlags, check=None):
    """The start of a generated command, in this order: ``--out`` (a folder), the parameter file, the options (by
    the registry, then ``check(params, options)``: the command's own checks), the solver flags; nothing has run.
    Returns ``(params, experiment, checked options, SolverOptions)``."""
    from ..experiments.registry import EXPERIMENTS
    from .output import check_out_dir

    check_out_dir(out)
    params = load_checked(config)
    exp = EXPERIMENTS[experiment]
    o = exp.check_cli(params, **options)
    if check is not None:
        check(params, o)
    return params, exp, o, solver.options()


def load_checked(config):
    """The parameter file (validated), its circuit checked against the element declarations
    (:func:`~swashplate.systems.models.circuit_network.check_circuit`) and every CSV it references checked as UTF-8
    text, before any work: what every run command and ``swashplate params --config`` load a file with."""
    from ..params import load_parameters
    from ..systems.models.circuit_network import check_circuit
    from .checks import check_config_files

    params = load_parameters(config)
    check_circuit(params)
    check_config_files(params)
    return params
