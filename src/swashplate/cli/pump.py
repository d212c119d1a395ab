"""CLI command ``pump``: the per-chamber axial piston pump at a fixed swash angle."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .app import ConfigOpt, app, load_checked
from .checks import TRACE_SIGNALS, check_trace_memory
from .output import check_out_dir, staged_out

#: Trace columns written first (then every chamber pressure, then the other signals).
TRACE_HEAD = [
    "shaft_angle_rad",
    "swash_angle_deg",
    "delivery_flow_m3_s",
    "delivery_pressure_pa",
    "swash_moment_nm",
    "shaft_torque_nm",
]


@app.command("pump")
def pump_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder (trace.csv, summary.json, flow/pressure/moment/spectra.png).")],
    speed_rpm: Annotated[float | None, typer.Option(
        "--speed-rpm", help="Shaft speed (rpm; default: circuit section, its speed table if set).")] = None,
    pressure_mpa: Annotated[float | None, typer.Option(
        "--pressure-mpa", help="Working (delivery) pressure, absolute (MPa; default: circuit section).")] = None,
    angle_deg: Annotated[float, typer.Option("--angle-deg", help="Swash angle (deg); negative = over centre, line B delivers.")] = 18.0,
    duration_s: Annotated[float, typer.Option("--duration-s", help="Simulated time (s).")] = 0.2,
    config: ConfigOpt = None,
    method: Annotated[str, typer.Option("--method", help="Integrator: LSODA (default), BDF, Radau, or Rodas4 (compiled; compiles once per model, then cached).")] = "LSODA",
    rtol: Annotated[float, typer.Option("--rtol", help="Relative tolerance of the integrator.")] = 1e-6,
    sample_rate_hz: Annotated[float, typer.Option("--sample-rate-hz", help="Trace sample rate (Hz).")] = 20_000.0,
) -> None:
    """Simulate the 9-piston pump (per-chamber model, closed circuit A/B) at a fixed swash angle.

    Statistics are over whole revolutions after 2 settling revolutions. Moments: positive tends to increase
    the swash angle. Flow out of port A is positive; over centre (negative angle) line B delivers.
    """
    from ..experiments.pump import run_pump
    from ..experiments.registry import EXPERIMENTS
    from ..io import run_record, write_csv, write_json
    from ..report.pump_figures import render_pump_figures
    from ..solve import SolverOptions

    check_out_dir(out)
    params = load_checked(config)
    opts = SolverOptions(method=method, rtol=rtol, sample_rate_hz=sample_rate_hz)
    EXPERIMENTS["pump"].check_cli(params, speed_rpm=speed_rpm, pressure_mpa=pressure_mpa, angle_deg=angle_deg,
                                  duration_s=duration_s)  # the registry's ranges, before the simulation
    check_trace_memory(duration_s, sample_rate_hz, TRACE_SIGNALS)
    run = run_pump(params, speed_rpm=speed_rpm, pressure_mpa=pressure_mpa, angle_deg=angle_deg, duration_s=duration_s, options=opts)
    res = run.result
    chambers = [f"chamber_pressure_{i + 1}_pa" for i in range(run.model.z)]
    names = TRACE_HEAD + chambers + [n for n in res.signals if n not in TRACE_HEAD and n not in chambers]
    columns = res.columns(names)
    summary = dict(run.summary)
    summary.update(config=params.source, duration_s=duration_s)
    pngs = render_pump_figures(run)
    # everything computed: now write
    with staged_out(out) as d:  # only this command's files move into --out
        write_csv(d / "trace.csv", columns)
        res.to_mat(d / "trace.mat", names, {"config": params.source})
        write_json(d / "summary.json", summary, run_record(params, options=opts, stats=res.stats))
        from ..io import atomic_write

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
