"""Fuzz table: malformed flags, parameter files and CSVs generated from the commands' signatures, the
parameter schema and the measurement format. Every case must give exit code 2, exactly one stderr line starting
``error:``, no traceback, and no file in ``--out`` (nor a staging folder beside it). Each error is raised before
any simulation, so the table runs in seconds."""

from __future__ import annotations

import dataclasses
import re
import types
import typing
from pathlib import Path

import numpy as np
import pytest

from swashplate.cli import _register_subcommands, app
from swashplate.params import default_parameters

_register_subcommands()

#: Commands whose --out is a folder (piezo-experiment writes a file; params has no --out).
DIR_OUT = ("step", "friction", "switching", "valve-step", "bode", "pump", "reproduce", "calibrate", "identify",
           "pso-compare", "piezo-control", "study", "tune")
#: Positional arguments the commands need, by command (placeholders filled per case).
POSITIONAL = {"identify": ["{data}"], "pso-compare": ["{data}"], "study": ["{spec}"]}


def _options(cmd_name: str) -> dict[str, type]:
    """flag -> base type (float, int, bool, str, Path) from the command's signature."""
    cb = next(c.callback for c in app.registered_commands if (c.name or c.callback.__name__) == cmd_name)
    out = {}
    for _, hint in typing.get_type_hints(cb, include_extras=True).items():
        if typing.get_origin(hint) is not typing.Annotated:
            continue
        base, info = typing.get_args(hint)[:2]
        decls = tuple(getattr(info, "param_decls", None) or ())
        first = getattr(info, "default", None)  # in Annotated, typer keeps the first flag name here
        if isinstance(first, str) and first.startswith("--"):
            decls = (first, *decls)
        if not decls:
            continue
        if isinstance(base, types.UnionType) or typing.get_origin(base) is typing.Union:
            base = next(a for a in typing.get_args(base) if a is not type(None))
        out[decls[0]] = base
    return out


COMMANDS = [c.name for c in app.registered_commands]


def _base(cmd: str) -> list[str]:
    args = [cmd, *POSITIONAL.get(cmd, [])]
    if cmd in DIR_OUT or cmd == "piezo-experiment":
        args += ["--out", "{out}" if cmd != "piezo-experiment" else "{out}/x.csv"]
    return args


def _cases():
    cases = []
    for cmd in COMMANDS:
        opts = _options(cmd)
        cases.append((f"{cmd}-unknown-flag", _base(cmd) + ["--no-such-flag", "1"]))
        for flag, base in opts.items():
            if base in (float, int):
                cases.append((f"{cmd}{flag}-not-a-number", _base(cmd) + [flag, "abc"]))
            if base is int:
                cases.append((f"{cmd}{flag}-not-an-integer", _base(cmd) + [flag, "1.5"]))
            if base is bool and flag.startswith("--"):
                cases.append((f"{cmd}{flag}-given-a-value", _base(cmd) + [flag, "yes"]))
            if flag == "--seed":
                cases.append((f"{cmd}-negative-seed", _base(cmd) + [flag, "-1"]))
            if flag == "--sample-rate-hz":
                cases.append((f"{cmd}-absurd-sample-rate", _base(cmd) + [flag, "1e9"]))
                cases.append((f"{cmd}-negative-sample-rate", _base(cmd) + [flag, "-5"]))
            if flag == "--config":
                cases.append((f"{cmd}-config-missing", _base(cmd) + [flag, "{tmp}/nope.toml"]))
                cases.append((f"{cmd}-config-not-toml", _base(cmd) + [flag, "{junk}"]))
        if cmd in DIR_OUT:
            args = [a if a != "{out}" else "{file}" for a in _base(cmd)]
            cases.append((f"{cmd}-out-is-a-file", args))
            args = [a if a != "{out}" else "{file}/sub" for a in _base(cmd)]
            cases.append((f"{cmd}-out-under-a-file", args))
    # experiment options out of their declared range (the registry), before any simulation
    for cmd, flag, value in (("step", "--target-deg", "25"), ("step", "--from-deg", "-90"),
                             ("step", "--duration-s", "0"), ("step", "--duration-s", "1e9"),
                             ("step", "--target-deg", "nan"), ("step", "--pre-roll-s", "-1"),
                             ("switching", "--target-deg", "18"), ("switching", "--from-deg", "40"),
                             ("switching", "--pressure-mpa", "0"), ("friction", "--target-deg", "inf"),
                             ("valve-step", "--duration-s", "-1"), ("pump", "--speed-rpm", "-1500"), ("pump", "--angle-deg", "45"),
                             ("bode", "--mechanism", "hydraulic"), ("bode", "--workers", "0"),
                             ("bode", "--amplitude-deg", "-1"), ("reproduce", "--only", "fig99"),
                             ("reproduce", "--pso-seeds", "1"), ("identify", "--algorithm", "magic"),
                             ("identify", "--particles", "1"), ("pso-compare", "--seeds", "1"),
                             ("calibrate", "--workers", "0"), ("tune", "--experiment", "pump")):
        cases.append((f"{cmd}{flag}={value}", _base(cmd) + [flag, value]))
    cases.append(("step-speed-without-pump", _base("step") + ["--speed-rpm", "1000"]))
    cases.append(("step-no-move", _base("step") + ["--from-deg", "5", "--target-deg", "5"]))
    cases.append(("switching-no-move", _base("switching") + ["--from-deg", "-5", "--target-deg", "-5"]))
    # parameter files generated from the schema: fields of every section given a wrong type
    params = default_parameters()
    config_cmds = ["params", "step", "pump", "valve-step", "switching", "friction", "bode", "piezo-control"]
    k = 0
    for sec in dataclasses.fields(params):
        section = getattr(params, sec.name)
        if not dataclasses.is_dataclass(section):
            continue
        for f in dataclasses.fields(section)[::2]:  # every other field of every section: the table stays fast
            value = getattr(section, f.name)
            bad = '"oops"' if isinstance(value, int | float) and not isinstance(value, bool) else "[1, 2]"
            cmd = config_cmds[k % len(config_cmds)]
            k += 1
            base = _base(cmd) if cmd != "params" else ["params"]
            cases.append((f"config-{sec.name}.{f.name}-wrong-type-{cmd}",
                          base + ["--config", f"{{cfg:{sec.name}.{f.name}={bad}}}"]))
    for sec, field, value in (("motor", "rotor_inertia_kg_m2", "nan"), ("motor", "resistance_ohm", "-1.5"),
                              ("ball_screw", "lead_m", "0.0"), ("pump", "piston_count", "0"),
                              ("fluid", "density_kg_m3", "inf"), ("swash_plate", "lever_m", "-0.1"),
                              ("motor", "no_such_key", "1.0")):
        cases.append((f"config-{sec}.{field}={value}", _base("step") + ["--config", f"{{cfg:{sec}.{field}={value}}}"]))
    # measured data (identify, pso-compare) and a load table referenced by the config
    for kind in ("non_utf8", "missing_column", "nan", "overflow", "empty", "too_short", "numeric_header",
                 "time_backwards", "text_cell", "missing_file"):
        for cmd in ("identify", "pso-compare"):
            cases.append((f"{cmd}-csv-{kind}", [a.replace("{data}", f"{{csv:{kind}}}") for a in _base(cmd)]))
    cases.append(("step-load-table-non-utf8", _base("step") + ["--config", "{cfg:load_table_non_utf8}"]))
    cases.append(("study-spec-unknown-metric", [a.replace("{spec}", "{spec:unknown_metric}") for a in _base("study")]))
    cases.append(("study-spec-missing", [a.replace("{spec}", "{tmp}/none.toml") for a in _base("study")]))
    return cases


CASES = _cases()


def test_the_table_is_large_and_covers_every_command():
    assert len(CASES) >= 100
    assert {c[1][0] for c in CASES} >= set(COMMANDS)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("fuzz_inputs")
    from swashplate.params import dump_template

    dump_template(d / "template.toml")
    t = np.arange(400) / 400.0
    v = 30 + 30 * np.sin(2 * np.pi * t)
    f = 10 * v
    rows = "\n".join(f"{a},{b},{c}" for a, b, c in zip(t, v, f, strict=True))
    good = "time_s,voltage_v,force_n\n" + rows + "\n"
    csvs = {
        "non_utf8": good.replace("force_n", "force_\udcff").encode("utf-8", "surrogateescape"),
        "missing_column": good.replace("force_n", "force").encode(),
        "nan": good.replace("\n0.5,", "\nnan,", 1).encode(),
        "overflow": ("time_s,voltage_v,force_n\n" + "\n".join(f"{a},{b * 1e200},{c}" for a, b, c in
                                                              zip(t, v, f, strict=True)) + "\n").encode(),
        "empty": b"",
        "too_short": ("time_s,voltage_v,force_n\n" + "\n".join(rows.splitlines()[:50]) + "\n").encode(),
        "numeric_header": rows.encode(),
        "time_backwards": good.replace("\n0.5,", "\n0.1,", 1).encode(),
        "text_cell": good.replace("\n0.5,", "\nhalf,", 1).encode(),
    }
    for name, data in csvs.items():
        (d / f"{name}.csv").write_bytes(data)
    (d / "junk.toml").write_text("this is [not toml\n")
    (d / "load_non_utf8.csv").write_bytes(b"time_s,moment_nm\n0,1\n1,\xff\xfe\n")
    (d / "spec.toml").write_text('[study]\nexperiment = "step"\nmetrics = ["overshoot_percent"]\n'
                                 '[cases]\nmethod = "grid"\n[cases.parameters]\n"swash_plate.lever_m" = [0.09]\n')
    return d


def _set(text: str, section: str, field: str, value: str) -> str:
    """``field = value`` in ``[section]`` of a template (replaced, or added when the key is unknown)."""
    lines = text.splitlines()
    start = lines.index(f"[{section}]")
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("[")), len(lines))
    for i in range(start + 1, end):
        if re.match(rf"{field}\s*=", lines[i]):
            lines[i] = f"{field} = {value}"
            break
    else:
        lines.insert(start + 1, f"{field} = {value}")
    return "\n".join(lines) + "\n"


def _config(inputs: Path, what: str) -> Path:
    text = (inputs / "template.toml").read_text()
    out = inputs / f"cfg_{abs(hash(what))}.toml"
    if what == "load_table_non_utf8":
        text = _set(_set(text, "load", "kind", '"table"'), "load", "table_csv", f'"{inputs / "load_non_utf8.csv"}"')
    else:
        key, value = what.split("=", 1)
        section, field = key.split(".")
        text = _set(text, section, field, value)
    out.write_text(text)
    return out


def _fill(arg: str, inputs: Path, tmp: Path) -> str:
    if arg.startswith("{cfg:"):
        return str(_config(inputs, arg[5:-1]))
    if arg.startswith("{csv:"):
        kind = arg[5:-1]
        return str(inputs / f"{kind}.csv") if kind != "missing_file" else str(tmp / "absent.csv")
    if arg.startswith("{spec:"):
        return str(inputs / "spec.toml")
    return (arg.replace("{out}", str(tmp / "out")).replace("{file}", str(tmp / "afile"))
            .replace("{tmp}", str(tmp)).replace("{data}", str(inputs / "missing_column.csv"))
            .replace("{spec}", str(inputs / "spec.toml")).replace("{junk}", str(inputs / "junk.toml")))


@pytest.mark.parametrize("name, args", CASES, ids=[c[0] for c in CASES])
def test_malformed_input_is_one_error_line_exit_2_and_writes_nothing(name, args, inputs, tmp_path, run_cli):
    (tmp_path / "afile").write_text("user data")
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _, err = run_cli(*[_fill(a, inputs, tmp_path) for a in args])
    assert code == 2, (name, err)
    assert err.count("\n") == 1 and err.startswith("error: "), (name, err)
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == before, name
    assert (tmp_path / "afile").read_text() == "user data"
