"""CLI commands of the valve-controlled baseline and the frequency response: ``valve-step``, ``bode``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from ..errors import ConfigError
from .app import ConfigOpt, MethodOpt, RtolOpt, app, load_checked
from .app import solver_options as _options
from .checks import TRACE_SIGNALS, check_trace_memory
from .output import check_out_dir, staged_out


@app.command("valve-step")
def valve_step_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder (trace.csv, metrics.json, step.png).")],
    target_deg: Annotated[float, typer.Option("--target-deg", help="Target swash angle (deg).")] = 18.0,
    from_deg: Annotated[float, typer.Option("--from-deg", help="Initial swash angle, at rest (deg).")] = 0.0,
    duration_s: Annotated[float, typer.Option("--duration-s", help="Simulated time (s).")] = 0.5,
    config: ConfigOpt = None,
    method: MethodOpt = "LSODA",
    rtol: RtolOpt = 1e-6,
    sample_rate_hz: Annotated[float, typer.Option("--sample-rate-hz", help="Trace sample rate (Hz).")] = 10_000.0,
) -> None:
    """Simulate a swash-angle step of the valve-controlled baseline (paper Fig. 9) and write trace and metrics.

    Rise time 10-90 %, settling time to 2 % of the step, overshoot as a percentage of the step (python-control's
    step_info), as for 'swashplate step'.
    """
    from ..experiments.valve import VALVE_TRACE_COLUMNS, run_valve_step
    from ..io import run_record, write_json
    from ..report.figures import save_figure
    from ..report.frequency_figures import valve_step_figure

    check_out_dir(out)
    params = load_checked(config)
    opts = _options(method, rtol, sample_rate_hz)
    check_trace_memory(duration_s, sample_rate_hz, TRACE_SIGNALS)
    run = run_valve_step(params, target_deg=target_deg, from_deg=from_deg, duration_s=duration_s, options=opts)
    res = run.result
    fig = valve_step_figure(run)
    columns = VALVE_TRACE_COLUMNS + [n for n in res.signals if n not in VALVE_TRACE_COLUMNS]
    metrics = dict(run.metrics)
    metrics.pop("peak_current_a", None)
    metrics.update(from_deg=from_deg, target_deg=target_deg, config=params.source, solver=res.stats.as_dict())
    with staged_out(out) as d:  # only this command's files move into --out
        res.to_csv(d / "trace.csv", columns)
        res.to_mat(d / "trace.mat", columns, {"config": params.source})
        write_json(d / "metrics.json", metrics, run_record(params, options=opts, stats=res.stats))
        save_figure(fig, d / "step.png", ("png",))
    m = run.metrics
    typer.echo(
        f"valve step {from_deg:g} -> {target_deg:g} deg: rise {m['rise_time_s'] * 1e3:.1f} ms, settling "
        f"{m['settling_time_s'] * 1e3:.1f} ms, overshoot {m['overshoot_pct']:.2f} %, steady-state error "
        f"{m['steady_state_error_deg']:.4f} deg, peak spool {m['peak_spool_opening']:.2f}, peak rate "
        f"{m['peak_rate_deg_s']:.0f} deg/s"
    )
    typer.echo(f"wrote {out}/trace.csv, trace.mat, metrics.json, step.png")


def _parse_amplitudes(values: list[str]) -> list[float]:
    amps: list[float] = []
    for v in values:
        for part in str(v).split(","):
            part = part.strip()
            if not part:
                continue
            try:
                a = float(part)
            except ValueError:
                raise ConfigError(f"--amplitude-deg {part!r}: not a number (give e.g. 0.25,1,9)") from None
            if not (math.isfinite(a) and a > 0):
                raise ConfigError(f"--amplitude-deg {part}: must be a positive number of degrees")
            amps.append(a)
    if not amps:
        raise ConfigError("--amplitude-deg: give at least one amplitude (e.g. 0.25,1,9)")
    return sorted(set(amps))


@app.command("bode")
def bode_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder (bode.csv, metrics.json, bode.png, bode.svg).")],
    mechanism: Annotated[
        str, typer.Option("--mechanism", help="electromechanical, valve or both.")
    ] = "both",
    amplitude_deg: Annotated[
        list[str] | None,
        typer.Option("--amplitude-deg", help="Sine-test amplitude(s) in deg: repeat the option or give a comma list."),
    ] = None,
    offset_deg: Annotated[float, typer.Option("--offset-deg", help="Operating point / sine offset (deg).")] = 9.0,
    f_min_hz: Annotated[float, typer.Option("--f-min-hz", help="Lowest test frequency (Hz).")] = 0.5,
    f_max_hz: Annotated[float, typer.Option("--f-max-hz", help="Highest test frequency (Hz).")] = 60.0,
    points: Annotated[int, typer.Option("--points", help="Number of log-spaced test frequencies.")] = 14,
    workers: Annotated[int, typer.Option("--workers", help="Parallel worker processes for the sine tests.")] = 2,
    config: ConfigOpt = None,
    method: MethodOpt = "LSODA",
    rtol: RtolOpt = 1e-6,
) -> None:
    """Frequency response of the mechanisms (paper Fig. 10): linearised, and sine-tested on the nonlinear model.

    (a) linearised at rest at --offset-deg: closed-loop Bode, -3 dB cutoff (re DC), gain and phase margins of the
    loop broken at the position controller's output. (b) sine tests offset + A sin(2 pi f t) for each amplitude:
    gain and phase of the fitted fundamental after the transient; cutoff interpolated at -3 dB. The large-signal
    cutoff is rate-limited, so every measured number carries its amplitude.
    """
    from ..experiments.frequency import bode_columns, bode_metrics, default_grid, run_bode
    from ..io import run_record, write_csv, write_json
    from ..report.figures import save_figure
    from ..report.frequency_figures import bode_figure

    if mechanism == "both":
        mechs = ("electromechanical", "valve")
    elif mechanism in ("electromechanical", "valve"):
        mechs = (mechanism,)
    else:
        raise ConfigError(f"--mechanism {mechanism!r}: allowed electromechanical, valve, both")
    if workers < 1:
        raise ConfigError(f"--workers {workers}: must be at least 1")
    amps = _parse_amplitudes(amplitude_deg or ["0.25,1,9"])
    check_out_dir(out)
    params = load_checked(config)
    freqs = default_grid(f_min_hz, f_max_hz, points)
    opts = _options(method, rtol)
    run = run_bode(
        params, mechanisms=mechs, amplitudes_deg=amps, offset_deg=offset_deg, freqs_hz=freqs,
        options=opts, workers=workers, progress=True,
    )
    metrics = bode_metrics(run)
    metrics["config"] = params.source
    fig = bode_figure(run)
    with staged_out(out) as d:  # only this command's files move into --out
        write_csv(d / "bode.csv", bode_columns(run))
        write_json(d / "metrics.json", metrics, run_record(params, options=opts))
        save_figure(fig, d / "bode.png", ("png", "svg"))

    def fmt(v, unit):
        return f"{v:.2f} {unit}" if v is not None else "n/a"

    for m, e in metrics["mechanisms"].items():
        lin = e["linear"]
        typer.echo(
            f"{m}: linearised at {offset_deg:g} deg: cutoff {fmt(lin['cutoff_hz'], 'Hz')}, phase margin "
            f"{fmt(lin['phase_margin_deg'], 'deg')}, gain margin {fmt(lin['gain_margin_db'], 'dB')}"
        )
        for k, s in e["sine"].items():
            typer.echo(
                f"  sine {k}: cutoff {fmt(s['cutoff_hz'], 'Hz')} (slew-limit estimate "
                f"{s['slew_limited_cutoff_hz']:.2f} Hz at {s['rate_limit_deg_s']:.0f} deg/s), phase margin "
                f"{fmt(s['phase_margin_deg'], 'deg')}"
            )
    typer.echo(f"wrote {out}/bode.csv, metrics.json, bode.png, bode.svg")
