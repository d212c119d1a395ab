"""Whole-pump checks against closed forms: flow, ripple, mass conservation, zero angle, over centre, CLI."""

import json
import math

import numpy as np
import pytest

from swashplate.experiments.pump import run_pump
from swashplate.params import default_parameters
from swashplate.physics.pump import kinematic_ripple, kinematic_ripple_order, piston_kinematics
from swashplate.solve import SolverOptions, simulate
from swashplate.systems.models.pump import SwashInput, lumped_moment_from_result, pump_model, pump_system

FAST = SolverOptions(progress=False, sample_rate_hz=100_000)
#: The rigid-oil checks against the kinematic closed forms integrate with Rodas4 (a Jacobian every step; the pump's
#: default): on 100x stiffer oil (1.6e11 Pa) ROS34PW2 overstates the dense-output flow
#: ripple of 9 pistons (9.9 % against the kinematic 1.53 %; LSODA and Rodas4 give 1.65 %) and understates the mean
#: flow by 5e-4, even with a fresh Jacobian every step (2.8 %): a known limit of ROS34PW2 on extreme stiffness
#: (README, Benchmarks).
RIGID = SolverOptions(progress=False, sample_rate_hz=100_000, method="Rodas4")


def ideal(z: int, eps_deg: float = 0.1):
    """Ideal porting (no closed bridges, no grooves), rigid oil (1e2 x stiffer), no leakage, no air."""
    w = math.radians(15)
    return default_parameters().replaced(
        **{
            "pump.piston_count": z,
            "valve_plate.port_angle_rad": math.pi - w,
            "valve_plate.groove_area_m2": 0.0,
            "valve_plate.timing_offset_rad": 0.0,
            "valve_plate.smoothing_rad": math.radians(eps_deg),
            "fluid.bulk_modulus_pa": 1.6e11,
            "fluid.air_fraction": 0.0,
            "pump.leakage_model": "off",
            "pump.dead_volume_m3": 2e-6,
        }
    )


@pytest.mark.parametrize("z", [5, 8, 9])
def test_ideal_pump_flow_and_ripple_approach_kinematics(z):
    # low pressure difference (charge 2 MPa, loading valve ~0.3 MPa above): compression effects vanish
    run = run_pump(ideal(z), speed_rpm=1500, pressure_mpa=2.2, angle_deg=18, duration_s=0.12, options=RIGID)
    s = run.summary
    p = ideal(z)
    closed_form = z * math.pi / 4 * p.pump.piston_diameter_m**2 * 2 * p.pump.pitch_radius_m * math.tan(
        p.swash_plate.max_angle_rad)  # D = z A 2 R tan(gamma_max)
    # the summary's displacement against the stroke of the piston kinematics the chambers integrate, swept over a
    # revolution (not against the summary's own formula, which would compare a value with itself)
    phi = np.linspace(0.0, 2 * math.pi, 200_001)
    xp = np.array([piston_kinematics(f, 0.0, 0.0, p.swash_plate.max_angle_rad, 0.0, 0.0, p.pump.pitch_radius_m)[0]
                   for f in phi])
    swept = z * run.model.piston_area_m2 * (xp.max() - xp.min())
    assert s["displacement_cm3_per_rev"] == pytest.approx(swept * 1e6, rel=1e-9)
    assert swept == pytest.approx(closed_form, rel=1e-9)
    assert s["mean_flow_l_min"] == pytest.approx(s["theoretical_flow_l_min"], rel=5e-4)
    # ripple approaches the kinematic non-uniformity from above; the excess is set by the port smoothing
    kin = kinematic_ripple(z) * 100
    assert kin <= s["flow_ripple_pct"] < kin + 0.5
    assert s["flow_ripple_fundamental_hz"] == pytest.approx(kinematic_ripple_order(z) * 25.0)


def test_ripple_excess_stays_small_whatever_the_port_smoothing():
    """The valve plate's edges do not overlap at dead centre (smoothed edges that left both ports open there would
    short A to B, an excess that grows with the smoothing width), so the flow ripple stays within 0.2 point of the
    kinematic non-uniformity for a 0.1 deg and a 0.25 deg edge alike."""
    kin = kinematic_ripple(9) * 100
    for eps_deg in (0.1, 0.25):
        r = run_pump(ideal(9, eps_deg), speed_rpm=1500, pressure_mpa=2.2, angle_deg=18, duration_s=0.12,
                     options=RIGID)
        assert kin <= r.summary["flow_ripple_pct"] < kin + 0.2, eps_deg


def test_mass_conservation_integrated():
    """Piston displacement = port flows + leakage + compression storage, integrated over two revolutions."""
    p = default_parameters().replaced(**{"fluid.air_fraction": 0.0})  # constant K: storage = sum ∫ V/K dp
    model = pump_model(p, accumulate=True)
    res = simulate(pump_system(model), 0.08, SolverOptions(progress=False, sample_rate_hz=400_000))
    z = model.z
    t = res.time_s
    v_disp, v_a, v_b, v_leak = (res[f"{n}_volume_m3"][-1] for n in ("displaced", "port_a", "port_b", "leakage"))
    # displacement from the kinematics, exactly: -sum(V_i(T) - V_i(0))
    phi = res["shaft_angle_rad"]
    A, R, V0 = model.piston_area_m2, model.pitch_radius_m, model.chambers.param("v0")
    g = math.radians(18)
    vols = np.array([V0 + A * R * math.tan(g) * np.cos(phi + 2 * math.pi * i / z) for i in range(z)])
    assert v_disp == pytest.approx(-(vols[:, -1] - vols[:, 0]).sum(), abs=1e-12)
    # compression storage from the sampled pressures (independent of the accumulators)
    K = p.fluid.bulk_modulus_pa
    pch = np.array([res[f"chamber_pressure_{i + 1}_pa"] for i in range(z)])
    store = float(np.sum(np.trapezoid(vols / K * np.gradient(pch, t, axis=1), t, axis=1)))
    moved = v_a + v_b + v_leak
    assert abs(v_a) > 1e-4  # ~ 2.2e-4 m^3 delivered in two revolutions
    assert v_disp == pytest.approx(moved + store, abs=2e-4 * abs(v_a))


def test_zero_swash_angle_gives_zero_mean_flow():
    run = run_pump(default_parameters(), speed_rpm=1500, pressure_mpa=35, angle_deg=0, duration_s=0.12, options=FAST, leakage=False)
    assert abs(run.summary["mean_flow_l_min"]) < 1e-4 * 167.2  # 1e-4 of the full-displacement flow
    assert abs(run.summary["mean_swash_moment_nm"]) < 1.0


def test_over_centre_reverses_flow_and_moment():
    p = default_parameters()
    fwd = run_pump(p, speed_rpm=1500, pressure_mpa=35, angle_deg=18, duration_s=0.12, options=FAST)
    rev = run_pump(p, speed_rpm=1500, pressure_mpa=35, angle_deg=-18, duration_s=0.12, options=FAST)
    f, r = fwd.summary, rev.summary
    assert f["mean_flow_l_min"] > 0 > r["mean_flow_l_min"]
    assert r["delivering_line"] == "B"
    assert r["mean_delivery_pressure_mpa"] == pytest.approx(f["mean_delivery_pressure_mpa"], rel=1e-4)
    assert r["volumetric_efficiency"] == pytest.approx(f["volumetric_efficiency"], rel=1e-4)
    # the destroking moment reverses with the angle: the screw's load reverses
    assert f["mean_swash_moment_nm"] < -100 and r["mean_swash_moment_nm"] == pytest.approx(-f["mean_swash_moment_nm"], rel=1e-3)


def test_rated_point_moment_is_destroking_and_torque_matches_power():
    run = run_pump(default_parameters(), speed_rpm=1500, pressure_mpa=35, angle_deg=18, duration_s=0.12, options=FAST)
    s = run.summary
    assert s["mean_delivery_pressure_mpa"] == pytest.approx(35.0, rel=0.01)
    assert -600 < s["mean_swash_moment_nm"] < -100  # hundreds of N*m towards zero angle (parameters.md)
    assert 200 < s["swash_moment_ripple_nm"] < 800
    ideal_torque = (35e6 - 2e6) * 111.5e-6 / (2 * math.pi)
    assert ideal_torque < s["mean_shaft_torque_nm"] < 1.05 * ideal_torque + 20
    assert 0.9 < s["volumetric_efficiency"] < 1.0
    # lumped mean + ripple reproduces the mean and the size of the per-chamber moment
    lm = lumped_moment_from_result(run.result, run.model.z, 35e6, 2e6, settle_revs=2)
    mm = lm.moment(run.result["shaft_angle_rad"], math.radians(18), 33e6)
    assert float(np.mean(mm)) == pytest.approx(s["mean_swash_moment_nm"], rel=0.02)


def test_swash_ramp_through_zero_is_smooth():
    p = default_parameters()
    model = pump_model(p, swash=SwashInput.ramp(math.radians(18), math.radians(-18), 0.04, 0.14))
    res = simulate(pump_system(model), 0.2, SolverOptions(progress=False))
    q = res["port_a_flow_m3_s"]
    t = res.time_s
    assert np.mean(q[t < 0.04]) > 0 > np.mean(q[t > 0.16])
    assert np.all(np.isfinite(res["swash_moment_nm"]))
    assert min(res[f"chamber_pressure_{i + 1}_pa"].min() for i in range(model.z)) > -1e4  # physical pressures


@pytest.mark.slow
def test_convergence_in_tolerance_and_port_smoothing():
    """Halving rtol or the port-smoothing width changes mean flow by < 0.1 %, ripple by < 2 % of itself, mean moment by < 0.5 %."""
    p = default_parameters()
    kw = dict(speed_rpm=1500, pressure_mpa=35, angle_deg=18, duration_s=0.12)
    base = run_pump(p, options=FAST, **kw).summary
    tight = run_pump(p, options=SolverOptions(progress=False, sample_rate_hz=100_000, rtol=5e-7), **kw).summary
    p_half = p.replaced(**{"valve_plate.smoothing_rad": p.valve_plate.smoothing_rad / 2})
    half = run_pump(p_half, options=FAST, **kw).summary
    for other in (tight, half):
        assert other["mean_flow_l_min"] == pytest.approx(base["mean_flow_l_min"], rel=1e-3)
        # the ripple's peak-to-peak is set by the sharp backflow dip at port opening: within 2 % of itself
        assert other["flow_ripple_pct"] == pytest.approx(base["flow_ripple_pct"], rel=0.02)
        assert other["mean_swash_moment_nm"] == pytest.approx(base["mean_swash_moment_nm"], rel=5e-3)


def test_cli_pump_writes_outputs_and_reports_errors(tmp_path, capsys):
    from swashplate.cli import main

    out = tmp_path / "run"
    rc = main(["pump", "--speed-rpm", "1500", "--pressure-mpa", "35", "--angle-deg", "18", "--duration-s", "0.12", "--out", str(out)])
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in (
        "displacement_cm3_per_rev", "mean_flow_l_min", "flow_ripple_pct", "flow_ripple_fundamental_hz",
        "mean_delivery_pressure_mpa", "pressure_ripple_mpa", "mean_swash_moment_nm", "swash_moment_ripple_nm",
        "mean_shaft_torque_nm", "volumetric_efficiency",
    ):
        assert key in summary
    header = (out / "trace.csv").read_text().split("\n", 1)[0].split(",")
    for col in ("time_s", "shaft_angle_rad", "swash_angle_deg", "port_a_flow_m3_s", "line_a_pressure_pa",
                "swash_moment_nm", "shaft_torque_nm", "chamber_pressure_1_pa", "chamber_pressure_9_pa"):
        assert col in header
    for png in ("flow.png", "pressure.png", "moment.png", "spectra.png"):
        assert (out / png).stat().st_size > 1000
    bad = tmp_path / "bad"
    assert main(["pump", "--angle-deg", "25", "--out", str(bad)]) == 2
    assert "max_angle_rad" in capsys.readouterr().err
    assert not bad.exists()


def test_volumetric_efficiency_without_leakage_is_compression_and_says_so():
    """With leakage off η_v is below 1, and its parts are stated: no leakage loss, the rest is compression of the
    chamber oil (carried back by the valve timing)."""
    s = run_pump(default_parameters(), speed_rpm=1500, pressure_mpa=35, angle_deg=18, duration_s=0.12, options=FAST,
                 leakage=False).summary
    assert s["leakage_loss_fraction"] == 0.0
    assert s["compression_loss_fraction"] == pytest.approx(1.0 - s["volumetric_efficiency"], abs=1e-12)
    assert 0.01 < s["compression_loss_fraction"] < 0.1


def test_ripple_statistics_do_not_depend_on_the_sample_rate():
    """flow_ripple_pct and the other ripple statistics come from the solver's dense output at a stated resolution
    per revolution, not from the sampled output (whose max - min depends on the sample rate)."""
    runs = [run_pump(default_parameters(), speed_rpm=1500, pressure_mpa=35, angle_deg=18, duration_s=0.12,
                     options=SolverOptions(progress=False, sample_rate_hz=hz)).summary for hz in (20_000, 200_000)]
    for key in ("flow_ripple_pct", "pressure_ripple_mpa", "shaft_torque_ripple_nm", "swash_moment_ripple_nm"):
        assert runs[0][key] == pytest.approx(runs[1][key], rel=2e-3), key
    assert "dense output" in runs[0]["ripple_sampling"] and "32768 points per revolution" in runs[0]["ripple_sampling"]


def test_an_orifice_load_starts_at_its_steady_state():
    """An orifice load (steady ~32.3 MPa at 18 deg for a 35 MPa sizing) starts at the circuit's steady state for
    the pump's estimated mean flows (compression and leakage included), not at a loading valve's setting."""
    p = default_parameters().replaced(**{"circuit.load_kind": "orifice"})
    run = run_pump(p, speed_rpm=1500, pressure_mpa=35, angle_deg=18, duration_s=0.12, options=FAST)
    start = float(run.result["line_a_pressure_pa"][0]) / 1e6
    assert start == pytest.approx(run.summary["mean_delivery_pressure_mpa"], rel=0.01)
    assert run.summary["mean_delivery_pressure_mpa"] < 34.0  # an orifice sized at the theoretical flow


@pytest.mark.slow
def test_a_charged_closed_circuit_holds_its_low_line_at_the_charge_relief_setting():
    """What reaches the low line of a closed circuit (the volume created by the cavitation clamp, leakage through
    the check valves) needs a way out. With a charge pump, charge relief and flushing shuttle
    (examples/closed_charged.toml) it leaves through the charge relief: over 2 s the low line stays within 0.2 MPa
    of the charge-relief setting (2.0 MPa over the tank)."""
    from pathlib import Path

    from swashplate.params import load_parameters

    p = load_parameters(Path(__file__).resolve().parents[1] / "examples" / "closed_charged.toml")
    relief = next(e for e in p.circuit.elements if e["name"] == "charge_relief")
    tank = next(e for e in p.circuit.elements if e["name"] == "tank")
    setting = relief["setting_pa"] + tank["pressure_pa"]
    run = run_pump(p, angle_deg=18, duration_s=2.0,
                   options=SolverOptions(progress=False, sample_rate_hz=5_000, method="ROS34PW2"))
    t, low = run.result.time_s, run.result["line_b_pressure_pa"]
    for t0 in (0.5, 1.0, 1.5, 1.9):  # every stretch of the run, the last one included
        seg = (t >= t0) & (t < t0 + 0.1)
        assert abs(float(np.mean(low[seg])) - setting) < 0.2e6, (t0, float(np.mean(low[seg])))
    assert run.summary["mean_delivery_pressure_mpa"] == pytest.approx(35.0, rel=0.02)
