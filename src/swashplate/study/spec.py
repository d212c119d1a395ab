"""Study specification: a TOML file naming a base configuration, an experiment, the metrics and the cases.

Example (every table but ``[study]`` and ``[cases]`` is optional)::

    [study]
    name = "lever and preload"            # free text, shown in the report
    experiment = "step"                   # an experiment of experiments/registry.py: step, switching, pump, ...
    base = "paper"                        # "paper" (the paper's example) or a parameter TOML, relative to this file
    metrics = ["overshoot_pct", "settling_time_s"]   # default: every metric of the experiment

    [experiment]                          # options of the experiment (defaults in study.experiments)
    target_deg = 18.0
    duration_s = 0.1

    [solver]                              # method, rtol, atol_scale, sample_rate_hz, max_step_s
    rtol = 1e-6

    [cases]
    method = "grid"                       # grid | latin_hypercube | monte_carlo
    [cases.parameters]
    "swash_plate.lever_m" = [0.08, 0.10, 0.12]
    "double_nut.base_preload_n" = [400.0, 565.0, 800.0]

The swept names are ``section.field`` of the parameter file (validated through ``Parameters.replaced``) or
``experiment.<option>``. Per method, a parameter's entry is:

* ``grid``: a list of values; the cases are the Cartesian product in the order written;
* ``latin_hypercube`` (``n``, ``seed``): bounds ``[low, high]`` or ``{ low = , high = , scale = "log" }``;
* ``monte_carlo`` (``n``, ``seed``): ``{ distribution = "normal", mean = , std = }`` (``mean`` defaults to the
  base value; ``std_rel`` = std / mean instead of ``std``), ``{ distribution = "uniform", low = , high = }`` or
  ``{ distribution = "log_uniform", low = , high = }``.

Every problem is a one-line :class:`~swashplate.errors.ConfigError` naming the field. Each grid value (and each
bound, and each distribution's mean) is checked against its field's type and range here; the checks across
fields (e.g. static friction >= Coulomb friction) and draws that leave a field's range are applied when the case
runs (``Parameters.replaced``): such a case is recorded as failed with the message and the study goes on.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from .experiments import EXPERIMENTS, check_metrics, check_option, check_options, metric_names

__all__ = ["StudySpec", "Case", "load_spec", "parse_spec", "METHODS", "DISTRIBUTIONS"]

METHODS = ("grid", "latin_hypercube", "monte_carlo")
DISTRIBUTIONS = ("normal", "uniform", "log_uniform")
_SOLVER_KEYS = ("method", "rtol", "atol_scale", "sample_rate_hz", "max_step_s")
#: Largest number of cases one spec may describe (a typo guard: 10 values x 8 parameters is 1e8).
MAX_CASES = 1_000_000


@dataclass(frozen=True)
class Case:
    """One independent simulation: the swept values (``inputs``), everything else from the spec."""

    index: int
    key: str
    inputs: dict
    experiment: str
    options: dict
    solver: dict
    base: Any = field(repr=False, default=None)  # Parameters


@dataclass(frozen=True)
class StudySpec:
    name: str
    source: str
    experiment: str
    base_label: str
    base: Any = field(repr=False)  # Parameters
    options: dict
    solver: dict
    metrics: tuple[str, ...]
    method: str
    n: int | None
    seed: int | None
    parameters: dict  # name -> grid list / bounds dict / distribution dict (normalised)
    cases: tuple[Case, ...] = field(repr=False, default=())

    @property
    def swept(self) -> tuple[str, ...]:
        return tuple(self.parameters)

    def base_hash(self) -> str:
        return _hash(self.base.as_dict())


def _hash(obj) -> str:
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), default=_json_default)
    return hashlib.sha256(text.encode()).hexdigest()


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, tuple):
        return list(o)
    raise TypeError(type(o).__name__)


def case_key(base_hash: str, experiment: str, options: dict, solver: dict, inputs: dict) -> str:
    """Hash of everything that determines a case's result (not its index, not the metrics recorded)."""
    return _hash({"base": base_hash, "experiment": experiment, "options": options, "solver": solver,
                  "inputs": inputs})[:20]


def load_spec(path: str | os.PathLike) -> StudySpec:
    """Read and validate a study spec TOML file."""
    from ..io import read_toml

    path = Path(path)
    data = read_toml(path, "study spec")
    return parse_spec(data, source=str(path), base_dir=path.parent)


def _table(data: dict, name: str, required: bool) -> dict:
    if name not in data:
        if required:
            raise ConfigError(f"[{name}] is missing from the study spec")
        return {}
    if not isinstance(data[name], dict):
        raise ConfigError(f"[{name}] must be a table")
    return data[name]


def _check_keys(table: dict, where: str, allowed) -> None:
    for k in table:
        if k not in allowed:
            raise ConfigError(f"{where}.{k}: unknown key; allowed: {', '.join(allowed)}")


def _int(table: dict, key: str, where: str, lo: int, hi: int) -> int:
    if key not in table:
        raise ConfigError(f"{where}.{key} is missing (an integer in [{lo}, {hi}])")
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise ConfigError(f"{where}.{key} = {v!r}: must be an integer in [{lo}, {hi}]")
    return v


def _flatten_parameters(table: dict, sections) -> dict:
    """Accept both ``"section.field" = ...`` and unquoted ``section.field = ...`` (a nested table in TOML)."""
    out = {}
    for k, v in table.items():
        if "." not in k and (k in sections or k == "experiment") and isinstance(v, dict) and not (
                "distribution" in v or "low" in v):
            for f, fv in v.items():
                out[f"{k}.{f}"] = fv
        else:
            out[k] = v
    return out


def _finite(v, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise ConfigError(f"{where} = {v!r}: must be a finite number")
    return float(v)


def parse_spec(data: dict, source: str = "<dict>", base_dir: Path | None = None) -> StudySpec:
    """Validate a study spec (as read from TOML) and expand its cases."""
    from ..params import default_parameters, load_parameters
    from ..solve import SolverOptions
    from ..systems.models.circuit_network import check_circuit

    if not isinstance(data, dict):
        raise ConfigError(f"{source}: the top level must be a table")
    _check_keys(data, "spec", ("study", "experiment", "solver", "cases"))
    st = _table(data, "study", True)
    _check_keys(st, "study", ("name", "experiment", "base", "metrics"))
    if "experiment" not in st:
        raise ConfigError(f"study.experiment is missing; allowed: {', '.join(map(repr, EXPERIMENTS))}")
    experiment = st["experiment"]
    if experiment not in EXPERIMENTS:
        raise ConfigError(f"study.experiment = {experiment!r}: allowed {', '.join(map(repr, EXPERIMENTS))}")
    name = st.get("name", Path(source).stem)
    if not isinstance(name, str):
        raise ConfigError(f"study.name = {name!r}: must be a string")

    base_label = st.get("base", "paper")
    if not isinstance(base_label, str) or not base_label:
        raise ConfigError(f"study.base = {base_label!r}: must be \"paper\" or the path of a parameter TOML")
    if base_label == "paper":
        base = default_parameters()
    else:
        p = Path(base_label)
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        if not p.is_file():
            raise ConfigError(f"study.base = {base_label!r}: parameter file {p} not found (or use \"paper\")")
        base = load_parameters(p)
        check_circuit(base)
    max_angle = math.degrees(base.swash_plate.max_angle_rad)

    options = check_options(experiment, _table(data, "experiment", False), max_angle)

    solver = dict(_table(data, "solver", False))
    _check_keys(solver, "solver", _SOLVER_KEYS)
    SolverOptions(progress=False, **solver)  # validates (ConfigError names solver.<field>)

    metrics = check_metrics(experiment, st.get("metrics", list(metric_names(experiment, options))), options)

    cs = _table(data, "cases", True)
    _check_keys(cs, "cases", ("method", "n", "seed", "parameters"))
    method = cs.get("method")
    if method not in METHODS:
        raise ConfigError(f"cases.method = {method!r}: allowed {', '.join(map(repr, METHODS))}")
    raw = cs.get("parameters")
    if not isinstance(raw, dict) or not raw:
        raise ConfigError("[cases.parameters] is missing or empty: name at least one section.field to vary")
    raw = _flatten_parameters(raw, base.as_dict())
    n = seed = None
    if method != "grid":
        n = _int(cs, "n", "cases", 1, MAX_CASES)
        seed = _int(cs, "seed", "cases", 0, 2**63 - 1)
    elif "n" in cs or "seed" in cs:
        raise ConfigError("cases.n / cases.seed: a grid has neither (its cases are the product of the lists)")

    base_values = base.as_dict()
    parameters = {}
    for pname, entry in raw.items():
        where = f"cases.parameters.{pname}"
        section, _, fld = pname.partition(".")
        if section == "experiment":
            if fld not in EXPERIMENTS[experiment].option:
                raise ConfigError(f"{where}: experiment {experiment!r} has no option {fld!r}; allowed: "
                                  f"{', '.join(EXPERIMENTS[experiment].option)}")
            current = options[fld]
        else:
            if section not in base_values or fld not in base_values[section]:
                raise ConfigError(f"{where}: no such parameter (use section.field, e.g. swash_plate.lever_m)")
            current = base_values[section][fld]
        if method == "grid":
            parameters[pname] = _grid_entry(entry, where, pname, base, experiment, max_angle)
        else:
            if isinstance(current, bool) or not isinstance(current, float):
                raise ConfigError(f"{where}: {pname} is not a real number ({type(current).__name__}); "
                                  "sample it with cases.method = \"grid\"")
            if method == "latin_hypercube":
                parameters[pname] = _bounds_entry(entry, where)
            else:
                parameters[pname] = _distribution_entry(entry, where, current)
            for probe in _probe_values(parameters[pname]):
                _validate_value(pname, probe, f"{where} (value {probe:g})", base, experiment, max_angle)

    spec = StudySpec(name=name, source=source, experiment=experiment, base_label=base_label, base=base,
                     options=options, solver=solver, metrics=tuple(metrics), method=method, n=n, seed=seed,
                     parameters=parameters)
    cases = _expand(spec)
    return StudySpec(**{**spec.__dict__, "cases": cases})


def _validate_value(pname: str, value, where: str, base, experiment: str, max_angle: float):
    section, _, fld = pname.partition(".")
    if section == "experiment":
        return check_option(experiment, fld, value, where, max_angle)
    from ..params import SECTIONS
    from ..params._schema import build_section

    table = dict(base.as_dict()[section])
    table[fld] = value
    try:  # the field's own type and range; checks across fields run with the case (a failed case if violated)
        build_section(SECTIONS[section], table, section)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    return value


def _grid_entry(entry, where: str, pname: str, base, experiment: str, max_angle: float) -> list:
    if not isinstance(entry, list) or not entry:
        raise ConfigError(f"{where} = {entry!r}: a grid needs a non-empty list of values")
    out = []
    for i, v in enumerate(entry):
        if isinstance(v, float) and not math.isfinite(v):
            raise ConfigError(f"{where}[{i}] = {v!r}: must be finite")
        out.append(_validate_value(pname, v, f"{where}[{i}]", base, experiment, max_angle))
    if len({json.dumps(v) for v in out}) != len(out):
        raise ConfigError(f"{where} = {entry!r}: a value appears twice")
    return out


def _bounds_entry(entry, where: str) -> dict:
    if isinstance(entry, list):
        if len(entry) != 2:
            raise ConfigError(f"{where} = {entry!r}: Latin hypercube bounds are [low, high]")
        entry = {"low": entry[0], "high": entry[1]}
    if not isinstance(entry, dict):
        raise ConfigError(f"{where} = {entry!r}: give bounds [low, high] or {{ low = , high = , scale = \"log\" }}")
    _check_keys(entry, where, ("low", "high", "scale"))
    for k in ("low", "high"):
        if k not in entry:
            raise ConfigError(f"{where}.{k} is missing")
    lo, hi = _finite(entry["low"], f"{where}.low"), _finite(entry["high"], f"{where}.high")
    scale = entry.get("scale", "linear")
    if scale not in ("linear", "log"):
        raise ConfigError(f"{where}.scale = {scale!r}: allowed 'linear', 'log'")
    if not hi > lo:
        raise ConfigError(f"{where}: high = {hi:g} must exceed low = {lo:g}")
    if scale == "log" and lo <= 0:
        raise ConfigError(f"{where}.low = {lo:g}: a log scale needs low > 0")
    return {"low": lo, "high": hi, "scale": scale}


def _distribution_entry(entry, where: str, current: float) -> dict:
    if not isinstance(entry, dict) or "distribution" not in entry:
        raise ConfigError(f"{where} = {entry!r}: give {{ distribution = \"normal\"|\"uniform\"|\"log_uniform\", ... }}")
    dist = str(entry["distribution"]).replace("-", "_")
    if dist not in DISTRIBUTIONS:
        raise ConfigError(f"{where}.distribution = {entry['distribution']!r}: allowed "
                          f"{', '.join(map(repr, DISTRIBUTIONS))}")
    if dist == "normal":
        _check_keys(entry, where, ("distribution", "mean", "std", "std_rel"))
        mean = _finite(entry.get("mean", current), f"{where}.mean")
        if ("std" in entry) == ("std_rel" in entry):
            raise ConfigError(f"{where}: a normal distribution needs exactly one of std, std_rel")
        std = (_finite(entry["std"], f"{where}.std") if "std" in entry
               else abs(mean) * _finite(entry["std_rel"], f"{where}.std_rel"))
        if not std > 0:
            raise ConfigError(f"{where}: the standard deviation must be positive (got {std:g})")
        return {"distribution": "normal", "mean": mean, "std": std}
    _check_keys(entry, where, ("distribution", "low", "high"))
    for k in ("low", "high"):
        if k not in entry:
            raise ConfigError(f"{where}.{k} is missing ({dist} distribution)")
    lo, hi = _finite(entry["low"], f"{where}.low"), _finite(entry["high"], f"{where}.high")
    if not hi > lo:
        raise ConfigError(f"{where}: high = {hi:g} must exceed low = {lo:g}")
    if dist == "log_uniform" and lo <= 0:
        raise ConfigError(f"{where}.low = {lo:g}: a log-uniform distribution needs low > 0")
    return {"distribution": dist, "low": lo, "high": hi}


def _probe_values(entry: dict) -> list[float]:
    if "mean" in entry:
        return [entry["mean"]]
    return [entry["low"], entry["high"]]


def _draw(spec: StudySpec) -> list[dict]:
    rng = np.random.default_rng(spec.seed)
    n, names = spec.n, list(spec.parameters)
    cols = {}
    if spec.method == "latin_hypercube":
        for name in names:  # one stratified column per parameter, independently permuted
            u = (rng.permutation(n) + rng.random(n)) / n
            b = spec.parameters[name]
            if b["scale"] == "log":
                cols[name] = np.exp(np.log(b["low"]) + u * (np.log(b["high"]) - np.log(b["low"])))
            else:
                cols[name] = b["low"] + u * (b["high"] - b["low"])
    else:
        for name in names:
            d = spec.parameters[name]
            if d["distribution"] == "normal":
                cols[name] = rng.normal(d["mean"], d["std"], n)
            elif d["distribution"] == "uniform":
                cols[name] = rng.uniform(d["low"], d["high"], n)
            else:
                cols[name] = np.exp(rng.uniform(np.log(d["low"]), np.log(d["high"]), n))
    return [{name: float(cols[name][i]) for name in names} for i in range(n)]


def _expand(spec: StudySpec) -> tuple[Case, ...]:
    if spec.method == "grid":
        size = math.prod(len(v) for v in spec.parameters.values())
        if size > MAX_CASES:
            raise ConfigError(f"cases.parameters: the grid has {size} cases, more than {MAX_CASES}; use fewer values "
                              "or a latin_hypercube")
        names = list(spec.parameters)
        rows = [dict(zip(names, combo, strict=True)) for combo in itertools.product(*spec.parameters.values())]
    else:
        rows = _draw(spec)
    bh = spec.base_hash()
    cases = []
    for i, inputs in enumerate(rows):
        opts = dict(spec.options)
        for k, v in inputs.items():
            if k.startswith("experiment."):
                opts[k.partition(".")[2]] = v
        key = case_key(bh, spec.experiment, opts, spec.solver, inputs)
        cases.append(Case(index=i, key=key, inputs=inputs, experiment=spec.experiment, options=opts,
                          solver=spec.solver, base=spec.base))
    keys = {c.key for c in cases}
    if len(keys) != len(cases):  # only possible for repeated draws; keep the first of each
        seen: set[str] = set()
        cases = [c for c in cases if not (c.key in seen or seen.add(c.key))]
    return tuple(cases)
