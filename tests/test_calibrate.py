"""swashplate calibrate: a tiny budget end to end; the written file loads and stays within the plausible bounds."""

import json

import numpy as np

from swashplate.experiments.calibrate import CALIBRATED, TARGETS, Evaluation
from swashplate.params import load_parameters


def test_residuals_are_relative_to_the_paper_targets():
    e = Evaluation(em_settling_time_s=0.09, em_gain_db_at_target=-3.0, valve_gain_db_at_target=-6.0)
    np.testing.assert_allclose(e.residuals(), [(0.09 - TARGETS["em_settling_time_s"]) / 0.06, 0.0, -1.0])


def test_calibrate_writes_a_loadable_file_within_bounds(tmp_path, run_cli):
    out = tmp_path / "cal"
    code, stdout, err = run_cli("calibrate", "--out", out, "--particles", 2, "--iterations", 1, "--workers", 1,
                                "--skip-overshoot")
    assert code == 0, err
    p = load_parameters(out / "calibrated.toml")
    rep = json.loads((out / "calibration.json").read_text())
    for (name, lo, hi, _), row in zip(CALIBRATED, rep["calibrated"], strict=True):
        sec, fld = name.split(".")
        v = getattr(getattr(p, sec), fld)
        assert lo <= v <= hi
        assert row["after"] == v
    text = (out / "calibrated.toml").read_text()
    assert text.count("[T] calibrated") == len(CALIBRATED) + 1  # + the valve stroke tied to the lever
    assert len(rep["after"]["residuals"]) == 3 and rep["cost"] >= 0
    # the reported cost is the re-evaluated fit's: the runs are deterministic
    assert rep["cost"] == sum(r * r for r in rep["after"]["residuals"])
