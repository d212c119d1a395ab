"""CLI commands of the mechanism: ``params``, ``step``, ``friction``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..errors import ConfigError
from .app import (
    ConfigOpt,
    SolverFlags,
    app,
    load_checked,
    prepare,
    registry_command,
)
from .output import check_out_file, staged_out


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
    from ..physics.drivetrain import screw_conversion_factor

    bs, dn = p.ball_screw, p.double_nut
    k1 = screw_conversion_factor(bs.lead_m)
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


@registry_command("step", solver=10_000.0, prefix=dict.fromkeys(("speed_rpm", "pressure_mpa", "pre_roll_s", "pump_model"),
                                               "With --pump: "))
def step_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder (trace.csv, trace.mat, metrics.json, step.png).")],
    *, options: dict, config, solver: SolverFlags
) -> None:
    """Simulate a swash-angle step of the electromechanical mechanism and write its trace and metrics.

    The step is applied at t = 0 to the mechanism at rest at --from-deg. Metrics come from python-control's
    step_info: rise time 10-90 %, settling time to 2 % of the step, overshoot as a percentage of the step.
    Without --pump the load is the [load] section's moment; with --pump it is the pump's own moment.
    """
    from ..experiments.step import TRACE_COLUMNS, check_step_request
    from ..io import atomic_write, run_record, write_json
    from ..report.figures import render_figure

    def check(params, o):
        if not o["pump"] and (o["speed_rpm"] is not None or o["pressure_mpa"] is not None):
            raise ConfigError("--speed-rpm / --pressure-mpa apply to the pump: add --pump")
        check_step_request(params, o["target_deg"], o["from_deg"], o["duration_s"])

    params, exp, o, opts = prepare("step", out, options, config, solver, check)
    pump = o["pump"]
    run = exp.run_data(params, o, opts)
    m = exp.metrics_of(run, o)
    res = run.result
    png = render_figure(exp.figure_of(run))
    columns = TRACE_COLUMNS + [n for n in res.signals if n not in TRACE_COLUMNS]
    metrics = {**m, "from_deg": o["from_deg"], "target_deg": o["target_deg"], "friction": o["friction"], "pump": pump,
               "config": params.source, "solver": res.stats.as_dict()}
    with staged_out(out) as d:  # only this command's files move into --out
        res.to_csv(d / "trace.csv", columns)
        res.to_mat(d / "trace.mat", columns, {"config": params.source})
        operating = {"pump": pump, "pump_model": o["pump_model"] if pump else None, "speed_rpm": o["speed_rpm"],
                     "pressure_mpa": o["pressure_mpa"], "pre_roll_s": o["pre_roll_s"] if pump else None,
                     "circuit": params.as_dict()["circuit"] if pump else None}
        write_json(d / "metrics.json", metrics,
                   run_record(params, options=opts, stats=res.stats, operating_point=operating))
        with atomic_write(d / "step.png", "wb") as fh:
            fh.write(png)
    typer.echo(
        f"step {o['from_deg']:g} -> {o['target_deg']:g} deg: rise {m['rise_time_s'] * 1e3:.1f} ms, settling "
        f"{m['settling_time_s'] * 1e3:.1f} ms, overshoot {m['overshoot_pct']:.2f} %, steady-state error "
        f"{m['steady_state_error_deg']:.4f} deg, peak current {m['peak_current_a']:.2f} A, peak speed "
        f"{m['peak_speed_rad_s']:.0f} rad/s"
    )
    typer.echo(
        f"solver {res.stats.method}: {res.stats.steps} steps, {res.stats.rhs_calls} RHS calls, "
        f"{res.stats.wall_time_s:.2f} s wall; wrote {out}/trace.csv, trace.mat, metrics.json, step.png"
    )


@registry_command("friction", solver=10_000.0)
def friction_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder (friction.png, friction.csv, metrics.json).")],
    *, options: dict, config, solver: SolverFlags
) -> None:
    """The paper's Fig. 11: the same step with the LuGre nut friction on and off, and their metrics."""
    from ..io import atomic_write, run_record, write_csv, write_json, write_mat
    from ..report.figures import render_figure

    params, exp, o, opts = prepare("friction", out, options, config, solver)
    runs = exp.run_data(params, o, opts)
    m = exp.metrics_of(runs, o)
    png = render_figure(exp.figure_of(runs))
    t = runs["with_friction"].result.time_s
    cols, units = {"time_s": t}, {"time_s": "s"}
    for key, run in runs.items():
        for sig in ("swash_angle_deg", "drive_force_n", "motor_current_a", "friction_force_n"):
            cols[f"{sig}_{key}"] = run.result[sig]
            units[f"{sig}_{key}"] = run.result.units.get(sig, "")
    metrics = {k: {n[len(k) + 1:]: v for n, v in m.items() if n.startswith(k + "_")} for k in runs}
    with staged_out(out) as d:  # only this command's files move into --out
        write_csv(d / "friction.csv", cols)
        write_mat(d / "friction.mat", cols, units, {"config": params.source})
        write_json(d / "metrics.json", metrics,
                   run_record(params, options=opts, stats={k: r.result.stats for k, r in runs.items()}))
        with atomic_write(d / "friction.png", "wb") as fh:
            fh.write(png)
    for key, mk in metrics.items():
        typer.echo(
            f"{key:17s}: overshoot {mk['overshoot_pct']:.3f} %, settling {mk['settling_time_s'] * 1e3:.1f} ms, "
            f"excess variation {mk['excess_variation_deg']:.4f} deg"
        )
    typer.echo(f"wrote {out}/friction.png, friction.csv, metrics.json")


@registry_command("switching", solver=10_000.0, skip=("compensation",))
def switching_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder (switching.png/svg, switching.csv, metrics.json).")],
    *, options: dict, config, solver: SolverFlags
) -> None:
    """Paper Figs 12-13: full positive -> negative displacement switching against the pump's moment, without and
    with the piezo stiffness compensation (the piezo raising the double nut's preload in real time)."""
    from ..io import atomic_write, run_record, write_csv, write_json, write_mat
    from ..report.figures import render_figure, switching_figure

    def check(params, o):
        if o["from_deg"] == o["target_deg"]:
            raise ConfigError(f"--target-deg = {o['target_deg']}: equals --from-deg; a switching needs two different "
                              "angles")

    params, exp, o, opts = prepare("switching", out, options, config, solver, check)
    runs = {f"{'with' if on else 'without'}_compensation": exp.run_data(params, {**o, "compensation": on}, opts)
            for on in (False, True)}
    metrics = {k: exp.metrics_of(r, o) for k, r in runs.items()}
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
        operating = {k: o[k] for k in ("speed_rpm", "pressure_mpa", "from_deg", "target_deg", "duration_s")}
        write_json(d / "metrics.json", metrics,
                   run_record(params, options=opts, stats={k: r.result.stats for k, r in runs.items()},
                              operating_point={**operating, "circuit": params.as_dict()["circuit"]}))
        for fmt, data in blobs.items():
            with atomic_write(d / f"switching.{fmt}", "wb") as fh:
                fh.write(data)
    for key, m in metrics.items():
        typer.echo(
            f"{key:21s}: overshoot {m['overshoot_pct']:.2f} %, settling {m['settling_time_s'] * 1e3:.1f} ms, "
            f"peak nut deflection {m['peak_nut_deflection_m'] * 1e6:.1f} um, min stiffness "
            f"{m['min_stiffness_n_per_m'] / 1e6:.0f} N/um, piezo {m['min_piezo_voltage_v']:.0f}..{m['max_piezo_voltage_v']:.0f} V"
            f" / {m['peak_piezo_force_n']:.0f} N"
        )
    typer.echo(f"wrote {out}/switching.png, switching.svg, switching.csv, metrics.json")
