"""``params --config`` opens every referenced CSV; unusual values print one ``warning:`` line; the valve
baseline's own check is reported, not fatal, for the electromechanical experiments."""

from __future__ import annotations

import pytest

from swashplate.cli import main
from swashplate.errors import DataError
from swashplate.params import check_referenced_files, load_parameters, template_with_values


def _config(tmp_path, values, csv=None):
    if csv is not None:
        (tmp_path / csv[0]).write_text(csv[1])
    f = tmp_path / "mine.toml"
    f.write_text(template_with_values(values, "test", validate=False))
    return f


CASES = [
    ({"load.kind": "table", "load.table_csv": "m.csv"}, None, r"load\.table_csv: .*m\.csv: file not found"),
    ({"load.kind": "table", "load.table_csv": "m.csv"}, ("m.csv", "time_s,torque\n0,1\n1,2\n"),
     r"load\.table_csv: .*missing column\(s\) moment_nm"),
    ({"load.kind": "table", "load.table_csv": "m.csv"}, ("m.csv", "time_s,moment_nm\n1,1\n0,2\n"),
     r"load\.table_csv: .*time_s must increase strictly"),
    ({"circuit.speed_table_csv": "s.csv"}, None, r"circuit\.speed_table_csv: .*s\.csv: file not found"),
    ({"circuit.speed_table_csv": "s.csv"}, ("s.csv", "time_s,speed_rad_s\n0,1\n1,2\n"),
     r"circuit\.speed_table_csv: .*missing column\(s\) speed_rpm"),
    ({"valve_plate.kind": "table", "valve_plate.table_csv": "v.csv"}, ("v.csv", "angle_deg,area_suction_m2\n0,1\n"),
     r"valve_plate\.table_csv: .*missing column\(s\) area_delivery_m2"),
    ({"valve_plate.kind": "table", "valve_plate.table_csv": "v.csv"},
     ("v.csv", "angle_deg,area_suction_m2,area_delivery_m2\n0,1e-4,0\n400,0,1e-4\n"),
     r"valve_plate\.table_csv: .*angle_deg must lie within \[0, 360\)"),
]


@pytest.mark.parametrize(("values", "csv", "pattern"), CASES)
def test_params_config_checks_every_referenced_csv(tmp_path, capsys, values, csv, pattern):
    import re

    f = _config(tmp_path, values, csv)
    with pytest.raises(DataError, match=pattern):
        check_referenced_files(load_parameters(f))
    assert main(["params", "--config", str(f)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and re.search(pattern, err), err


def test_params_config_reports_a_good_table(tmp_path, capsys):
    f = _config(tmp_path, {"load.kind": "table", "load.table_csv": "m.csv"},
                ("m.csv", "time_s,moment_nm\n0,1\n0.5,2\n1,0\n"))
    assert main(["params", "--config", str(f)]) == 0
    assert "load.table_csv: 3 rows" in capsys.readouterr().out


def test_unusual_value_prints_one_warning_line_and_runs(tmp_path, capsys):
    f = _config(tmp_path, {"valve_cylinder.spring_stiffness_n_per_m": 40.0})
    assert main(["params", "--config", str(f)]) == 0
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: valve_cylinder.spring_stiffness_n_per_m = 40.0")


def test_unit_slip_in_a_file_is_exit_2_naming_it(tmp_path, capsys):
    f = _config(tmp_path, {"double_nut.catalogue_rigidity_n_per_m": 120.0})
    assert main(["params", "--config", str(f)]) == 2
    err = capsys.readouterr().err
    assert err == ("error: double_nut.catalogue_rigidity_n_per_m = 120.0: implausible (expected 1e7 to 1e10 N/m); "
                   "looks like N/um; give N/m (1.2e8)\n")


def test_long_lever_is_valid_but_not_for_the_valve_baseline(tmp_path, capsys):
    f = _config(tmp_path, {"swash_plate.lever_m": 0.12})
    assert main(["params", "--config", str(f)]) == 0
    out = capsys.readouterr().out
    assert "valid" in out and "not usable for the valve-controlled baseline" in out and "half_stroke_m" in out
    out_dir = tmp_path / "v"
    assert main(["valve-step", "--config", str(f), "--out", str(out_dir), "--duration-s", "0.05"]) == 2
    err = capsys.readouterr().err
    assert "valve_cylinder.half_stroke_m" in err and not out_dir.exists()
