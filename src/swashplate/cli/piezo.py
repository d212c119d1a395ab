"""CLI commands of the piezo actuator: ``piezo-experiment``, ``identify``, ``pso-compare``, ``piezo-control``.

Thin: parse, call :mod:`swashplate.experiments.piezo`, print a short summary, write outputs (everything is
computed first; every file is written to a temporary name and renamed into place).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..errors import ConfigError
from .app import ConfigOpt, app, load_checked
from .checks import check_seed, check_utf8
from .output import check_out_dir, check_out_file, staged_out

OutDirOpt = Annotated[Path, typer.Option("--out", help="Output folder (created if missing).")]
SeedOpt = Annotated[int, typer.Option("--seed", help="Random seed (PSO / noise).")]
MeasureOpt = Annotated[
    str | None,
    typer.Option("--measure", help="Fitness measure: nrmse_range (default), nrmse_std, rmse, nmae_range."),
]
ParticlesOpt = Annotated[int | None, typer.Option("--particles", help="Swarm size (default: [pso] n_particles).")]
IterOpt = Annotated[int | None, typer.Option("--iterations", help="Iterations (default: [pso] n_iterations).")]


def _out_dir(out: Path) -> Path:
    check_out_dir(out)
    return out


def _check_budget(particles, iterations):
    if particles is not None and particles < 2:
        raise ConfigError(f"--particles {particles}: need at least 2")
    if iterations is not None and iterations < 1:
        raise ConfigError(f"--iterations {iterations}: need at least 1")


def _check_measure(measure):
    from ..identify.bouc_wen_fit import fitness_definition

    if measure is not None:
        fitness_definition(measure)


@app.command("piezo-experiment")
def piezo_experiment_cmd(
    out: Annotated[Path, typer.Option("--out", help="CSV file to write (time_s, voltage_v, force_n).")],
    noise_n: Annotated[
        float | None, typer.Option("--noise-n", help="RMS force noise of the charge amplifier, N (default: config).")
    ] = None,
    seed: SeedOpt = 0,
    config: ConfigOpt = None,
) -> None:
    """Simulate the paper's identification test (1 Hz, 30 V amplitude, 30 V offset) from the Table 2 model."""
    from ..experiments.piezo import simulate_experiment
    from ..io import write_csv, write_mat

    if out.exists() and out.is_dir():
        raise ConfigError(f"--out {out}: is a folder; give a CSV file name such as piezo.csv")
    check_out_file(out)
    check_seed(seed)
    if noise_n is not None and not (noise_n >= 0 and noise_n < float("inf")):
        raise ConfigError(f"--noise-n {noise_n}: must be a finite number >= 0 N")
    p = load_checked(config)
    cols = simulate_experiment(p, noise_n=noise_n, seed=seed)
    ex = p.piezo_experiment
    sigma = ex.noise_n if noise_n is None else noise_n
    trace = {k: cols[k] for k in ("time_s", "voltage_v", "force_n")}
    write_csv(out, trace)
    mat = out.with_suffix(".mat") if out.suffix != ".mat" else out.with_name(out.name + ".mat")
    write_mat(mat, trace, info={"config": p.source, "seed": seed})
    typer.echo(
        f"wrote {out} (and {mat.name}): {cols['time_s'].size} samples at {ex.sample_rate_hz:g} Hz, {ex.periods} periods of "
        f"{ex.offset_v:g} + {ex.amplitude_v:g} sin(2 pi {ex.frequency_hz:g} t) V; force from Eq 17 (Table 2), "
        f"h = 0 at t = 0, charge-amplifier noise {sigma:g} N RMS (white, seed {seed})"
    )


def _data_record(path: Path) -> dict:
    """The measured data a fit used: path and sha256."""
    import hashlib

    return {"path": str(path.resolve()), "sha256": hashlib.sha256(path.read_bytes()).hexdigest()}


@app.command("identify")
def identify_cmd(
    data: Annotated[Path, typer.Argument(help="CSV with columns time_s, voltage_v, force_n (header required).")],
    out: OutDirOpt,
    algorithm: Annotated[str, typer.Option("--algorithm", help="improved (paper, Eqs 20-21) or standard.")] = "improved",
    seed: SeedOpt = 0,
    measure: MeasureOpt = None,
    particles: ParticlesOpt = None,
    iterations: IterOpt = None,
    config: ConfigOpt = None,
) -> None:
    """Identify the asymmetric Bouc-Wen model (Eq 17) by PSO; certify it with the exact reference fit."""
    from ..experiments.piezo import identify
    from ..identify.data import read_measurement
    from ..identify.pso import VARIANTS
    from ..io import run_record, write_json
    from ..report.piezo_figures import convergence_figure, loop_figure, save_figure

    if algorithm not in VARIANTS:
        raise ConfigError(f"--algorithm {algorithm!r}: allowed {', '.join(VARIANTS)}")
    check_seed(seed)
    _check_budget(particles, iterations)
    _check_measure(measure)
    out = _out_dir(out)
    check_utf8(data, "DATA")
    p = load_checked(config)
    meas = read_measurement(data)
    from tqdm import tqdm

    budget = iterations if iterations is not None else p.pso.n_iterations
    with tqdm(total=budget, desc=f"identify ({meas.voltage_v.size} samples)", unit="it", leave=False) as bar:
        res = identify(meas, p, algorithm, seed, measure, particles, iterations, progress=bar.update)
    arrays = res.pop("_arrays")
    fig_c = convergence_figure(arrays["history"], res["reference_fit"]["fitness"],
                               f"{algorithm} PSO, seed {seed}", res["fitness_definition"])
    fig_l = loop_figure(meas.voltage_v, meas.force_n, arrays["model_force_n"], arrays["reference_force_n"],
                        f"{meas.source}: measured vs identified")
    with staged_out(out) as d:  # only this command's files move into --out
        write_json(d / "identified.json", res, run_record(p, seed=seed, data=_data_record(data)))
        save_figure(fig_c, d / "convergence.png")
        save_figure(fig_l, d / "loop.png")
    prm = ", ".join(f"{k} = {v:.6g}" for k, v in res["params"].items())
    typer.echo(res["summary_line"])
    typer.echo(f"parameters ({res['result_from']}): {prm}; RMSE {res['rmse_n']:.4g} N; fitness = {res['fitness_definition']}")
    typer.echo(f"wrote {out}/identified.json, convergence.png, loop.png")


@app.command("pso-compare")
def pso_compare_cmd(
    data: Annotated[Path, typer.Argument(help="CSV with columns time_s, voltage_v, force_n (header required).")],
    out: OutDirOpt,
    seeds: Annotated[int, typer.Option("--seeds", help="Number of seeds per algorithm (0..N-1).")] = 30,
    measure: MeasureOpt = None,
    particles: ParticlesOpt = None,
    iterations: IterOpt = None,
    config: ConfigOpt = None,
) -> None:
    """Standard vs improved PSO on one record: same budget and bounds, many seeds (Fig. 5)."""
    import numpy as np
    from tqdm import tqdm

    from ..experiments.piezo import pso_compare
    from ..identify.data import read_measurement
    from ..io import run_record, write_csv, write_json
    from ..report.piezo_figures import comparison_figure, save_figure

    if seeds < 2:
        raise ConfigError(f"--seeds {seeds}: need at least 2 for a spread")
    _check_budget(particles, iterations)
    _check_measure(measure)
    out = _out_dir(out)
    check_utf8(data, "DATA")
    p = load_checked(config)
    meas = read_measurement(data)
    with tqdm(total=2 * seeds, desc="pso-compare", unit="run", leave=False) as bar:
        res = pso_compare(meas, p, seeds, measure, particles, iterations, progress=bar.update)
    curves = res.pop("_curves")
    fig = comparison_figure(curves, res["reference_fitness"], res["threshold"], res["fitness_definition"])
    cols = {"iteration": np.arange(next(iter(curves.values())).shape[1])}
    for name, c in curves.items():
        for s, row in enumerate(c):
            cols[f"{name}_seed{s}"] = row
    with staged_out(out) as d:  # only this command's files move into --out
        write_json(d / "comparison.json", res, run_record(p, seed=list(range(seeds)), data=_data_record(data)))
        write_csv(d / "curves.csv", cols)
        save_figure(fig, d / "comparison.png")
    typer.echo(res["fitness_definition"])
    typer.echo(f"reference fit fitness {res['reference_fitness']:.6g}; threshold {res['threshold']:.6g} ({res['threshold_definition']})")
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


@app.command("piezo-control")
def piezo_control_cmd(out: OutDirOpt, config: ConfigOpt = None) -> None:
    """Composite force control (Fig. 6): open loop / FF / PID / FF+PID, sine and step, nominal and mismatch."""
    from ..experiments.piezo import control_comparison
    from ..io import run_record, write_json
    from ..report.piezo_figures import control_figure, save_figure

    out = _out_dir(out)
    p = load_checked(config)
    res = control_comparison(p)
    fig = control_figure(res)
    res.pop("traces")
    with staged_out(out) as d:  # only this command's files move into --out
        write_json(d / "metrics.json", res, run_record(p))
        save_figure(fig, d / "control.png")
    for plant, d in res["metrics"].items():
        for ref, dd in d.items():
            row = "  ".join(f"{m} {v['rms_error_n']:.3g}/{v['peak_error_n']:.3g}" for m, v in dd.items())
            typer.echo(f"{plant:8s} {ref:4s} RMS/peak error (N): {row}")
    typer.echo(f"wrote {out}/metrics.json, control.png")
