"""The paper's experiments as ``swashplate reproduce`` runs them: each a plain function
``(params, settings) -> ExperimentOutput`` returning data, tables, summary numbers and the report's comparison rows.

Declared in :data:`swashplate.experiments.registry.PAPER`, with each one's figure function in
:mod:`swashplate.report.paper_figures`; :func:`run_paper_experiment` runs one, renders its figures (PNG and SVG
bytes) in memory and checks that it produced every number it declares. Every number comes from a simulation or
identification run inside the function.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .registry import PAPER, MetricMissingError, ReproSettings, _resolve

__all__ = ["ExperimentOutput", "Comparison", "ReproSettings", "run_paper_experiment", "pump_mean_moment"]


@dataclass(frozen=True)
class Comparison:
    """One row of the report's table: the paper's result beside ours."""

    quantity: str
    paper: str
    ours: float | str | None
    unit: str
    how: str
    differs: str = ""
    calibrated: float | str | None = None  # the same quantity on the calibrated parameter set, when it ran


@dataclass
class ExperimentOutput:
    name: str
    title: str
    figures: dict[str, dict[str, bytes]] = field(default_factory=dict)  # stem -> {"png": ..., "svg": ...}
    tables: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)  # csv stem -> columns
    numbers: dict[str, object] = field(default_factory=dict)  # into summary.json
    rows: list[Comparison] = field(default_factory=list)
    notes: str = ""
    wall_time_s: float = 0.0
    data: Any = None  # what the figure function draws (dropped once the figures are rendered)


def _quiet():
    """Solver options of the reproduction's runs: no nested progress bars (the experiments run in parallel)."""
    from ..solve import SolverOptions

    return SolverOptions(progress=False)


def exp_hysteresis(params, settings: ReproSettings) -> ExperimentOutput:
    """Figs 3-5, Table 2: simulated identification test, standard vs improved PSO, reference fit."""
    from ..experiments import piezo as ex

    seed = settings.seed
    cols = ex.simulate_experiment(params, seed=seed)
    meas = ex.measurement_from_columns(cols)
    improved = ex.identify(meas, params, "improved", seed=seed)
    n_seeds = settings.pso_seeds
    cmp_ = ex.pso_compare(meas, params, seeds=n_seeds)
    out = ExperimentOutput("hysteresis", PAPER["hysteresis"].title)
    ref = improved["reference_fit"]
    out.data = {"measurement": meas, "arrays": improved["_arrays"], "curves": cmp_["_curves"],
                "reference_fitness": cmp_["reference_fitness"], "threshold": cmp_["threshold"],
                "fitness_definition": cmp_["fitness_definition"]}
    out.tables["hysteresis_data"] = {"time_s": meas.time_s, "voltage_v": meas.voltage_v, "force_n": meas.force_n,
                                     "force_improved_pso_n": improved["_arrays"]["model_force_n"],
                                     "force_reference_fit_n": improved["_arrays"]["reference_force_n"]}
    curves = {"iteration": np.arange(cmp_["_curves"]["improved"].shape[1])}
    for v, c in cmp_["_curves"].items():
        curves[f"{v}_median_fitness"] = np.median(c, axis=0)
    out.tables["pso_convergence"] = curves
    v = cmp_["variants"]
    f_imp = v["improved"]["final_fitness"]["median"]
    f_std = v["standard"]["final_fitness"]["median"]
    out.numbers.update(pso_fitness_improved=f_imp, pso_fitness_standard=f_std,
                       pso_fitness_reference=cmp_["reference_fitness"], pso_seeds=n_seeds,
                       pso_fitness_definition=cmp_["fitness_definition"], pso_verdict=cmp_["verdict"],
                       identified_params_improved=improved["pso"]["params"], identified_params_reference=ref["params"])
    how = (f"median final fitness over {n_seeds} seeds, same budget and bounds; fitness = "
           f"{cmp_['fitness_definition']}; data: the Table 2 model through a simulated charge amplifier")
    out.rows += [
        Comparison("PSO fitness, standard", "0.0454", f_std, "-", how,
                   "the paper does not define its fitness; ours is normalised differently, so compare the ratio"),
        Comparison("PSO fitness, improved", "0.0215", f_imp, "-", how),
        Comparison("fitness ratio improved / standard", f"{0.0215 / 0.0454:.3f}", f_imp / f_std, "-", how),
        Comparison("reference (certified) fitness", "-", cmp_["reference_fitness"], "-",
                   "(beta, lambda) grid + linear least squares: the global least-squares optimum"),
    ]
    from ..physics.piezo import TABLE2

    for k, paper_v in TABLE2.items():
        out.rows.append(Comparison(f"Table 2 {k} (reference fit / improved PSO)", f"{paper_v}",
                                   f"{ref['params'][k]:.4g} / {improved['pso']['params'][k]:.4g}", "-",
                                   "identified from the simulated record made with Table 2 + noise"))
    out.notes = cmp_["verdict"]
    return out


def exp_piezo_control(params, settings: ReproSettings) -> ExperimentOutput:
    """Fig. 6: composite control of the stack force."""
    from ..experiments.piezo import control_comparison

    res = control_comparison(params, seed=settings.seed)
    out = ExperimentOutput("piezo_control", PAPER["piezo_control"].title)
    out.data = res
    out.tables["piezo_control"] = {k.replace("/", "_").replace("+", "_plus_"): v for k, v in res["traces"].items()}
    m = res["metrics"]
    out.numbers["piezo_control"] = m
    for plant in ("nominal", "mismatch"):
        for mode in ("open_loop", "ff", "pid", "ff+pid"):
            out.rows.append(Comparison(f"sine force tracking RMS error, {mode}, plant {plant}", "qualitative",
                                       m[plant]["sine"][mode]["rms_error_second_half_n"], "N",
                                       "second half of the run; Bouc-Wen plant, sampled controller"))
    return out


def exp_friction(params, settings: ReproSettings) -> ExperimentOutput:
    """Fig. 11: step with and without LuGre friction."""
    from .step import friction_comparison

    runs = friction_comparison(params, target_deg=18.0, duration_s=0.2, options=_quiet())
    out = ExperimentOutput("friction", PAPER["friction"].title)
    out.data = runs
    cols = {"time_s": runs["with_friction"].result.time_s}
    for k, r in runs.items():
        cols[f"swash_angle_deg_{k}"] = r.result["swash_angle_deg"]
        cols[f"drive_force_n_{k}"] = r.result["drive_force_n"]
    out.tables["friction"] = cols
    on, off = runs["with_friction"].metrics, runs["without_friction"].metrics
    out.numbers.update(friction_overshoot_pct=on["overshoot_pct"], no_friction_overshoot_pct=off["overshoot_pct"],
                       friction_excess_variation_deg=on["excess_variation_deg"],
                       no_friction_excess_variation_deg=off["excess_variation_deg"])
    out.rows += [
        Comparison("overshoot with / without friction", "less oscillation with friction",
                   f"{on['overshoot_pct']:.3f} / {off['overshoot_pct']:.3f}", "%", "0 -> 18 deg step, no pump",
                   "the cascade's speed loop damps the step far more than the nut friction can"),
        Comparison("oscillation (excess total variation) with / without", "less with friction",
                   f"{on['excess_variation_deg']:.4f} / {off['excess_variation_deg']:.4f}", "deg",
                   "sum |d gamma| - |net change|, 0 for a monotone response"),
    ]
    return out


def exp_switching(params, settings: ReproSettings) -> ExperimentOutput:
    """Figs 12-13: positive -> negative full-displacement switching, without and with compensation, with our
    cascade and with the paper-like single PID in torque mode (no anti-windup, no end stops)."""
    import math

    from .switching import paper_like_controller, switching_comparison

    runs = switching_comparison(params, duration_s=0.15, options=_quiet())
    # its peak comes at ~0.15 s: a longer window so that the overshoot is the response's peak, not the window's end
    paper_runs = switching_comparison(paper_like_controller(params), duration_s=0.25, options=_quiet())
    out = ExperimentOutput("switching", PAPER["switching"].title)
    out.data = {"cascade": runs, "paper_controller": paper_runs,
                "stop_angle_deg": math.degrees(params.swash_plate.stop_angle_rad)}
    for stem, rr in (("switching", runs), ("switching_paper_controller", paper_runs)):
        cols = {"time_s": rr["with_compensation"].result.time_s}
        for k, r in rr.items():
            for s in ("swash_angle_deg", "nut_deflection_m", "stiffness_n_per_m", "preload_n", "piezo_voltage_v"):
                cols[f"{s}_{k}"] = r.result[s]
        out.tables[stem] = cols
    off, on = runs["without_compensation"].metrics, runs["with_compensation"].metrics
    poff, pon = paper_runs["without_compensation"].metrics, paper_runs["with_compensation"].metrics
    out.numbers.update(
        switching_overshoot_pct=off["overshoot_pct"], switching_overshoot_compensated_pct=on["overshoot_pct"],
        switching_settling_time_s=off["settling_time_s"], switching_settling_time_compensated_s=on["settling_time_s"],
        switching_overshoot_paper_controller_pct=poff["overshoot_pct"],
        switching_overshoot_paper_controller_compensated_pct=pon["overshoot_pct"],
        switching_unloaded_time_s=off["time_with_one_nut_half_unloaded_s"],
        switching_unloaded_time_compensated_s=on["time_with_one_nut_half_unloaded_s"],
        switching_ripple_vibration_mdeg=off["plate_vibration_mdeg"],
        switching_ripple_vibration_compensated_mdeg=on["plate_vibration_mdeg"],
        switching_metrics={"without_compensation": off, "with_compensation": on},
        switching_metrics_paper_controller={"without_compensation": poff, "with_compensation": pon},
    )
    why = ("saturation and windup, not stiffness: the paper-like single PID in torque mode (current clamp, no "
           f"anti-windup, no stops) overshoots {poff['overshoot_pct']:.1f} % / {pon['overshoot_pct']:.1f} % "
           "without / with compensation; our cascade (speed clamp, back-calculation) 0 %. At plausible stiffness "
           "the nut's deflection is tens of um (~0.01 deg at the plate) and the drive's modes sit at hundreds of Hz")
    out.rows += [
        Comparison("switching overshoot, no compensation", "31.8", off["overshoot_pct"], "% of 36 deg",
                   "+18 -> -18 deg against the pump at 35 MPa, 1500 rpm, cascade", why),
        Comparison("switching overshoot, compensated", "1.9", on["overshoot_pct"], "% of 36 deg", "same, law on"),
        Comparison("switching overshoot, paper-like single PID, no / with compensation", "31.8 / 1.9",
                   f"{poff['overshoot_pct']:.1f} / {pon['overshoot_pct']:.1f}", "% of 36 deg",
                   "one position PID driving the current command, 15 Hz crossover, no anti-windup, stops off",
                   "the compensation barely changes it: the overshoot is windup, which the piezo cannot touch"),
        Comparison("switching settling time (2 %), no compensation / compensated", "shorter with compensation",
                   f"{off['settling_time_s'] * 1e3:.1f} / {on['settling_time_s'] * 1e3:.1f}", "ms", "same runs"),
        Comparison("time with a nut half unloaded, no compensation / compensated", "-",
                   f"{off['time_with_one_nut_half_unloaded_s'] * 1e3:.1f} / "
                   f"{on['time_with_one_nut_half_unloaded_s'] * 1e3:.1f}", "ms",
                   "what the piezo preload physically changes: |F_d| > 2^1.5 F_pre"),
        Comparison("steady ripple vibration of the plate, no compensation / compensated", "-",
                   f"{off['plate_vibration_mdeg']:.2f} / {on['plate_vibration_mdeg']:.2f}", "mdeg rms",
                   f"above 100 Hz over the last 50 ms, dominant {on['plate_vibration_hz']:.0f} Hz"),
        Comparison("peak nut contact deflection, no compensation / compensated", "-",
                   f"{off['peak_nut_deflection_m'] * 1e6:.1f} / {on['peak_nut_deflection_m'] * 1e6:.1f}", "um",
                   "what the piezo preload physically changes"),
        Comparison("minimum feed-chain stiffness, no compensation / compensated", "-",
                   f"{off['min_stiffness_n_per_m'] / 1e6:.0f} / {on['min_stiffness_n_per_m'] / 1e6:.0f}", "N/um",
                   "tangent stiffness K_T of Eqs 6-8 with the double nut"),
        Comparison("piezo voltage range / peak stack force used", "within the stack's range",
                   f"{on['min_piezo_voltage_v']:.0f}..{on['max_piezo_voltage_v']:.0f} V / "
                   f"{on['peak_piezo_force_n']:.0f} N", "", "limits -20..120 V, blocking force 3800 N"),
    ]
    return out


def exp_pump(params, settings: ReproSettings) -> ExperimentOutput:
    """The pump's flow, pressure and moment at 1500 rpm, 35 MPa, 18 deg."""
    from ..systems.models.pump import line_signals
    from .pump import run_pump

    run = run_pump(params, speed_rpm=1500, pressure_mpa=35, angle_deg=18, duration_s=0.2, options=_quiet())
    out = ExperimentOutput("pump", PAPER["pump"].title)
    out.data = run
    r = run.result
    out.tables["pump"] = {k: r[k] for k in ("time_s", "shaft_angle_rad", "port_a_flow_m3_s",
                                            line_signals(run.model)[0], "swash_moment_nm", "shaft_torque_nm")}
    s = run.summary
    out.numbers["pump"] = {k: v for k, v in s.items() if k != "solver"}
    out.rows += [
        Comparison("displacement per revolution", "z A 2R tan(18 deg) from Table 3", s["displacement_cm3_per_rev"],
                   "cm^3/rev", "derived from Table 3 in code"),
        Comparison("mean delivery flow at 1500 rpm, 35 MPa", "-", s["mean_flow_l_min"], "L/min",
                   "per-chamber model, whole revolutions after start-up"),
        Comparison("mean swash moment (positive increases the angle)", "-", s["mean_swash_moment_nm"], "N*m",
                   "all piston forces about the pivot; 3 deg valve-plate carry-over (assumed)"),
        Comparison("swash moment ripple (peak to peak)", "-", s["swash_moment_ripple_nm"], "N*m", "same run"),
    ]
    return out


def pump_mean_moment(params, angle_deg: float = 18.0) -> float:
    """Mean swash moment of the per-chamber pump at 1500 rpm, 35 MPa (whole revolutions after start-up)."""
    from .pump import run_pump

    return float(run_pump(params, speed_rpm=1500, pressure_mpa=35, angle_deg=angle_deg, duration_s=0.12,
                          options=_quiet()).summary["mean_swash_moment_nm"])


def exp_step_comparison(params, settings: ReproSettings) -> ExperimentOutput:
    """Fig. 9: the 0 -> 18 deg step of both mechanisms against the pump's moment."""
    from .step import PumpLoad, run_step
    from .valve import run_valve_step

    m_pump = pump_mean_moment(params)
    loaded = params.replaced(**{"load.kind": "constant", "load.moment_nm": m_pump})
    em_pump = run_step(params, target_deg=18.0, duration_s=0.15, pump=PumpLoad(speed_rpm=1500, pressure_mpa=35),
                       options=_quiet())
    em_const = run_step(loaded, target_deg=18.0, duration_s=0.15, options=_quiet())
    valve_const = run_valve_step(loaded, target_deg=18.0, duration_s=0.6, options=_quiet())
    valve = run_valve_step(params, target_deg=18.0, duration_s=0.6, options=_quiet(),
                           pump=PumpLoad(speed_rpm=1500, pressure_mpa=35, model="lumped"))
    runs = {"electromechanical, driving the pump": em_pump, "electromechanical, pump's mean moment": em_const,
            "valve-controlled, pump's lumped moment": valve, "valve-controlled, pump's mean moment": valve_const}
    out = ExperimentOutput("step_comparison", PAPER["step_comparison"].title)
    out.data = {"runs": runs, "em_pump": em_pump, "valve": valve}
    for stem, run in (("em_step_pump", em_pump), ("em_step_mean_moment", em_const), ("valve_step_lumped_pump", valve),
                      ("valve_step_mean_moment", valve_const)):
        r = run.result
        out.tables[stem] = {"time_s": r.time_s, "command_deg": r["command_deg"], "swash_angle_deg": r["swash_angle_deg"]}
    out.numbers.update(
        em_response_time_s=em_pump.metrics["rise_time_s"], em_settling_time_s=em_pump.metrics["settling_time_s"],
        valve_response_time_s=valve.metrics["rise_time_s"], valve_settling_time_s=valve.metrics["settling_time_s"],
        pump_mean_moment_nm=m_pump,
        step_metrics={"em_pump": em_pump.metrics, "em_mean_moment": em_const.metrics, "valve_lumped_pump": valve.metrics,
                      "valve_mean_moment": valve_const.metrics},
    )
    how = f"10-90 % rise time; the pump at 1500 rpm, 35 MPa (mean moment {m_pump:.0f} N*m at 18 deg)"
    out.rows += [
        Comparison("electromechanical response time (driving the pump)", "about 0.06", em_pump.metrics["rise_time_s"],
                   "s", how + "; mechanism and per-chamber pump in one simulation",
                   f"2 % settling time {em_pump.metrics['settling_time_s']:.3f} s"),
        Comparison("electromechanical response time (pump's mean moment)", "about 0.06",
                   em_const.metrics["rise_time_s"], "s", how),
        Comparison("valve-controlled response time (pump's lumped moment)", "slower", valve.metrics["rise_time_s"], "s",
                   "10-90 % rise time; the pump's mean + ripple moment fitted to a per-chamber run, sign over centre",
                   f"steady-state error {valve.metrics['steady_state_error_deg']:.2f} deg: the 5 MPa cylinder is near "
                   "its force limit against the pump at 35 MPa"),
        Comparison("valve-controlled response time (pump's mean moment)", "slower", valve_const.metrics["rise_time_s"],
                   "s", how + "; valve flow-limited",
                   f"2 % settling time {valve_const.metrics['settling_time_s']:.3f} s"),
        Comparison("peak motor current / limit", "-",
                   f"{em_pump.metrics['peak_current_a']:.1f} / {params.motor.peak_current_a:.1f}", "A",
                   "the drive's current clamp"),
    ]
    return out


def _bode(params, offset_deg: float, amplitude_deg: float, name: str) -> ExperimentOutput:
    from .frequency import bode_columns, bode_metrics, default_grid, run_bode

    run = run_bode(params, amplitudes_deg=(amplitude_deg,), offset_deg=offset_deg,
                   freqs_hz=default_grid(0.5, 40.0, 10), options=None, workers=1, progress=False)
    met = bode_metrics(run)
    out = ExperimentOutput(name, PAPER[name].title)
    out.data = {"name": name, "run": run}
    out.tables[name] = bode_columns(run)
    out.numbers[name] = met
    key = next(iter(met["mechanisms"]["electromechanical"]["sine"]))
    for mech, paper in (("electromechanical", "5.9"), ("valve", "2.65")):
        e = met["mechanisms"][mech]
        sine = e["sine"][key]
        out.rows += [
            Comparison(f"{mech}: -3 dB cutoff, sine test +-{amplitude_deg:g} deg about {offset_deg:g} deg", paper,
                       sine["cutoff_hz"], "Hz", "nonlinear model, fundamental of the response to a sine command",
                       f"the rate limit alone predicts {sine['slew_limited_cutoff_hz']:.3g} Hz at this amplitude"),
            Comparison(f"{mech}: -3 dB cutoff, linearised at {offset_deg:g} deg", paper, e["linear"]["cutoff_hz"], "Hz",
                       "numerical Jacobian -> state space -> python-control"),
            Comparison(f"{mech}: phase margin / gain margin (linearised loop)",
                       "electronic larger" if mech == "electromechanical" else "smaller",
                       f"{e['linear']['phase_margin_deg']:.1f} deg / {e['linear']['gain_margin_db']:.1f} dB", "",
                       f"loop broken at {e['linear']['loop_broken_at']}"),
        ]
    return out, met, key


def exp_bode_large(params, settings: ReproSettings) -> ExperimentOutput:
    """Fig. 10 as the paper's cutoffs suggest: full +-18 deg sine swing about 0 (rate-limited)."""
    out, met, key = _bode(params, 0.0, 18.0, "bode_large")
    em, va = met["mechanisms"]["electromechanical"], met["mechanisms"]["valve"]
    out.numbers.update(em_cutoff_hz=em["sine"][key]["cutoff_hz"], valve_cutoff_hz=va["sine"][key]["cutoff_hz"])
    out.notes = ("Large-signal bandwidth is set by each mechanism's rate limit (motor speed limit vs valve flow), so "
                 "the -3 dB frequency depends on the test amplitude; the small-signal section shows the linear loops.")
    return out


def exp_bode_small(params, settings: ReproSettings) -> ExperimentOutput:
    """Fig. 10 at small signal: 1 deg about 9 deg, linearised and measured."""
    out, met, _ = _bode(params, 9.0, 1.0, "bode_small")
    out.numbers.update(em_phase_margin_deg=met["mechanisms"]["electromechanical"]["linear"]["phase_margin_deg"],
                       valve_phase_margin_deg=met["mechanisms"]["valve"]["linear"]["phase_margin_deg"])
    return out


def run_paper_experiment(name: str, params, settings: ReproSettings, figures: bool = True) -> ExperimentOutput:
    """Run one experiment of :data:`~swashplate.experiments.registry.PAPER`, render its figures (PNG and SVG;
    ``figures=False``: none, for a run whose rows and numbers only are used) and check its declared numbers (a
    top-level function, so a process pool can call it)."""
    import time

    from ..report.paper_figures import render_all

    entry = PAPER[name]
    t0 = time.perf_counter()
    out = _resolve(entry.run)(params, settings)
    missing = [k for k in entry.numbers if k not in out.numbers]
    if missing:
        raise MetricMissingError(f"paper experiment {name!r} produced no number {missing[0]!r} (declared in "
                                 "swashplate.experiments.registry.PAPER): rename it in the registry too")
    out.figures = render_all(_resolve(entry.figures)(out.data)) if figures else {}
    out.data = None
    out.wall_time_s = time.perf_counter() - t0
    return out
