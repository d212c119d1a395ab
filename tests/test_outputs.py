"""Outputs others can use: run records in every JSON, MAT files MATLAB opens as a struct with units, a
time-indexed DataFrame, identify's choice between the PSO and the reference fit, and the CSV row limit."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest
import scipy.io

from swashplate import __version__, io
from swashplate.cli import main
from swashplate.errors import DataError
from swashplate.params import default_parameters, load_parameters, template_text
from swashplate.solve import SolverOptions
from swashplate.systems.models.electromechanical import MECHANISM_AUTO_ATOL_SCALE

RUN_KEYS = {"package", "version", "command_line", "config", "seed", "solver", "solver_stats"}


@pytest.fixture(scope="module")
def step_out(tmp_path_factory):
    d = tmp_path_factory.mktemp("step")
    cfg = d / "mine.toml"
    cfg.write_text(template_text())
    out = d / "out"
    argv = ["step", "--config", str(cfg), "--out", str(out), "--target-deg", "5", "--duration-s", "0.05",
            "--sample-rate-hz", "2000"]
    assert main(argv) == 0
    return cfg, out, argv


def test_step_json_carries_the_full_run_record(step_out):
    cfg, out, argv = step_out
    rec = json.loads((out / "metrics.json").read_text())["run_record"]
    assert RUN_KEYS <= set(rec)
    assert rec["version"] == __version__
    assert rec["command_line"] == ["swashplate", *argv]
    assert rec["config"]["path"] == str(cfg.resolve())
    assert rec["config"]["sha256"] == hashlib.sha256(cfg.read_bytes()).hexdigest()
    assert rec["config"]["parameters"] == json.loads(json.dumps(load_parameters(cfg).as_dict()))
    assert rec["solver"]["method"] == "auto" and rec["solver"]["sample_rate_hz"] == 2000
    # auto: the mechanism's own choice, Rodas4 at atol x MECHANISM_AUTO_ATOL_SCALE (systems/models/electromechanical.py)
    assert rec["solver_stats"]["method"] == "Rodas4" and rec["solver_stats"]["atol_scale"] == pytest.approx(MECHANISM_AUTO_ATOL_SCALE)
    assert rec["solver_stats"]["steps"] > 0


def test_step_mat_is_a_struct_with_units_and_time(step_out):
    _, out, _ = step_out
    m = scipy.io.loadmat(out / "trace.mat", simplify_cells=True)
    names = list(m["signal_names"])
    assert names[0] == "time_s" and "swash_angle_deg" in names
    assert m["units"]["time_s"] == "s" and m["units"]["swash_angle_deg"] == "deg"
    csv = io.read_csv_columns(out / "trace.csv", ("time_s", "swash_angle_deg"))
    np.testing.assert_allclose(m["time_s"], csv["time_s"], rtol=1e-9)
    np.testing.assert_allclose(m["swash_angle_deg"], csv["swash_angle_deg"], rtol=1e-8, atol=1e-12)
    assert m["info"]["version"] == __version__


def test_result_round_trip_mat_and_pandas(tmp_path):
    from swashplate.experiments.step import run_step

    res = run_step(default_parameters(), target_deg=2.0, duration_s=0.02,
                   options=SolverOptions(progress=False, sample_rate_hz=2000)).result
    res.to_mat(tmp_path / "r.mat")
    m = scipy.io.loadmat(tmp_path / "r.mat", simplify_cells=True)
    assert list(m["signal_names"]) == ["time_s", *res.signals]  # the names as written, e.g. 'command.value'
    for name in res.signals:
        var = io.mat_name(name)  # a MATLAB identifier: 'command.value' -> 'command_value'
        np.testing.assert_allclose(m[var], res[name], rtol=1e-15, atol=0)
        assert m["units"][var] == res.units[name]
    np.testing.assert_allclose(m["time_s"], res.time_s, rtol=1e-15)
    df = res.to_pandas()
    assert df.index.name == "time_s"
    np.testing.assert_allclose(df.index.to_numpy(), res.time_s)
    np.testing.assert_allclose(df["swash_angle_deg"].to_numpy(), res["swash_angle_deg"])
    assert df.attrs["units"]["swash_angle_deg"] == "deg" and df.attrs["units"]["time_s"] == "s"
    assert set(df.columns) == set(res.signals)


def test_every_json_gets_at_least_the_minimal_record(tmp_path):
    io.write_json(tmp_path / "a.json", {"x": 1})
    rec = json.loads((tmp_path / "a.json").read_text())["run_record"]
    assert rec["version"] == __version__ and "command_line" in rec


def test_identify_reports_the_better_fit_and_flags_an_unconverged_pso():
    from swashplate.experiments.piezo import identify, measurement_from_columns, simulate_experiment

    p = default_parameters()
    meas = measurement_from_columns(simulate_experiment(p, seed=0))
    res = identify(meas, p, "improved", seed=0, n_particles=4, n_iterations=3)  # far too small a budget
    ref = res["reference_fit"]
    assert res["pso"]["converged"] is False
    assert res["pso"]["fitness"] > ref["fitness"]
    assert res["result_from"] == "reference_fit"
    assert res["params"] == ref["params"] and res["fitness"] == ref["fitness"]
    line = res["summary_line"]
    assert "\n" not in line and "reference fit" in line and "NOT converged" in line


def test_identify_keeps_the_pso_when_it_is_as_good():
    import dataclasses

    from swashplate.experiments import piezo as ex

    p = default_parameters()
    meas = ex.measurement_from_columns(ex.simulate_experiment(p, seed=0))
    ref = ex._reference(meas, p, p.pso.measure)
    worse = dataclasses.replace(ref, fitness=10.0)  # a reference the PSO beats
    res = ex.identify(meas, p, "improved", seed=0, n_particles=4, n_iterations=3, reference=worse)
    assert res["result_from"] == "pso" and res["params"] == res["pso"]["params"]
    assert res["pso"]["converged"] is True  # within 1.05 x a (worse) reference


def test_csv_row_limit_stops_reading_with_the_limit_stated(tmp_path):
    f = tmp_path / "big.csv"
    f.write_text("time_s,voltage_v,force_n\n" + "".join(f"{i},1,2\n" for i in range(101)))
    with pytest.raises(DataError, match=r"more than 100 data rows \(row 102\); the limit is 100: decimate"):
        io.read_csv_columns(f, ("time_s", "voltage_v", "force_n"), max_rows=100, limit_hint="decimate")
    assert io.read_csv_columns(f, ("time_s",), max_rows=101)["time_s"].size == 101


def test_identify_states_its_sample_limit(tmp_path, monkeypatch):
    from swashplate.identify import data

    monkeypatch.setattr(data, "MAX_SAMPLES", 300)
    f = tmp_path / "long.csv"
    f.write_text("time_s,voltage_v,force_n\n" + "".join(f"{i / 1000},{np.sin(i / 50)},{i % 7}\n" for i in range(400)))
    with pytest.raises(DataError, match=r"more than 300 data rows.*decimate"):
        data.read_measurement(f)


def test_non_utf8_csv_is_a_data_error(tmp_path):
    f = tmp_path / "latin1.csv"
    f.write_bytes("time_s,voltage_v,force_n\n0,1,2\n1,1,\xe9\n".encode("latin-1"))
    with pytest.raises(DataError, match="not UTF-8"):
        io.read_csv_columns(f, ("time_s", "voltage_v", "force_n"))
