"""CLI commands of design studies: ``study`` (sweeps, Latin hypercubes, Monte Carlo on Dask) and ``tune``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .app import ConfigOpt, app, load_checked
from .checks import check_seed
from .interrupt import keeps
from .output import check_out_dir

SchedulerOpt = Annotated[
    str | None,
    typer.Option("--scheduler", help="Address of an existing Dask scheduler, tcp://HOST:PORT (default: an embedded "
                                     "local cluster sized to the machine)."),
]
WorkersOpt = Annotated[
    int | None, typer.Option("--workers", help="Worker processes of the embedded cluster (default: one per core).")
]


def _check_out(out: Path) -> None:
    check_out_dir(out)  # not a file, no file among its parents, writable


@app.command("study")
def study_cmd(
    spec: Annotated[Path, typer.Argument(help="Study spec (TOML): base configuration, experiment, metrics, cases.")],
    out: Annotated[Path, typer.Option("--out", help="Output folder: results.csv/.parquet, cases.jsonl, report.html.")],
    scheduler: SchedulerOpt = None,
    workers: WorkersOpt = None,
    no_progress: Annotated[bool, typer.Option("--no-progress", help="No progress bar.")] = False,
) -> None:
    """Run a design study: every case of SPEC as an independent Dask task, each written as it completes.

    Re-running into the same --out skips the cases already done (an interrupted study resumes). A case whose
    simulation fails is recorded with its reason and the study goes on. Ends with DIR/report.html: each metric
    against each swept parameter, percentiles (and histograms for sampled studies) and standardised regression
    coefficients as the sensitivity measure.
    """
    from ..io import run_record, write_json
    from ..study import load_spec, run_study
    from ..study.analysis import write_report

    study = load_spec(spec)  # validated before anything is written
    _check_out(out)
    keeps(f"the cases finished so far are kept in {out}/cases.jsonl: the same command resumes the study")
    outcome = run_study(study, out, scheduler=scheduler, workers=workers, progress=not no_progress)
    summary = write_report(out, study, outcome.as_dict())
    write_json(out / "study.json", {"spec": str(spec), "experiment": study.experiment, "metrics": study.metrics,
                                    "method": study.method, "run": outcome.as_dict(),
                                    "ok": summary["ok"], "failed": summary["failed"], "lost": summary["lost"]},
               run_record(study.base, seed=study.seed, options=study.solver, spec=str(spec)))
    typer.echo(f"{study.name}: {outcome.total} cases ({outcome.skipped} already done, {outcome.computed} run now): "
               f"{summary['ok']} ok, {summary['failed']} failed, {summary['lost']} lost, "
               f"in {outcome.wall_time_s:.1f} s")
    typer.echo(f"wrote {out}/results.csv, results.parquet, cases.jsonl, analysis.json, report.html")


@app.command("tune")
def tune_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder: tuned.toml, tune.json, evaluations.jsonl.")],
    config: ConfigOpt = None,
    experiment: Annotated[
        str, typer.Option("--experiment", help="step (0 -> 18 deg, no pump; fast) or switching (+18 -> -18 deg "
                                               "against the pump, with stiffness compensation; the full model).")
    ] = "step",
    gain: Annotated[
        list[str] | None,
        typer.Option("--gain", help="A tuned parameter and its bounds, section.field=LOW:HIGH (repeatable; default: "
                                    "the position/speed-loop gains, plus the compensation's for switching)."),
    ] = None,
    particles: Annotated[int, typer.Option("--particles", help="Swarm size.")] = 8,
    iterations: Annotated[int, typer.Option("--iterations", help="PSO iterations.")] = 6,
    seed: Annotated[int, typer.Option("--seed", help="Random seed of the swarm.")] = 0,
    duration_s: Annotated[
        float | None, typer.Option("--duration-s", help="Simulated time per case (default: 0.2 s step, 0.15 s "
                                                        "switching).")
    ] = None,
    scheduler: SchedulerOpt = None,
    workers: WorkersOpt = None,
) -> None:
    """Tune the controller (and compensation) gains with the improved PSO on the full model, swarm on Dask.

    Objective (smaller is better): settling time (2 % band, s) + 0.002 s per % overshoot + 0.001 s per deg of
    excess variation, and a penalty of 1 s + the trace length when the response does not settle within the trace;
    a failed simulation counts as infinite. Writes DIR/tuned.toml (the complete parameter file, the tuned lines
    tagged [T]), DIR/tune.json (before/after metrics and cost, the PSO history) and DIR/evaluations.jsonl.
    """
    from ..study.tune import TuneSettings, parse_gain, tune

    check_seed(seed)
    _check_out(out)
    params = load_checked(config)
    gains = dict(parse_gain(g) for g in gain) if gain else None
    settings = TuneSettings(experiment=experiment, particles=particles, iterations=iterations, seed=seed,
                            duration_s=duration_s, gains=gains)
    res = tune(params, settings, out, config_path=config, scheduler=scheduler, workers=workers)
    typer.echo(f"cost {res['cost_before']:.4g} -> {res['cost_after']:.4g} ({res['evaluations']} evaluations, "
               f"{res['wall_time_s']:.0f} s)")
    for name, g in res["gains"].items():
        typer.echo(f"  {name}: {g['before']:.4g} -> {g['after']:.4g}  (bounds {g['lower']:g} .. {g['upper']:g})")
    mb, ma = res["metrics_before"], res["metrics_after"]
    for m in ("settling_time_s", "overshoot_pct", "rise_time_s"):
        typer.echo(f"  {m}: {mb.get(m)} -> {ma.get(m)}")
    typer.echo(f"wrote {out}/tuned.toml, tune.json, evaluations.jsonl")
