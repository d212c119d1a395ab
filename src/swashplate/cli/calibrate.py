"""CLI: ``swashplate calibrate`` — fit the assumed values to the paper's reported results (rerunnable)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..errors import ConfigError
from .app import ConfigOpt, SeedOpt, app, load_checked
from .checks import check_seed
from .output import check_out_dir, staged_out


@app.command("calibrate")
def calibrate_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder: calibrated.toml, calibration.json, "
                                                     "convergence.png.")],
    particles: Annotated[int, typer.Option("--particles", help="PSO swarm size.")] = 8,
    iterations: Annotated[int, typer.Option("--iterations", help="PSO iterations.")] = 6,
    seed: SeedOpt = 0,
    workers: Annotated[int, typer.Option("--workers", help="Parallel processes for the swarm.")] = 2,
    skip_overshoot: Annotated[bool, typer.Option("--skip-overshoot", help="Skip the switching-overshoot reach "
                                                                           "study (8 switching runs).")] = False,
    config: ConfigOpt = None,
) -> None:
    """Fit the lever, the position-loop values and the valve design (all assumptions) within plausible bounds to
    the paper's 0.06 s step, 5.9 Hz and 2.65 Hz cutoffs, with the project's improved PSO; write the calibrated
    parameter file and the residuals. Also shows how close plausible stiffness values come to the paper's 31.8 %
    switching overshoot (they do not: see the report)."""
    import numpy as np
    from tqdm import tqdm

    from ..experiments.calibrate import CALIBRATED, STIFFNESS_BOX, TARGETS, apply, calibrate, overshoot_reach
    from ..experiments.paper import pump_mean_moment
    from ..io import atomic_write, run_record, write_json
    from ..params import template_with_values
    from ..report.figures import render_figure

    if particles < 2 or iterations < 1:
        raise ConfigError(f"--particles {particles} / --iterations {iterations}: need at least 2 particles, 1 iteration")
    check_seed(seed)
    if workers < 1:
        raise ConfigError(f"--workers {workers}: must be at least 1")
    check_out_dir(out)
    params = load_checked(config)
    moment = pump_mean_moment(params)
    with tqdm(total=iterations + 1, desc="calibrate (PSO iterations)", unit="it") as bar:
        fit = calibrate(params, moment_nm=moment, n_particles=particles, n_iterations=iterations, seed=seed,
                        workers=workers, progress=bar.update)
    calibrated = apply(params, fit["x"])
    values = {name: float(getattr(getattr(calibrated, name.split(".")[0]), name.split(".")[1]))
              for name, *_ in CALIBRATED}
    values["valve_cylinder.half_stroke_m"] = calibrated.valve_cylinder.half_stroke_m
    text = template_with_values(values, f"calibrated by 'swashplate calibrate --seed {seed}'")
    reach = None if skip_overshoot else overshoot_reach(params, workers=workers)
    b, a = fit["before"], fit["after"]
    report = {
        "targets": TARGETS,
        "moment_nm": moment,
        "calibrated": [{"name": n, "lower": lo, "upper": hi, "why_plausible": why, "before": float(x0), "after": float(x1),
                        "at_bound": bool(np.isclose(x1, lo, rtol=1e-3) or np.isclose(x1, hi, rtol=1e-3))}
                       for (n, lo, hi, why), x0, x1 in zip(CALIBRATED, fit["x_before"], fit["x"], strict=True)],
        "before": {"em_settling_time_s": b.em_settling_time_s, "em_gain_db_at_5_9_hz": b.em_gain_db_at_target,
                   "valve_gain_db_at_2_65_hz": b.valve_gain_db_at_target, "residuals": b.residuals()},
        "after": {"em_settling_time_s": a.em_settling_time_s, "em_gain_db_at_5_9_hz": a.em_gain_db_at_target,
                  "valve_gain_db_at_2_65_hz": a.valve_gain_db_at_target, "residuals": a.residuals()},
        "cost_definition": "sum of squared residuals: (T_settle - 0.06)/0.06, (G_em(5.9 Hz) + 3 dB)/3 dB, "
                           "(G_valve(2.65 Hz) + 3 dB)/3 dB; sine tests +-18 deg about 0 deg",
        "cost": fit["cost"], "history": fit["history"], "evaluations": fit["evaluations"],
        "settings": fit["settings"], "wall_time_s": fit["wall_time_s"],
        "switching_overshoot_reach": reach,
        "stiffness_box": [{"name": n, "lower": lo, "upper": hi, "why_plausible": w} for n, lo, hi, w in STIFFNESS_BOX],
    }
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.semilogy(fit["history"], marker="o")
    ax.set_xlabel("iteration")
    ax.set_ylabel("best cost")
    ax.set_title("calibration (improved PSO)")
    ax.grid(alpha=0.3)
    png = render_figure(fig)
    plt.close(fig)
    with staged_out(out) as d:  # only this command's files move into --out
        with atomic_write(d / "calibrated.toml", "w") as fh:
            fh.write(text)
        write_json(d / "calibration.json", report, run_record(params, seed=seed))
        with atomic_write(d / "convergence.png", "wb") as fh:
            fh.write(png)
    typer.echo(f"calibrated {len(CALIBRATED)} assumed values in {fit['wall_time_s']:.0f} s ({fit['evaluations']} runs)")
    for row in report["calibrated"]:
        flag = "  (at a bound)" if row["at_bound"] else ""
        typer.echo(f"  {row['name']:36s} {row['before']:.4g} -> {row['after']:.4g}{flag}")
    for label, ev in (("before", report["before"]), ("after", report["after"])):
        typer.echo(f"  {label:6s}: settling {ev['em_settling_time_s']:.3f} s (target 0.06), EM gain at 5.9 Hz "
                   f"{ev['em_gain_db_at_5_9_hz']:.2f} dB, valve gain at 2.65 Hz {ev['valve_gain_db_at_2_65_hz']:.2f} dB "
                   "(target -3 dB)")
    if reach:
        mx = reach["max"]
        typer.echo(f"  switching overshoot over the plausible stiffness box: at most {mx['overshoot_pct']:.2f} % "
                   f"(paper 31.8 %): not reachable through stiffness")
    typer.echo(f"wrote {out}/calibrated.toml, calibration.json, convergence.png")
