"""CLI commands of the mechanism: ``params``, ``step``, ``friction``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from ..errors import ConfigError
from .app import (
    ConfigOpt,
    MethodOpt,
    RateOpt,
    RtolOpt,
    app,
    load_checked,
    registry_defaults,
    registry_option,
    solver_options,
)
from .checks import TRACE_SIGNALS, check_trace_memory
from .output import check_out_dir, check_out_file, staged_out

# options declared once, in the experiment registry (swashplate.experiments.registry)
StepTarget = registry_option("step", "target_deg")
StepFrom = registry_option("step", "from_deg")
StepDuration = registry_option("step", "duration_s")
StepSpeed = registry_option("step", "speed_rpm", "With --pump: ")
StepPressure = registry_option("step", "pressure_mpa", "With --pump: ")
StepPreRoll = registry_option("step", "pre_roll_s", "With --pump: ")
SwFrom = registry_option("switching", "from_deg")
SwTarget = registry_option("switching", "target_deg")
SwDuration = registry_option("switching", "duration_s")
SwSpeed = registry_option("switching", "speed_rpm")
SwPressure = registry_option("switching", "pressure_mpa")
STEP_DEFAULT = registry_defaults("step")
SWITCHING_DEFAULT = registry_defaults("switching")


@app.command("params")
def params_cmd(
    dump: Annotated[
        Path | None, typer.Option("--dump", help="Write the complete, commented parameter template to FILE.")
    ] = None,
    config: ConfigOpt = None,
) -> None:
    """Write the parameter template (--dump FILE), or validate a file (--config FILE) and print derived values."""
    from ..params import check_referenced_files, check_valve_baseline, dump_template

    if dump is not None:
        if dump.exists() and dump.is_dir():
            raise ConfigError(f"--dump {dump}: is a directory; give a file name such as my_pump.toml")
        check_out_file(dump, "--dump")
        dump_template(dump)
        typer.echo(f"wrote {dump} (the paper's example; every value tagged with its source)")
        return
    p = load_checked(config)
    files = check_referenced_files(p)
    from ..physics.ball_screw import (
        axial_shaft_stiffness,
        catalogue_nut_stiffness,
        disengagement_load,
        torsional_stiffness,
    )

    bs, dn = p.ball_screw, p.double_nut
    k1 = bs.lead_m / (2 * math.pi)
    b = bs.bearing_to_nut_at_centre_m
    k_th = torsional_stiffness(bs.shear_modulus_pa, bs.nominal_diameter_m, b)
    k_s = axial_shaft_stiffness(bs.youngs_modulus_pa, bs.root_diameter_m, b)
    pre = dn.base_preload_n + p.piezo_preload.force_n
    k_n = catalogue_nut_stiffness(dn.catalogue_rigidity_n_per_m, dn.dynamic_load_rating_n, pre)
    k_t = 1 / (k1**2 / k_th + 1 / k_s + 1 / k_n)
    m_eq = dn.nut_mass_kg + p.swash_plate.inertia_kg_m2 / p.swash_plate.lever_m**2
    j_refl = (p.motor.rotor_inertia_kg_m2 + bs.screw_inertia_kg_m2) / k1**2
    typer.echo(f"{p.source}: valid")
    for key, rows in files.items():
        typer.echo(f"  {key}: {rows} rows, columns as required")
    try:
        check_valve_baseline(p)
    except ConfigError as exc:
        typer.echo(f"  not usable for the valve-controlled baseline (valve-step, bode --mechanism valve): {exc}")
    typer.echo(f"  K1 = P_h/2pi              {k1 * 1e3:.4f} mm/rad")
    typer.echo(f"  K_theta (B = {b:g} m)      {k_th:.4g} N*m/rad  -> K1^2/K_theta = {k1**2 / k_th:.3g} m/N")
    typer.echo(f"  K_s                        {k_s / 1e6:.1f} N/um")
    typer.echo(f"  K_N at F_pre = {pre:g} N     {k_n / 1e6:.1f} N/um (one half unloads at {disengagement_load(pre):.0f} N)")
    typer.echo(f"  K_T (centre, zero load)    {k_t / 1e6:.1f} N/um")
    typer.echo(f"  nut-side mass m_eq         {m_eq:.3f} kg; rotor+screw reflected to the nut {j_refl:.1f} kg")


@app.command("step")
def step_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder (trace.csv, trace.mat, metrics.json, step.png).")],
    target_deg: StepTarget = STEP_DEFAULT["target_deg"],
    from_deg: StepFrom = STEP_DEFAULT["from_deg"],
    duration_s: StepDuration = STEP_DEFAULT["duration_s"],
    no_friction: Annotated[bool, typer.Option("--no-friction", help="Switch the LuGre nut friction off.")] = False,
    pump: Annotated[
        bool, typer.Option("--pump", help="Drive the per-chamber 9-piston pump: its moment is the load (one simulation).")
    ] = False,
    speed_rpm: StepSpeed = None,
    pressure_mpa: StepPressure = None,
    pre_roll_s: StepPreRoll = STEP_DEFAULT["pre_roll_s"],
    pump_model: Annotated[
        str, typer.Option("--pump-model", help="With --pump: 'chambers' (per-chamber, in the same simulation) or "
                                               "'lumped' (mean moment + ripple fitted to a per-chamber run).")
    ] = "chambers",
    config: ConfigOpt = None,
    method: MethodOpt = "LSODA",
    rtol: RtolOpt = 1e-6,
    sample_rate_hz: RateOpt = 10_000.0,
) -> None:
    """Simulate a swash-angle step of the electromechanical mechanism and write its trace and metrics.

    The step is applied at t = 0 to the mechanism at rest at --from-deg. Metrics come from python-control's
    step_info: rise time 10-90 %, settling time to 2 % of the step, overshoot as a percentage of the step.
    Without --pump the load is the [load] section's moment; with --pump it is the pump's own moment.
    """
    from ..experiments.registry import EXPERIMENTS
    from ..experiments.step import TRACE_COLUMNS, PumpLoad, check_step_request, run_step
    from ..io import run_record, write_json
    from ..report.figures import render_figure

    check_out_dir(out)
    params = load_checked(config)
    opts = solver_options(method, rtol, sample_rate_hz)
    if not pump and (speed_rpm is not None or pressure_mpa is not None):
        raise ConfigError("--speed-rpm / --pressure-mpa apply to the pump: add --pump")
    exp = EXPERIMENTS["step"]
    exp.check_cli(params, target_deg=target_deg, from_deg=from_deg, duration_s=duration_s, speed_rpm=speed_rpm,
                  pressure_mpa=pressure_mpa, pre_roll_s=pre_roll_s)
    check_step_request(params, target_deg, from_deg, duration_s)
    check_trace_memory(duration_s + (pre_roll_s if pump else 0.0), sample_rate_hz, TRACE_SIGNALS)
    run = run_step(
        params,
        target_deg=target_deg,
        from_deg=from_deg,
        duration_s=duration_s,
        friction=not no_friction,
        options=opts,
        pump=PumpLoad(speed_rpm, pressure_mpa, pre_roll_s, pump_model) if pump else None,
    )
    res = run.result
    png = render_figure(exp.figure_of(run))
    columns = TRACE_COLUMNS + [n for n in res.signals if n not in TRACE_COLUMNS]
    metrics = dict(run.metrics)
    metrics.update(
        from_deg=from_deg,
        target_deg=target_deg,
        friction=not no_friction,
        pump=pump,
        config=params.source,
        solver=res.stats.as_dict(),
    )
    with staged_out(out) as d:  # only this command's files move into --out
        res.to_csv(d / "trace.csv", columns)
        res.to_mat(d / "trace.mat", columns, {"config": params.source})
        operating = {"pump": pump, "pump_model": pump_model if pump else None, "speed_rpm": speed_rpm,
                     "pressure_mpa": pressure_mpa, "pre_roll_s": pre_roll_s if pump else None,
                     "circuit": params.as_dict()["circuit"] if pump else None}
        write_json(d / "metrics.json", metrics,
                   run_record(params, options=opts, stats=res.stats, operating_point=operating))
        from ..io import atomic_write

        with atomic_write(d / "step.png", "wb") as fh:
            fh.write(png)
    m = exp.metrics_of(run)
    typer.echo(
        f"step {from_deg:g} -> {target_deg:g} deg: rise {m['rise_time_s'] * 1e3:.1f} ms, settling "
        f"{m['settling_time_s'] * 1e3:.1f} ms, overshoot {m['overshoot_pct']:.2f} %, steady-state error "
        f"{m['steady_state_error_deg']:.4f} deg, peak current {m['peak_current_a']:.2f} A, peak speed "
        f"{m['peak_speed_rad_s']:.0f} rad/s"
    )
    typer.echo(
        f"solver {res.stats.method}: {res.stats.steps} steps, {res.stats.rhs_calls} RHS calls, "
        f"{res.stats.wall_time_s:.2f} s wall; wrote {out}/trace.csv, trace.mat, metrics.json, step.png"
    )


@app.command("friction")
def friction_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder (friction.png, friction.csv, metrics.json).")],
    target_deg: Annotated[float, typer.Option("--target-deg", help="Target swash angle (deg).")] = 18.0,
    from_deg: Annotated[float, typer.Option("--from-deg", help="Initial swash angle (deg).")] = 0.0,
    duration_s: Annotated[float, typer.Option("--duration-s", help="Simulated time (s).")] = 0.2,
    config: ConfigOpt = None,
    method: MethodOpt = "LSODA",
    rtol: RtolOpt = 1e-6,
    sample_rate_hz: RateOpt = 10_000.0,
) -> None:
    """The paper's Fig. 11: the same step with the LuGre nut friction on and off, and their metrics."""
    from ..experiments.step import friction_comparison
    from ..io import atomic_write, run_record, write_csv, write_json, write_mat
    from ..report.figures import friction_figure, render_figure

    check_out_dir(out)
    params = load_checked(config)
    opts = solver_options(method, rtol, sample_rate_hz)
    check_trace_memory(duration_s, sample_rate_hz, 2 * TRACE_SIGNALS)  # two runs
    runs = friction_comparison(
        params,
        target_deg=target_deg,
        from_deg=from_deg,
        duration_s=duration_s,
        options=opts,
    )
    png = render_figure(friction_figure(runs))
    t = runs["with_friction"].result.time_s
    cols, units = {"time_s": t}, {"time_s": "s"}
    for key, run in runs.items():
        for sig in ("swash_angle_deg", "drive_force_n", "motor_current_a", "friction_force_n"):
            cols[f"{sig}_{key}"] = run.result[sig]
            units[f"{sig}_{key}"] = run.result.units.get(sig, "")
    with staged_out(out) as d:  # only this command's files move into --out
        write_csv(d / "friction.csv", cols)
        write_mat(d / "friction.mat", cols, units, {"config": params.source})
        write_json(d / "metrics.json", {k: r.metrics for k, r in runs.items()},
                   run_record(params, options=opts, stats={k: r.result.stats for k, r in runs.items()}))
        with atomic_write(d / "friction.png", "wb") as fh:
            fh.write(png)
    for key, run in runs.items():
        m = run.metrics
        typer.echo(
            f"{key:17s}: overshoot {m['overshoot_pct']:.3f} %, settling {m['settling_time_s'] * 1e3:.1f} ms, "
            f"excess variation {m['excess_variation_deg']:.4f} deg"
        )
    typer.echo(f"wrote {out}/friction.png, friction.csv, metrics.json")


@app.command("switching")
def switching_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder (switching.png/svg, switching.csv, metrics.json).")],
    from_deg: SwFrom = SWITCHING_DEFAULT["from_deg"],
    target_deg: SwTarget = SWITCHING_DEFAULT["target_deg"],
    duration_s: SwDuration = SWITCHING_DEFAULT["duration_s"],
    speed_rpm: SwSpeed = None,
    pressure_mpa: SwPressure = None,
    config: ConfigOpt = None,
    method: MethodOpt = "LSODA",
    rtol: RtolOpt = 1e-6,
    sample_rate_hz: RateOpt = 10_000.0,
) -> None:
    """Paper Figs 12-13: full positive -> negative displacement switching against the pump's moment, without and
    with the piezo stiffness compensation (the piezo raising the double nut's preload in real time)."""
    from ..experiments.registry import EXPERIMENTS
    from ..experiments.switching import switching_comparison
    from ..io import run_record, write_csv, write_json, write_mat
    from ..report.figures import render_figure, switching_figure

    check_out_dir(out)
    params = load_checked(config)
    exp = EXPERIMENTS["switching"]
    exp.check_cli(params, from_deg=from_deg, target_deg=target_deg, duration_s=duration_s, speed_rpm=speed_rpm,
                  pressure_mpa=pressure_mpa)
    if from_deg == target_deg:
        raise ConfigError(f"--target-deg = {target_deg}: equals --from-deg; a switching needs two different angles")
    check_trace_memory(duration_s + SWITCHING_DEFAULT["pre_roll_s"], sample_rate_hz, 2 * TRACE_SIGNALS)  # two runs
    opts = solver_options(method, rtol, sample_rate_hz)
    runs = switching_comparison(
        params, from_deg=from_deg, target_deg=target_deg, duration_s=duration_s, speed_rpm=speed_rpm,
        pressure_mpa=pressure_mpa, options=opts,
    )
    fig = switching_figure(runs)
    blobs = {fmt: render_figure(fig, fmt) for fmt in ("png", "svg")}
    t = runs["with_compensation"].result.time_s
    cols = {"time_s": t, "command_deg": runs["with_compensation"].result["command_deg"]}
    units = {"time_s": "s", "command_deg": "deg"}
    for key, run in runs.items():
        for sig in ("swash_angle_deg", "nut_deflection_m", "stiffness_n_per_m", "preload_n", "drive_force_n",
                    "load_moment_nm", "piezo_voltage_v", "piezo_stack_force_n", "motor_current_a"):
            cols[f"{sig}_{key}"] = run.result[sig]
            units[f"{sig}_{key}"] = run.result.units.get(sig, "")
    with staged_out(out) as d:  # only this command's files move into --out
        write_csv(d / "switching.csv", cols)
        write_mat(d / "switching.mat", cols, units, {"config": params.source})
        operating = {"speed_rpm": speed_rpm, "pressure_mpa": pressure_mpa, "from_deg": from_deg,
                     "target_deg": target_deg, "duration_s": duration_s, "circuit": params.as_dict()["circuit"]}
        write_json(d / "metrics.json", {k: r.metrics for k, r in runs.items()},
                   run_record(params, options=opts, stats={k: r.result.stats for k, r in runs.items()},
                              operating_point=operating))
        from ..io import atomic_write

        for fmt, data in blobs.items():
            with atomic_write(d / f"switching.{fmt}", "wb") as fh:
                fh.write(data)
    for key, run in runs.items():
        m = exp.metrics_of(run)
        typer.echo(
            f"{key:21s}: overshoot {m['overshoot_pct']:.2f} %, settling {m['settling_time_s'] * 1e3:.1f} ms, "
            f"peak nut deflection {m['peak_nut_deflection_m'] * 1e6:.1f} um, min stiffness "
            f"{m['min_stiffness_n_per_m'] / 1e6:.0f} N/um, piezo {m['min_piezo_voltage_v']:.0f}..{m['max_piezo_voltage_v']:.0f} V"
            f" / {m['peak_piezo_force_n']:.0f} N"
        )
    typer.echo(f"wrote {out}/switching.png, switching.svg, switching.csv, metrics.json")
