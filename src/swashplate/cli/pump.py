"""CLI command ``pump``: the per-chamber axial piston pump at a fixed swash angle."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .app import SolverFlags, prepare, registry_command
from .output import staged_out


def trace_head(model) -> list[str]:
    """Trace columns written first (then every chamber pressure, then the other signals)."""
    from ..systems.models.pump import line_signals

    return ["shaft_angle_rad", "swash_angle_deg", "port_a_flow_m3_s", line_signals(model)[0], "swash_moment_nm",
            "shaft_torque_nm"]


@registry_command("pump", solver=20_000.0)
def pump_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder (trace.csv, summary.json, flow/pressure/moment/spectra.png).")],
    *, options: dict, config, solver: SolverFlags
) -> None:
    """Simulate the 9-piston pump (per-chamber model, closed circuit A/B) at a fixed swash angle.

    Statistics are over whole revolutions after 2 settling revolutions. Moments: positive tends to increase
    the swash angle. Flow out of port A is positive; over centre (negative angle) line B delivers.
    """
    from ..io import atomic_write, run_record, write_csv, write_json
    from ..report.figures import render_figures

    params, exp, o, opts = prepare("pump", out, options, config, solver)  # the registry's ranges, before the run
    run = exp.run_data(params, o, opts)
    exp.metrics_of(run, o)
    res = run.result
    chambers = [f"chamber_pressure_{i + 1}_pa" for i in range(run.model.z)]
    head = trace_head(run.model)
    names = head + chambers + [n for n in res.signals if n not in head and n not in chambers]
    columns = res.columns(names)
    summary = {**run.summary, "config": params.source, "duration_s": o["duration_s"]}
    pngs = {f"{stem}.png": b["png"] for stem, b in render_figures(exp.figure_of(run), ("png",), dpi=110).items()}
    # everything computed: now write
    with staged_out(out) as d:  # only this command's files move into --out
        write_csv(d / "trace.csv", columns)
        res.to_mat(d / "trace.mat", names, {"config": params.source})
        write_json(d / "summary.json", summary, run_record(params, options=opts, stats=res.stats))
        for fname, data in pngs.items():
            with atomic_write(d / fname, "wb") as fh:
                fh.write(data)
    s = run.summary
    typer.echo(
        f"pump {s['swash_angle_deg']:g} deg, {s['shaft_speed_rpm']:g} rpm: flow {s['mean_flow_l_min']:.2f} L/min "
        f"(theory {s['theoretical_flow_l_min']:.2f}, eta_v {s['volumetric_efficiency'] or float('nan'):.4f}), ripple "
        f"{s['flow_ripple_pct'] or 0:.2f} % at {s['flow_ripple_fundamental_hz'] or 0:.1f} Hz; delivery "
        f"{s['mean_delivery_pressure_mpa']:.2f} MPa ({s['pressure_ripple_mpa']:.3f} MPa p-p); swash moment mean "
        f"{s['mean_swash_moment_nm']:.1f} N*m, ripple {s['swash_moment_ripple_nm']:.1f} N*m p-p; shaft torque "
        f"{s['mean_shaft_torque_nm']:.1f} N*m"
    )
    typer.echo(
        f"solver {res.stats.method}: {res.stats.steps} steps, {res.stats.wall_time_s:.2f} s wall; wrote "
        f"{out}/trace.csv, trace.mat, summary.json, {', '.join(pngs)}"
    )
