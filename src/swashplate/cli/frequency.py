"""CLI commands of the valve-controlled baseline and the frequency response: ``valve-step``, ``bode`` (their
options, metrics and figures from the experiment registry)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .app import SolverFlags, load_checked, prepare, registry_command
from .output import check_out_dir, staged_out


@registry_command("valve_step", solver=10_000.0)
def valve_step_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder (trace.csv, metrics.json, step.png).")],
    *, options: dict, config, solver: SolverFlags
) -> None:
    """Simulate a swash-angle step of the valve-controlled baseline (paper Fig. 9) and write trace and metrics.

    Rise time 10-90 %, settling time to 2 % of the step, overshoot as a percentage of the step (python-control's
    step_info), as for 'swashplate step'.
    """
    from ..experiments.valve import VALVE_TRACE_COLUMNS
    from ..io import run_record, write_json
    from ..report.figures import save_figure

    params, exp, o, opts = prepare("valve_step", out, options, config, solver)
    run = exp.run_data(params, o, opts)
    m = exp.metrics_of(run, o)
    res = run.result
    fig = exp.figure_of(run)
    columns = VALVE_TRACE_COLUMNS + [n for n in res.signals if n not in VALVE_TRACE_COLUMNS]
    metrics = {**m, "from_deg": o["from_deg"], "target_deg": o["target_deg"], "config": params.source,
               "solver": res.stats.as_dict()}
    with staged_out(out) as d:  # only this command's files move into --out
        res.to_csv(d / "trace.csv", columns)
        res.to_mat(d / "trace.mat", columns, {"config": params.source})
        write_json(d / "metrics.json", metrics, run_record(params, options=opts, stats=res.stats))
        save_figure(fig, d / "step.png", ("png",))
    typer.echo(
        f"valve step {o['from_deg']:g} -> {o['target_deg']:g} deg: rise {m['rise_time_s'] * 1e3:.1f} ms, settling "
        f"{m['settling_time_s'] * 1e3:.1f} ms, overshoot {m['overshoot_pct']:.2f} %, steady-state error "
        f"{m['steady_state_error_deg']:.4f} deg, peak spool {m['peak_spool_opening']:.2f}, peak rate "
        f"{m['peak_rate_deg_s']:.0f} deg/s"
    )
    typer.echo(f"wrote {out}/trace.csv, trace.mat, metrics.json, step.png")


@registry_command("bode", solver=True)
def bode_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder (bode.csv, metrics.json, bode.png, bode.svg).")],
    *, options: dict, config, solver: SolverFlags
) -> None:
    """Frequency response of the mechanisms (paper Fig. 10): linearised, and sine-tested on the nonlinear model.

    (a) linearised at rest at --offset-deg: closed-loop Bode, -3 dB cutoff (re DC), gain and phase margins of the
    loop broken at the position controller's output. (b) sine tests offset + A sin(2 pi f t) for each amplitude:
    gain and phase of the fitted fundamental after the transient; cutoff interpolated at -3 dB. The large-signal
    cutoff is rate-limited, so every measured number carries its amplitude.
    """
    from ..experiments.frequency import bode_columns, bode_metrics
    from ..experiments.registry import EXPERIMENTS
    from ..io import run_record, write_csv, write_json
    from ..report.figures import save_figure

    exp = EXPERIMENTS["bode"]
    o = exp.check_cli(None, **options)  # the amplitudes, workers and grid before the output folder
    check_out_dir(out)
    params = load_checked(config)
    o = exp.check_cli(params, **o)
    opts = solver.options()
    run = exp.run_data(params, o, opts)
    exp.metrics_of(run, o)
    metrics = bode_metrics(run)
    metrics["config"] = params.source
    fig = exp.figure_of(run)
    with staged_out(out) as d:  # only this command's files move into --out
        write_csv(d / "bode.csv", bode_columns(run))
        write_json(d / "metrics.json", metrics, run_record(params, options=opts))
        save_figure(fig, d / "bode.png", ("png", "svg"))

    def fmt(v, unit):
        return f"{v:.2f} {unit}" if v is not None else "n/a"

    for m, e in metrics["mechanisms"].items():
        lin = e["linear"]
        typer.echo(
            f"{m}: linearised at {o['offset_deg']:g} deg: cutoff {fmt(lin['cutoff_hz'], 'Hz')}, phase margin "
            f"{fmt(lin['phase_margin_deg'], 'deg')}, gain margin {fmt(lin['gain_margin_db'], 'dB')}"
        )
        for k, s in e["sine"].items():
            typer.echo(
                f"  sine {k}: cutoff {fmt(s['cutoff_hz'], 'Hz')} (slew-limit estimate "
                f"{s['slew_limited_cutoff_hz']:.2f} Hz at {s['rate_limit_deg_s']:.0f} deg/s), phase margin "
                f"{fmt(s['phase_margin_deg'], 'deg')}"
            )
    typer.echo(f"wrote {out}/bode.csv, metrics.json, bode.png, bode.svg")
