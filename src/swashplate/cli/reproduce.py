"""CLI: ``swashplate reproduce`` — every experiment of the paper, its figures, data, summary and report."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..errors import ConfigError
from .app import ConfigOpt, SeedOpt, app, load_checked
from .checks import check_seed
from .output import check_out_dir, staged_out


@app.command("reproduce")
def reproduce_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder: one sub-folder per experiment, summary.json, "
                                                     "report.html.")],
    seed: SeedOpt = 0,
    pso_seeds: Annotated[int, typer.Option("--pso-seeds", help="Seeds per PSO variant in the comparison.")] = 10,
    workers: Annotated[int, typer.Option("--workers", help="Parallel processes (default: up to 2).")] = 0,
    only: Annotated[str, typer.Option("--only", help="Comma-separated experiment names (default: all).")] = "",
    calibrated: Annotated[bool, typer.Option("--calibrated/--no-calibrated",
                                             help="Also run the step, Bode and switching experiments on the "
                                                  "calibrated values (params/paper_calibrated.toml over the "
                                                  "config); their numbers go beside ours.")] = True,
    config: ConfigOpt = None,
) -> None:
    """Reproduce the paper: hysteresis identification (Figs 3-5, Table 2), piezo force control (Fig. 6), step
    comparison (Fig. 9), Bode plots (Fig. 10), friction on/off (Fig. 11), switching without and with stiffness
    compensation (Figs 12-13), and the pump's flow, pressure and moment. Writes each figure as PNG and SVG with
    its data as CSV, DIR/summary.json and a self-contained DIR/report.html. The same seed gives the same numbers.
    """
    from tqdm import tqdm

    from ..experiments.registry import PAPER as EXPERIMENTS
    from ..experiments.registry import ReproSettings
    from ..experiments.reproduce import differences, run_reproduction
    from ..io import run_record, write_csv, write_json, write_mat
    from ..report.html import build_report

    check_seed(seed)
    if workers < 0:
        raise ConfigError(f"--workers {workers}: must be >= 0 (0: up to 2)")
    check_out_dir(out)
    params = load_checked(config)
    if pso_seeds < 2:
        raise ConfigError(f"--pso-seeds = {pso_seeds}: need at least 2 to compare the algorithms")
    names = tuple(n.strip() for n in only.split(",") if n.strip())
    unknown = [n for n in names if n not in EXPERIMENTS]
    if unknown:
        raise ConfigError(f"--only {unknown[0]}: no such experiment; choose from {', '.join(EXPERIMENTS)}")
    settings = ReproSettings(seed=seed, pso_seeds=pso_seeds)
    from ..experiments.reproduce import CALIBRATED_EXPERIMENTS
    from ..params import apply_calibration

    cal = apply_calibration(params) if calibrated else None
    chosen = names or tuple(EXPERIMENTS)
    total = len(chosen) + (sum(n in CALIBRATED_EXPERIMENTS for n in chosen) if cal is not None else 0)
    with tqdm(total=total, desc="experiments", unit="exp") as bar:
        outputs, summary, wall = run_reproduction(
            params, settings, workers=workers or None, progress=lambda n: (bar.set_postfix_str(n), bar.update()),
            only=names or None, calibrated=cal,
        )
    record = run_record(params, seed=seed, pso_seeds=pso_seeds, experiments=list(names) or "all")
    page = build_report(outputs, summary, config=params.source, seed=seed, differences=differences(summary), wall_time_s=wall)
    # everything computed: stage the files beside DIR, then move only this command's files into it (nothing
    # else in DIR is touched, so '--out .' is safe)
    with staged_out(out) as tmp:
        for o in outputs:
            d = tmp / o.name
            d.mkdir()
            for stem, blobs in o.figures.items():
                for fmt, data in blobs.items():
                    (d / f"{stem}.{fmt}").write_bytes(data)
            for stem, cols in o.tables.items():
                write_csv(d / f"{stem}.csv", cols)
                write_mat(d / f"{stem}.mat", cols, info={"experiment": o.name, "config": params.source})
            write_json(d / "numbers.json", o.numbers, record)
        write_json(tmp / "summary.json", summary, record)
        (tmp / "report.html").write_text(page, encoding="utf-8")
    out = out.resolve()
    typer.echo(f"reproduced {len(outputs)} experiments in {wall:.0f} s; wrote {out}/report.html and summary.json")
    for k in ("em_response_time_s", "valve_response_time_s", "em_cutoff_hz", "valve_cutoff_hz",
              "switching_overshoot_pct", "switching_overshoot_compensated_pct", "pso_fitness_standard",
              "pso_fitness_improved"):
        v = summary.get(k)
        typer.echo(f"  {k:38s} {v:.4g}" if isinstance(v, float) else f"  {k:38s} {v}")
