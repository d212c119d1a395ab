"""The one experiment registry: every experiment declared once.

Two tables, read by every consumer (the CLI commands, ``reproduce``, ``study``, ``tune``):

* :data:`EXPERIMENTS`: experiments a user runs with options: ``step``, ``switching``, ``frequency``, ``pump``,
  ``friction``, ``valve_step``, ``bode``, ``piezo_experiment``, ``identify``, ``pso_compare``, ``piezo_control``.
  Each declares its options (:class:`Option`: name, type, SI unit, default, validation, help), its run
  function ``run(params, options, solver) -> data``, its metrics (:class:`Metric`: name, unit, meaning; the table
  is data, ``metrics.toml`` beside this module) and its figure function (in :mod:`swashplate.report`).
  :meth:`Experiment.metrics_of` takes the declared metrics out of the data and raises when the run does not
  produce one (a renamed metric is an error, never a NaN column). ``Experiment.command`` is the CLI command
  generated from it (:func:`swashplate.cli.app.registry_command`: its flags, help and defaults are the options).
* :data:`PAPER`: the paper's figures as ``swashplate reproduce`` runs them: a run function in
  :mod:`swashplate.experiments.paper` (data, tables, numbers, comparison rows), a figure function in
  :mod:`swashplate.report.paper_figures` and the summary numbers it declares.

Functions are named ``"module:function"`` and imported on use, so the registry imports neither the solver
nor matplotlib (study workers and the CLI's ``--help`` stay light).
"""

from __future__ import annotations

import importlib
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

from ..errors import ConfigError, SwashplateError

__all__ = ["Option", "Metric", "Experiment", "PaperExperiment", "EXPERIMENTS", "PAPER", "ReproSettings",
           "MetricMissingError", "METRIC_GROUPS", "metric_group", "metric_names", "check_option", "check_options",
           "check_metrics", "run_case"]


class MetricMissingError(SwashplateError):
    """A run did not produce a metric its experiment declares (a renamed or removed metric)."""


def _resolve(ref: str):
    mod, _, fn = ref.partition(":")
    return getattr(importlib.import_module(mod, __package__), fn)


@dataclass(frozen=True)
class Option:
    """One option of an experiment: type (float, int, bool, str or list of float), SI unit, default (None: from
    the parameter file), allowed range or choices, and a one-line description. ``flag`` is its CLI spelling (a
    bool is the pair ``--name/--no-name``)."""

    name: str
    kind: type
    default: Any
    doc: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    choices: tuple[str, ...] | None = None
    angle: bool = False  # a swash angle in deg: checked against swash_plate.max_angle_rad

    @property
    def flag(self) -> str:
        return "--" + self.name.replace("_", "-")

    @property
    def help(self) -> str:
        """The CLI help line: the description, its unit and where the default comes from (and the choices)."""
        text = self.doc[0].upper() + self.doc[1:] + "."
        if self.choices and not all(c in self.doc for c in self.choices):
            text += f" One of: {', '.join(self.choices)}."
        return text

    def check(self, value, where: str, max_angle_deg: float | None = None):
        """Validate ``value``; return it normalised (float for numbers). Raises a one-line ConfigError."""
        if self.kind is bool:
            if not isinstance(value, bool):
                raise ConfigError(f"{where} = {value!r}: must be true or false ({self.doc})")
            return value
        if self.kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(f"{where} = {value!r}: must be an integer ({self.doc})")
            self._number(where, value, max_angle_deg)
            return value
        if self.kind is str:
            if not isinstance(value, str) or (self.choices and value not in self.choices):
                raise ConfigError(f"{where} = {value!r}: allowed {', '.join(map(repr, self.choices or ()))}")
            return value
        if self.kind is list:
            if not isinstance(value, list):
                raise ConfigError(f"{where} = {value!r}: must be a list of numbers ({self.doc})")
            return [self._number(f"{where}[{i}]", v, max_angle_deg) for i, v in enumerate(value)]
        return self._number(where, value, max_angle_deg)

    def _number(self, where: str, value, max_angle_deg: float | None) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise ConfigError(f"{where} = {value!r}: must be a finite number ({self.doc})")
        given, value = value, float(value)  # bounds compared on the value as given (exact for big integers)
        if self.lo is not None and (given < self.lo or (self.lo_open and given == self.lo)):
            raise ConfigError(f"{where} = {given!r}: must be {'>' if self.lo_open else '>='} {self.lo:g} ({self.doc})")
        if self.hi is not None and given > self.hi:
            raise ConfigError(f"{where} = {given!r}: must be <= {self.hi if isinstance(self.hi, int) else f'{self.hi:g}'} "
                              f"({self.doc})")
        if self.angle and max_angle_deg is not None and abs(value) > max_angle_deg + 1e-9:
            raise ConfigError(f"{where} = {given!r}: must be within +-{max_angle_deg:.4g} deg "
                              "(swash_plate.max_angle_rad)")
        return value


@dataclass(frozen=True)
class Metric:
    name: str
    unit: str
    doc: str


def _metric_table() -> dict[str, tuple[Metric, ...]]:
    data = tomllib.loads(resources.files(__package__).joinpath("metrics.toml").read_text(encoding="utf-8"))
    return {group: tuple(Metric(name, *row) for name, row in rows.items()) for group, rows in data.items()}


#: group -> its metrics, from ``metrics.toml``.
METRIC_GROUPS: dict[str, tuple[Metric, ...]] = _metric_table()


def metric_group(*groups: str) -> tuple[Metric, ...]:
    """The metrics of ``groups`` of ``metrics.toml``, in order."""
    return tuple(m for g in groups for m in METRIC_GROUPS[g])


@dataclass(frozen=True)
class Experiment:
    """An experiment: options, ``run(params, options, solver) -> data``, metrics and a figure function."""

    name: str
    doc: str
    options: tuple[Option, ...]
    metrics: tuple[Metric, ...]
    run: str  # "module:function"
    source: str  # "module:function" of the data's metric dict: data -> dict
    figure: str | None = None  # "module:function" in swashplate.report: data -> figure (or {stem: figure})
    extra_metrics: str | None = None  # "module:function": options -> extra metric names (e.g. per sine frequency)
    command: str | None = None  # the CLI command generated from this declaration (None: none)

    @property
    def option(self) -> dict[str, Option]:
        return {o.name: o for o in self.options}

    def default(self, name: str):
        return self.option[name].default

    def metric_names(self, options: dict | None = None) -> tuple[str, ...]:
        extra = _resolve(self.extra_metrics)(options or {}) if self.extra_metrics else ()
        return tuple(m.name for m in self.metrics) + tuple(extra)

    def metrics_of(self, data, options: dict | None = None) -> dict:
        """The declared metrics of a run's data; a declared metric the run did not produce is an error."""
        produced = _resolve(self.source)(data)
        names = self.metric_names(options)
        missing = [n for n in names if n not in produced]
        if missing:
            raise MetricMissingError(
                f"experiment {self.name!r} produced no metric {missing[0]!r} (declared in "
                f"swashplate.experiments.registry; produced: {', '.join(produced)}): rename it in the registry too")
        return {n: produced[n] for n in names}

    def figure_of(self, data):
        if self.figure is None:
            raise ConfigError(f"experiment {self.name!r} has no figure")
        return _resolve(self.figure)(data)

    def run_data(self, params, options: dict, solver):
        """The run function's data for complete, checked ``options`` (see :func:`check_options`)."""
        return _resolve(self.run)(params, options, solver)

    def check_cli(self, params=None, **values) -> dict:
        """Validate CLI values by option name (errors name the flag); returns them normalised."""
        gmax = math.degrees(params.swash_plate.max_angle_rad) if params is not None else None
        opts = self.option
        return {k: (v if v is None else opts[k].check(v, opts[k].flag, gmax)) for k, v in values.items()}


@dataclass(frozen=True)
class ReproSettings:
    """Settings shared by the paper's experiments: the random seed and the PSO comparison's number of seeds."""

    seed: int = 0
    pso_seeds: int = 10


@dataclass(frozen=True)
class PaperExperiment:
    """One part of ``swashplate reproduce``: run (data, tables, numbers, rows), figures (in report/), and the
    summary numbers it declares (each must be produced)."""

    name: str
    title: str
    run: str  # "module:function": (params, ReproSettings) -> ExperimentOutput
    figures: str  # "module:function": ExperimentOutput.data -> {stem: figure}
    numbers: tuple[str, ...] = field(default=())
    #: Rough wall time with warm caches (s), a relative cost: ``reproduce``'s pool starts the longest first.
    cost_s: float = 1.0


_SPEED = Option("speed_rpm", float, None, "pump shaft speed, rpm (default: circuit.shaft_speed_rad_s, its speed "
                "table if set)", "rpm", lo=0, lo_open=True)
_PRESSURE = Option("pressure_mpa", float, None, "working (delivery) pressure, absolute, MPa (default: "
                   "circuit.delivery_pressure_pa)", "MPa", lo=0, lo_open=True)
_PRE_ROLL = Option("pre_roll_s", float, 0.04, "time the pump runs before the step (s)", "s", lo=0, hi=10)
_DURATION = dict(kind=float, unit="s", lo=0, hi=100, lo_open=True)


def _step_request(duration_s: float) -> tuple[Option, ...]:
    """Target, start (at rest) and duration of a step from rest."""
    return (Option("target_deg", float, 18.0, "target swash angle (deg)", "deg", angle=True),
            Option("from_deg", float, 0.0, "initial swash angle, at rest (deg)", "deg", angle=True),
            Option(name="duration_s", default=duration_s, doc="simulated time after the step (s)", **_DURATION))


_SEED = Option("seed", int, 0, "random seed (PSO, noise)", lo=0, hi=2**63 - 1)
_MEASURE = Option("measure", str, None, "fitness measure (default: pso.measure)",
                  choices=("nrmse_range", "nrmse_std", "rmse", "nmae_range"))
_PARTICLES = Option("particles", int, None, "swarm size (default: pso.n_particles)", lo=2)
_ITERATIONS = Option("iterations", int, None, "PSO iterations (default: pso.n_iterations)", lo=1)
_DATA = Option("data", str, "", "CSV record with columns time_s, voltage_v, force_n (empty: simulate the paper's "
               "test)")

_RUNNERS = ".runners"
EXPERIMENTS: dict[str, Experiment] = {e.name: e for e in (
    Experiment(
        "step", "swash-angle step of the electromechanical mechanism (paper Fig. 9)",
        (
            *_step_request(0.2),
            Option("friction", bool, True, "LuGre nut friction"),
            Option("pump", bool, False, "drive the per-chamber 9-piston pump: its moment is the load (one simulation)"),
            _SPEED, _PRESSURE, _PRE_ROLL,
            Option("pump_model", str, "chambers", "'chambers' (per-chamber, in the same simulation) or 'lumped' "
                   "(mean moment + ripple fitted to a per-chamber run)", choices=("chambers", "lumped")),
        ),
        metric_group("response", "drive", "step_only", "oscillation"),
        f"{_RUNNERS}:run_step_case", f"{_RUNNERS}:run_metrics", "..report.figures:step_figure", command="step",
    ),
    Experiment(
        "friction", "the same step with the LuGre nut friction on and off (paper Fig. 11)", _step_request(0.2),
        (), f"{_RUNNERS}:run_friction_case", f"{_RUNNERS}:friction_metrics", "..report.figures:friction_figure",
        f"{_RUNNERS}:friction_metric_names", command="friction",
    ),
    Experiment(
        "switching",
        "full-displacement switching against the pump, with or without stiffness compensation (Figs 12-13)",
        (
            Option("compensation", bool, True, "piezo stiffness compensation on"),
            Option("from_deg", float, 18.0, "initial swash angle (deg)", "deg", angle=True),
            Option("target_deg", float, -18.0, "target swash angle (deg)", "deg", angle=True),
            Option(name="duration_s", default=0.15, doc="simulated time after the switch (s)", **_DURATION),
            _SPEED, _PRESSURE, _PRE_ROLL,
        ),
        metric_group("response", "drive", "oscillation", "switching_only"),
        f"{_RUNNERS}:run_switching_case", f"{_RUNNERS}:run_metrics", "..report.figures:step_figure",
        command="switching",
    ),
    Experiment(
        "frequency",
        "linearised cutoff and loop margins, optionally a few sine tests of the nonlinear model (Fig. 10)",
        (
            Option("mechanism", str, "electromechanical", "mechanism", choices=("electromechanical", "valve")),
            Option("offset_deg", float, 9.0, "operating swash angle (deg)", "deg", angle=True),
            Option("sine_frequencies_hz", list, [], "frequencies of the sine tests (Hz; empty: linear only)", "Hz",
                   lo=0, hi=1000, lo_open=True),
            Option("amplitude_deg", float, 1.0, "sine-test amplitude (deg)", "deg", lo=0, hi=40, lo_open=True),
        ),
        metric_group("frequency"),
        f"{_RUNNERS}:run_frequency_case", f"{_RUNNERS}:dict_metrics", None, f"{_RUNNERS}:frequency_extra",
    ),
    Experiment(
        "pump", "the per-chamber pump at a fixed swash angle, speed and pressure (summary over whole revolutions)",
        (
            _SPEED, _PRESSURE,
            Option("angle_deg", float, 18.0, "swash angle (deg); negative = over centre, line B delivers", "deg",
                   angle=True),
            Option(name="duration_s", default=0.2, doc="simulated time (s)", **_DURATION),
        ),
        metric_group("pump"),
        f"{_RUNNERS}:run_pump_case", f"{_RUNNERS}:pump_metrics", "..report.pump_figures:pump_figures", command="pump",
    ),
    Experiment(
        "valve_step", "swash-angle step of the valve-controlled baseline (paper Fig. 9)",
        _step_request(0.5),
        metric_group("response", "valve_only"),
        f"{_RUNNERS}:run_valve_case", f"{_RUNNERS}:run_metrics", "..report.frequency_figures:valve_step_figure",
        command="valve-step",
    ),
    Experiment(
        "bode", "frequency response of the mechanisms, linearised and sine-tested on the nonlinear model (Fig. 10)",
        (
            Option("mechanism", str, "both", "mechanism(s) to test", choices=("electromechanical", "valve", "both")),
            Option("amplitude_deg", list, [0.25, 1.0, 9.0], "sine-test amplitudes (deg; repeat the flag or give a "
                   "comma list)", "deg", lo=0, hi=40, lo_open=True),
            Option("offset_deg", float, 9.0, "operating point / sine offset (deg)", "deg", angle=True),
            Option("f_min_hz", float, 0.5, "lowest test frequency (Hz)", "Hz", lo=0, lo_open=True, hi=1000),
            Option("f_max_hz", float, 60.0, "highest test frequency (Hz)", "Hz", lo=0, lo_open=True, hi=1000),
            Option("points", int, 14, "number of log-spaced test frequencies", lo=2, hi=200),
            Option("workers", int, 2, "parallel worker processes for the sine tests (1 inside a study)", lo=1,
                   hi=256),
        ),
        (), f"{_RUNNERS}:run_bode_case", f"{_RUNNERS}:bode_flat_metrics", "..report.frequency_figures:bode_figure",
        f"{_RUNNERS}:bode_metric_names", command="bode",
    ),
    Experiment(
        "piezo_experiment", "the paper's identification test from the Table 2 model ([piezo_experiment])",
        (Option("noise_n", float, None, "RMS force noise of the charge amplifier, N (default: "
                "piezo_experiment.noise_n)", "N", lo=0), _SEED),
        metric_group("piezo_experiment"), f"{_RUNNERS}:run_piezo_record", f"{_RUNNERS}:piezo_record_metrics",
        command="piezo-experiment",
    ),
    Experiment(
        "identify", "identify the asymmetric Bouc-Wen model (Eq 17) by PSO, certified by the exact reference fit",
        (_DATA, Option("algorithm", str, "improved", "PSO variant: improved (the paper's, Eqs 20-21) or standard",
                       choices=("improved", "standard")), _SEED, _MEASURE, _PARTICLES, _ITERATIONS),
        metric_group("identify"), f"{_RUNNERS}:run_identify_case", f"{_RUNNERS}:identify_metrics",
        "..report.piezo_figures:identify_figures", command="identify",
    ),
    Experiment(
        "pso_compare", "standard vs improved PSO on one record: same budget and bounds, many seeds (Fig. 5)",
        (_DATA, Option("seeds", int, 30, "number of seeds per algorithm (0..N-1)", lo=2, hi=10_000), _MEASURE,
         _PARTICLES, _ITERATIONS),
        metric_group("pso_compare"), f"{_RUNNERS}:run_pso_compare_case", f"{_RUNNERS}:pso_compare_metrics",
        "..report.piezo_figures:pso_compare_figure", command="pso-compare",
    ),
    Experiment(
        "piezo_control", "composite force control (Fig. 6): open loop / FF / PID / FF+PID, sine and step, nominal "
        "and mismatch", (_SEED,),
        (), f"{_RUNNERS}:run_piezo_control_case", f"{_RUNNERS}:piezo_control_metrics",
        "..report.piezo_figures:control_figure", f"{_RUNNERS}:piezo_control_metric_names", command="piezo-control",
    ),
)}

_PAPER = ".paper"
_FIGS = "..report.paper_figures"
#: In the report's order; the pool runs them longest first (``cost_s``), so it finishes early.
PAPER: dict[str, PaperExperiment] = {e.name: e for e in (
    PaperExperiment("bode_large", "Frequency response, full +-18 deg swing (Fig. 10)", f"{_PAPER}:exp_bode_large",
                    f"{_FIGS}:bode_figures", ("em_cutoff_hz", "valve_cutoff_hz"), cost_s=10),
    PaperExperiment("bode_small", "Frequency response, small signal (1 deg about 9 deg)", f"{_PAPER}:exp_bode_small",
                    f"{_FIGS}:bode_figures", ("em_phase_margin_deg", "valve_phase_margin_deg"), cost_s=9.5),
    PaperExperiment("hysteresis", "Piezo hysteresis identification (Figs 3-5, Table 2)", f"{_PAPER}:exp_hysteresis",
                    f"{_FIGS}:hysteresis_figures",
                    ("pso_fitness_improved", "pso_fitness_standard", "pso_fitness_reference", "pso_seeds"), cost_s=41),
    PaperExperiment("switching", "Full-displacement switching without / with stiffness compensation (Figs 12-13)",
                    f"{_PAPER}:exp_switching", f"{_FIGS}:switching_figures",
                    ("switching_overshoot_pct", "switching_overshoot_compensated_pct", "switching_settling_time_s",
                     "switching_settling_time_compensated_s", "switching_overshoot_paper_controller_pct",
                     "switching_overshoot_paper_controller_compensated_pct", "switching_unloaded_time_s",
                     "switching_unloaded_time_compensated_s", "switching_ripple_vibration_mdeg",
                     "switching_ripple_vibration_compensated_mdeg"), cost_s=15),
    PaperExperiment("step_comparison", "0 -> 18 deg step: electromechanical vs valve-controlled (Fig. 9)",
                    f"{_PAPER}:exp_step_comparison", f"{_FIGS}:step_comparison_figures",
                    ("em_response_time_s", "em_settling_time_s", "valve_response_time_s", "valve_settling_time_s",
                     "pump_mean_moment_nm"), cost_s=10),
    PaperExperiment("pump", "The 9-piston pump: flow, pressure, swash moment (paper section 5)", f"{_PAPER}:exp_pump",
                    f"{_FIGS}:pump_figures", cost_s=4),
    PaperExperiment("friction", "Step with and without friction (Fig. 11)", f"{_PAPER}:exp_friction",
                    f"{_FIGS}:friction_figures",
                    ("friction_overshoot_pct", "no_friction_overshoot_pct", "friction_excess_variation_deg",
                     "no_friction_excess_variation_deg"), cost_s=1.6),
    PaperExperiment("piezo_control", "Composite piezo force control (Fig. 6)", f"{_PAPER}:exp_piezo_control",
                    f"{_FIGS}:piezo_control_figures", cost_s=2),
)}


def experiment(name: str, where: str = "experiment") -> Experiment:
    if name not in EXPERIMENTS:
        raise ConfigError(f"{where} = {name!r}: allowed {', '.join(map(repr, EXPERIMENTS))}")
    return EXPERIMENTS[name]


def metric_names(name: str, options: dict) -> tuple[str, ...]:
    """Every metric the experiment records with these options."""
    return EXPERIMENTS[name].metric_names(options)


def check_metrics(name: str, metrics, options: dict, where: str = "study.metrics") -> tuple[str, ...]:
    """A requested list of metric names, checked against the registry before anything runs."""
    allowed = metric_names(name, options)
    if not isinstance(metrics, list) or not metrics or not all(isinstance(m, str) for m in metrics):
        raise ConfigError(f"{where} = {metrics!r}: must be a non-empty list of metric names")
    for m in metrics:
        if m not in allowed:
            raise ConfigError(f"{where}: {m!r} is not a metric of {name!r}; allowed: {', '.join(allowed)}")
    if len(set(metrics)) != len(metrics):
        raise ConfigError(f"{where}: {metrics!r} names a metric twice")
    return tuple(metrics)


def check_option(name: str, option: str, value, where: str, max_angle_deg: float | None = None):
    """Validate one option value of experiment ``name``; returns it normalised."""
    e = EXPERIMENTS[name]
    if option not in e.option:
        raise ConfigError(f"{where}: unknown option of experiment {name!r}; allowed: {', '.join(e.option)}")
    return e.option[option].check(value, where, max_angle_deg)


def check_options(name: str, table: dict, max_angle_deg: float | None = None) -> dict:
    """The complete option dict of experiment ``name``: defaults overridden by ``table`` (each validated)."""
    e = experiment(name, "study.experiment")
    out = {o.name: (list(o.default) if isinstance(o.default, list) else o.default) for o in e.options}
    for k, v in table.items():
        out[k] = check_option(name, k, v, f"experiment.{k}", max_angle_deg)
    return out


def _num(v) -> float | bool:
    if isinstance(v, bool):
        return v
    if v is None:
        return math.nan
    return float(v)


def run_case(name: str, params, options: dict, solver) -> dict:
    """Run one case of experiment ``name``: its declared metrics (numbers, NaN where undefined, booleans)."""
    e = EXPERIMENTS[name]
    data = _resolve(e.run)(params, options, solver)
    return {k: _num(v) for k, v in e.metrics_of(data, options).items()}
