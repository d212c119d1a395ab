"""``pump`` takes its operating point from [circuit] (speed, pressure, speed table) unless a flag overrides it."""

from __future__ import annotations

import json
import math

import pytest

from swashplate.cli import main
from swashplate.experiments.pump import run_pump
from swashplate.params import load_parameters, template_with_values
from swashplate.solve import SolverOptions

FAST = SolverOptions(progress=False, sample_rate_hz=50_000)
RPM = 1200.0
MPA = 20.0


@pytest.fixture(scope="module")
def config(tmp_path_factory):
    d = tmp_path_factory.mktemp("pumpcfg")
    text = template_with_values(
        {"circuit.shaft_speed_rad_s": RPM * math.pi / 30, "circuit.delivery_pressure_pa": MPA * 1e6}, "test"
    )
    (d / "mine.toml").write_text(text)
    (d / "speed.csv").write_text("time_s,speed_rpm\n0,1000\n1,1000\n")
    table = template_with_values(
        {"circuit.speed_table_csv": "speed.csv", "circuit.delivery_pressure_pa": MPA * 1e6}, "test"
    )
    (d / "table.toml").write_text(table)
    return d


def test_run_pump_defaults_to_the_circuit_section(config):
    run = run_pump(load_parameters(config / "mine.toml"), angle_deg=18, duration_s=0.2, options=FAST)
    s = run.summary
    assert s["shaft_speed_rpm"] == pytest.approx(RPM, rel=1e-6)
    assert s["speed_from"] == "circuit.shaft_speed_rad_s" and s["pressure_from"] == "circuit.delivery_pressure_pa"
    # the loading valve holds the configured pressure (its override adds well under 1 MPa at this flow)
    assert s["mean_delivery_pressure_mpa"] == pytest.approx(MPA, abs=1.0)
    assert s["mean_delivery_pressure_mpa"] < 30.0  # the configured pressure, not a 35 MPa flag default


def test_flags_override_the_config(config):
    run = run_pump(load_parameters(config / "mine.toml"), speed_rpm=1500, pressure_mpa=10, angle_deg=18,
                   duration_s=0.2, options=FAST)
    assert run.summary["shaft_speed_rpm"] == pytest.approx(1500, rel=1e-6)
    assert run.summary["mean_delivery_pressure_mpa"] == pytest.approx(10, abs=1.0)
    assert run.summary["speed_from"] == "--speed-rpm"


def test_speed_table_is_used(config):
    run = run_pump(load_parameters(config / "table.toml"), angle_deg=18, duration_s=0.2, options=FAST)
    assert run.summary["shaft_speed_rpm"] == pytest.approx(1000, rel=1e-3)
    assert run.summary["speed_from"] == "circuit.speed_table_csv"


def test_cli_pump_honours_config(config, tmp_path):
    out = tmp_path / "o"
    rc = main(["pump", "--config", str(config / "mine.toml"), "--out", str(out), "--duration-s", "0.2",
               "--sample-rate-hz", "50000"])
    assert rc == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["shaft_speed_rpm"] == pytest.approx(RPM, rel=1e-6)
    assert s["requested_pressure_mpa"] == pytest.approx(MPA)


def test_zero_config_speed_is_a_clear_error(config):
    p = load_parameters(config / "mine.toml").replaced(**{"circuit.shaft_speed_rad_s": 0.0})
    from swashplate.errors import ConfigError

    with pytest.raises(ConfigError, match=r"circuit\.shaft_speed_rad_s = 0\.0: .*--speed-rpm"):
        run_pump(p, angle_deg=18, duration_s=0.2, options=FAST)
