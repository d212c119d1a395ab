"""Whole-system frequency response: linearised vs sine-tested nonlinear model, amplitude dependence, steps."""

import math

import numpy as np
import pytest

from swashplate.analysis import frequency as fq
from swashplate.experiments.frequency import bode_metrics, run_bode
from swashplate.experiments.step import run_step
from swashplate.experiments.valve import run_valve_step
from swashplate.solve import SolverOptions

QUIET = SolverOptions(progress=False)
OFFSET = math.radians(9.0)


@pytest.fixture(scope="module")
def bode(paper_params):
    # small amplitudes where the linear model should hold (valve 0.25 deg; electromechanical 1 deg: below that the
    # screw's Coulomb drag and the nut's LuGre friction, bounded forces, are a visible share of the motion), and
    # a large amplitude where the rate limits govern
    return run_bode(paper_params, amplitudes_deg=(0.25, 1.0, 9.0), offset_deg=9.0,
                    freqs_hz=[2.0, 5.0, 9.0, 13.0, 20.0], options=QUIET, workers=2, progress=False)


@pytest.mark.slow
@pytest.mark.parametrize("mech, amp", [("valve", 0.25), ("electromechanical", 1.0)])
def test_linearised_and_measured_agree_at_small_amplitude(bode, mech, amp):
    mb = bode.mechanisms[mech]
    sw = mb.sweeps[amp]
    lin = mb.linear_on_grid
    below = sw.frequency_hz < mb.linear_cutoff_hz
    assert below.sum() >= 3
    dg = np.abs(sw.gain_db - lin["gain_db"])[below]
    dp = np.abs(sw.phase_deg - lin["phase_deg"])[below]
    assert dg.max() < 0.5, dg
    assert dp.max() < 5.0, dp
    assert sw.cutoff_hz == pytest.approx(mb.linear_cutoff_hz, rel=0.15)


@pytest.mark.slow
def test_electronic_cutoff_above_valve(bode):
    em, va = bode.mechanisms["electromechanical"], bode.mechanisms["valve"]
    assert em.linear_cutoff_hz > va.linear_cutoff_hz
    # large signal (9 deg): the valve's flow limit (~120 deg/s) vs the motor's speed limit (~470 deg/s)
    assert em.sweeps[9.0].cutoff_hz > 2.0 * va.sweeps[9.0].cutoff_hz


@pytest.mark.slow
@pytest.mark.parametrize("mech", fq.MECHANISMS)
def test_large_amplitude_cutoff_is_rate_limited(bode, mech):
    mb = bode.mechanisms[mech]
    big, small = mb.sweeps[9.0].cutoff_hz, mb.sweeps[1.0].cutoff_hz
    assert big < 0.85 * small
    est = mb.rate_limit[9.0]["cutoff_hz"]
    # the ideal rate limiter's -3 dB point bounds it from above; the loop's own lag and (electromechanical)
    # the current limit pull it somewhat lower
    assert 0.6 * est < big < 1.05 * est


@pytest.mark.slow
def test_metrics_have_every_entry(bode):
    m = bode_metrics(bode)
    for mech in fq.MECHANISMS:
        e = m["mechanisms"][mech]
        assert e["linear"]["phase_margin_deg"] > 45
        for key in ("0.25deg", "1deg", "9deg"):
            assert {"cutoff_hz", "phase_margin_deg", "gain_margin_db"} <= set(e["sine"][key])


@pytest.mark.slow
def test_valve_step_slower_than_electronic(paper_params):
    v = run_valve_step(paper_params, target_deg=18.0, from_deg=0.0, duration_s=0.5, options=QUIET)
    e = run_step(paper_params, target_deg=18.0, from_deg=0.0, duration_s=0.2, options=QUIET)
    vm, em = v.metrics, e.metrics
    assert vm["rise_time_s"] > 2.0 * em["rise_time_s"]
    assert vm["settling_time_s"] > em["settling_time_s"]
    # tens to hundreds of ms, as published electro-hydraulic pump controls; flow-limited, no overshoot
    assert 0.05 < vm["settling_time_s"] < 0.5
    assert vm["overshoot_pct"] < 2.0
    assert vm["peak_spool_opening"] <= 1.1
    assert vm["min_pressure_pa"] > 0.0 and vm["peak_pressure_pa"] < paper_params.valve.supply_pressure_pa
    # the plate's rate stays below the valve's no-load flow limit Q0 / (A l)
    from swashplate.systems.models.valve_controlled import valve_gains

    assert vm["peak_rate_deg_s"] < math.degrees(valve_gains(paper_params).max_plate_rate_rad_s)


def test_cli_valve_step_and_bode(run_cli, tmp_path):
    code, out, err = run_cli("valve-step", "--out", tmp_path / "vs", "--duration-s", "0.3")
    assert code == 0, err
    assert {"trace.csv", "metrics.json", "step.png"} <= {p.name for p in (tmp_path / "vs").iterdir()}
    code, out, err = run_cli("bode", "--out", tmp_path / "bd", "--mechanism", "valve", "--amplitude-deg", "0.5,5",
                             "--f-min-hz", "3", "--f-max-hz", "20", "--points", "3")
    assert code == 0, err
    names = {p.name for p in (tmp_path / "bd").iterdir()}
    assert {"bode.csv", "metrics.json", "bode.png", "bode.svg"} <= names
    import json

    m = json.loads((tmp_path / "bd" / "metrics.json").read_text())
    assert set(m["mechanisms"]["valve"]["sine"]) == {"0.5deg", "5deg"}
    header = (tmp_path / "bd" / "bode.csv").read_text().splitlines()[0]
    assert header.startswith("frequency_hz,valve_linear_gain_db")
    code, out, err = run_cli("bode", "--out", tmp_path / "bad", "--amplitude-deg", "12")
    assert code == 2 and "amplitude" in err and err.count("\n") == 1
    assert not (tmp_path / "bad").exists()
