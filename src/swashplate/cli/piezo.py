"""CLI commands of the piezo actuator: ``piezo-experiment``, ``identify``, ``pso-compare``, ``piezo-control``.

Thin: the options, metrics and figures are the experiment registry's (swashplate.experiments.registry); parse,
run the registered experiment, print a short summary, write outputs (everything is computed first; every file is
written to a temporary name and renamed into place).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..errors import ConfigError
from .app import load_checked, registry_command
from .checks import check_utf8
from .output import check_out_dir, check_out_file, staged_out

OutDirOpt = Annotated[Path, typer.Option("--out", help="Output folder (created if missing).")]
DATA_HELP = {"data": "CSV with columns time_s, voltage_v, force_n (header required)."}


def _checked(experiment: str, options: dict):
    """The experiment and its options checked by the registry (seed, budget, measure...; the DATA argument as
    the registry's ``data`` path), before any file is read."""
    from ..experiments.registry import EXPERIMENTS

    exp = EXPERIMENTS[experiment]
    if "data" in options:
        options = {**options, "data": str(options["data"])}
    return exp, exp.check_cli(None, **options)


def _data_record(path: Path) -> dict:
    """The measured data a fit used: path and sha256."""
    import hashlib

    return {"path": str(path.resolve()), "sha256": hashlib.sha256(path.read_bytes()).hexdigest()}


@registry_command("piezo_experiment")
def piezo_experiment_cmd(
    out: Annotated[Path, typer.Option("--out", help="CSV file to write (time_s, voltage_v, force_n).")],
    *, options: dict, config
) -> None:
    """Simulate the paper's identification test (1 Hz, 30 V amplitude, 30 V offset) from the Table 2 model."""
    from ..io import write_csv, write_mat

    if out.exists() and out.is_dir():
        raise ConfigError(f"--out {out}: is a folder; give a CSV file name such as piezo.csv")
    exp, o = _checked("piezo_experiment", options)
    check_out_file(out)
    p = load_checked(config)
    data = exp.run_data(p, o, None)
    m = exp.metrics_of(data, o)
    cols, ex, seed = data["columns"], p.piezo_experiment, o["seed"]
    trace = {k: cols[k] for k in ("time_s", "voltage_v", "force_n")}
    write_csv(out, trace)
    mat = out.with_suffix(".mat") if out.suffix != ".mat" else out.with_name(out.name + ".mat")
    write_mat(mat, trace, info={"config": p.source, "seed": seed})
    typer.echo(
        f"wrote {out} (and {mat.name}): {m['samples']} samples at {ex.sample_rate_hz:g} Hz, {ex.periods} periods of "
        f"{ex.offset_v:g} + {ex.amplitude_v:g} sin(2 pi {ex.frequency_hz:g} t) V; force from Eq 17 (Table 2), "
        f"h = 0 at t = 0, charge-amplifier noise {m['noise_rms_n']:g} N RMS (white, seed {seed})"
    )


def _fit_record(experiment: str, out: Path, options: dict, config, total, desc: str):
    """The shared part of ``identify`` and ``pso-compare``: flags, --out, the DATA record and the parameter file
    checked (in that order), the registered run with a progress bar of ``total(params, options)`` steps; returns
    ``(record path, params, options, data, metrics, figures)``."""
    from tqdm import tqdm

    from ..experiments import runners

    exp, o = _checked(experiment, options)
    check_out_dir(out)
    path = Path(o["data"])
    check_utf8(path, "DATA")
    p = load_checked(config)
    meas = runners.measurement(p, o)  # read and validated before the progress bar
    with tqdm(total=total(p, o), desc=f"{desc} ({meas.voltage_v.size} samples)", unit="it", leave=False) as bar:
        data = getattr(runners, f"run_{experiment}_case")(p, o, None, progress=bar.update, meas=meas)
    return path, p, o, data, exp.metrics_of(data, o), exp.figure_of(data)


@registry_command("identify", arguments=DATA_HELP)
def identify_cmd(out: OutDirOpt, *, options: dict, config) -> None:
    """Identify the asymmetric Bouc-Wen model (Eq 17) by PSO; certify it with the exact reference fit."""
    from ..io import run_record, write_json
    from ..report.piezo_figures import save_figure

    def budget(p, o):
        return o["iterations"] if o["iterations"] is not None else p.pso.n_iterations

    path, p, o, data, m, figs = _fit_record("identify", out, options, config, budget, "identify")
    res = {k: v for k, v in data["result"].items() if k != "_arrays"}
    with staged_out(out) as d:  # only this command's files move into --out
        write_json(d / "identified.json", res, run_record(p, seed=o["seed"], data=_data_record(path)))
        for stem, fig in figs.items():
            save_figure(fig, d / f"{stem}.png")
    prm = ", ".join(f"{k} = {v:.6g}" for k, v in res["params"].items())
    typer.echo(res["summary_line"])
    typer.echo(f"parameters ({res['result_from']}): {prm}; RMSE {m['rmse_n']:.4g} N; fitness = {res['fitness_definition']}")
    typer.echo(f"wrote {out}/identified.json, {', '.join(f'{s}.png' for s in figs)}")


@registry_command("pso_compare", arguments=DATA_HELP)
def pso_compare_cmd(out: OutDirOpt, *, options: dict, config) -> None:
    """Standard vs improved PSO on one record: same budget and bounds, many seeds (Fig. 5)."""
    import numpy as np

    from ..io import run_record, write_csv, write_json
    from ..report.piezo_figures import save_figure

    path, p, o, data, m, fig = _fit_record("pso_compare", out, options, config, lambda p, o: 2 * o["seeds"],
                                           "pso-compare")
    seeds = o["seeds"]
    res = {k: v for k, v in data["result"].items() if k != "_curves"}
    curves = data["result"]["_curves"]
    cols = {"iteration": np.arange(next(iter(curves.values())).shape[1])}
    for name, c in curves.items():
        for s, row in enumerate(c):
            cols[f"{name}_seed{s}"] = row
    with staged_out(out) as d:  # only this command's files move into --out
        write_json(d / "comparison.json", res, run_record(p, seed=list(range(seeds)), data=_data_record(path)))
        write_csv(d / "curves.csv", cols)
        save_figure(fig, d / "comparison.png")
    typer.echo(res["fitness_definition"])
    typer.echo(f"reference fit fitness {m['reference_fitness']:.6g}; threshold {m['threshold']:.6g} "
               f"({res['threshold_definition']})")
    for name, v in res["variants"].items():
        f = v["final_fitness"]
        it = v["iterations_to_threshold"]
        typer.echo(
            f"{name:9s}: final fitness mean {f['mean']:.4g}, median {f['median']:.4g}, std {f['std']:.3g}, "
            f"range [{f['min']:.4g}, {f['max']:.4g}]; reached threshold {v['reached_threshold']}/{seeds}"
            + (f", median iterations {it['median']:.0f}" if it else "")
        )
    typer.echo(res["verdict"])
    typer.echo(f"wrote {out}/comparison.json, curves.csv, comparison.png")


@registry_command("piezo_control")
def piezo_control_cmd(out: OutDirOpt, *, options: dict, config) -> None:
    """Composite force control (Fig. 6): open loop / FF / PID / FF+PID, sine and step, nominal and mismatch."""
    from ..io import run_record, write_json
    from ..report.piezo_figures import save_figure

    exp, o = _checked("piezo_control", options)
    check_out_dir(out)
    p = load_checked(config)
    res = exp.run_data(p, o, None)
    exp.metrics_of(res, o)
    fig = exp.figure_of(res)
    res = {k: v for k, v in res.items() if k != "traces"}
    with staged_out(out) as d:  # only this command's files move into --out
        write_json(d / "metrics.json", res, run_record(p, seed=o["seed"]))
        save_figure(fig, d / "control.png")
    for plant, d in res["metrics"].items():
        for ref, dd in d.items():
            row = "  ".join(f"{m} {v['rms_error_n']:.3g}/{v['peak_error_n']:.3g}" for m, v in dd.items())
            typer.echo(f"{plant:8s} {ref:4s} RMS/peak error (N): {row}")
    typer.echo(f"wrote {out}/metrics.json, control.png")
