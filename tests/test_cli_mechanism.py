"""The CLI of the mechanism: outputs, and bad input as one-line errors with exit code 2."""

import json

import numpy as np

from swashplate.io import read_csv_columns

REQUIRED = ("time_s", "command_deg", "swash_angle_deg", "nut_position_m", "motor_speed_rad_s", "motor_current_a",
            "motor_voltage_v", "drive_force_n", "friction_force_n", "stiffness_n_per_m")


def test_step_writes_trace_metrics_and_plot(tmp_path, run_cli):
    out = tmp_path / "step"
    code, stdout, stderr = run_cli("step", "--target-deg", 18, "--duration-s", 0.15, "--out", out)
    assert code == 0, stderr
    cols = read_csv_columns(out / "trace.csv", REQUIRED)
    assert cols["command_deg"][-1] == 18.0
    assert abs(cols["swash_angle_deg"][-1] - 18.0) < 0.1
    m = json.loads((out / "metrics.json").read_text())
    for k in ("rise_time_s", "settling_time_s", "overshoot_pct", "steady_state_error_deg", "peak_current_a"):
        assert np.isfinite(m[k])
    assert (out / "step.png").stat().st_size > 10_000
    assert (out / "trace.mat").exists()
    assert "rise" in stdout


def test_negative_step_and_no_friction(tmp_path, run_cli):
    out = tmp_path / "neg"
    code, _, err = run_cli("step", "--target-deg", -10, "--from-deg", 5, "--duration-s", 0.15, "--no-friction",
                           "--out", out)
    assert code == 0, err
    cols = read_csv_columns(out / "trace.csv", REQUIRED)
    assert np.all(cols["friction_force_n"] == 0)
    assert abs(cols["swash_angle_deg"][-1] + 10) < 0.1
    assert cols["swash_angle_deg"][0] == 5.0


def _assert_clean_failure(code, out, err, pattern, outdir):
    assert code == 2
    lines = [ln for ln in err.strip().splitlines() if ln]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert pattern in lines[0], lines[0]
    assert not outdir.exists() or not any(outdir.iterdir())


def test_bad_config_fails_cleanly_and_writes_nothing(tmp_path, run_cli):
    cfg = tmp_path / "bad.toml"
    code, _, _ = run_cli("params", "--dump", cfg)
    assert code == 0
    text = cfg.read_text().replace("nut_mass_kg = 1.0", "nut_mass_kg = -1.0")
    cfg.write_text(text)
    out = tmp_path / "o"
    code, stdout, err = run_cli("step", "--config", cfg, "--out", out)
    _assert_clean_failure(code, stdout, err, "double_nut.nut_mass_kg = -1.0", out)


def test_out_of_range_target_fails_cleanly(tmp_path, run_cli):
    out = tmp_path / "o"
    code, stdout, err = run_cli("step", "--target-deg", 25, "--out", out)
    _assert_clean_failure(code, stdout, err, "--target-deg = 25.0", out)


def test_dumped_template_is_accepted(tmp_path, run_cli):
    cfg = tmp_path / "mine.toml"
    assert run_cli("params", "--dump", cfg)[0] == 0
    code, stdout, err = run_cli("params", "--config", cfg)
    assert code == 0, err
    assert "valid" in stdout and "K_T" in stdout


def test_missing_config_file(tmp_path, run_cli):
    code, _, err = run_cli("step", "--config", tmp_path / "nope.toml", "--out", tmp_path / "o")
    _assert_clean_failure(code, "", err, "parameter file not found", tmp_path / "o")


def test_load_table_input(tmp_path, run_cli):
    table = tmp_path / "moment.csv"
    t = np.linspace(0, 0.2, 201)
    table.write_text("time_s,moment_nm\n" + "\n".join(f"{a},{-50 + 20 * np.sin(2 * np.pi * 50 * a)}" for a in t))
    cfg = tmp_path / "c.toml"
    run_cli("params", "--dump", cfg)
    cfg.write_text(cfg.read_text().replace('kind = "constant"', 'kind = "table"').replace('table_csv = ""',
                                                                                           'table_csv = "moment.csv"'))
    out = tmp_path / "o"
    code, _, err = run_cli("step", "--config", cfg, "--duration-s", 0.1, "--out", out)
    assert code == 0, err
    cols = read_csv_columns(out / "trace.csv", ("time_s", "load_moment_nm"))
    assert np.ptp(cols["load_moment_nm"]) > 30
    # a broken table is a one-line error naming the row
    table.write_text("time_s,moment_nm\n0,1\n0.1,abc\n")
    code, _, err = run_cli("step", "--config", cfg, "--duration-s", 0.1, "--out", tmp_path / "o2")
    _assert_clean_failure(code, "", err, "row 3, column moment_nm", tmp_path / "o2")
