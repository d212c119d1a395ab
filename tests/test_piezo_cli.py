"""CLI of the piezo work: outputs on success; one-line errors, exit code 2, nothing written on failure."""

from __future__ import annotations

import json

import numpy as np
import pytest

from swashplate.cli import main


def _write(path, header, rows):
    with open(path, "w") as fh:
        fh.write(header + "\n")
        for r in rows:
            fh.write(",".join(str(x) for x in r) + "\n")


def _good_rows(n=300):
    t = np.arange(n) / 1000.0
    u = 30 + 30 * np.sin(2 * np.pi * 5 * t)
    f = 8.25 * u
    return [[a, b, c] for a, b, c in zip(t, u, f, strict=True)]


def _err(capsys, argv):
    code = main(argv)
    cap = capsys.readouterr()
    assert code == 2, cap
    lines = [ln for ln in cap.err.strip().splitlines() if ln]
    assert len(lines) == 1 and lines[0].startswith("error: "), cap.err
    assert "Traceback" not in cap.err
    return lines[0]


def _rows_with(rows, i, col, value):
    rows = [list(r) for r in rows]
    rows[i][col] = value
    return rows


CASES = {
    "missing_column": ("time_s,voltage_v,force", _good_rows(), "force_n"),
    "no_header": (None, _good_rows(), "header"),
    "non_numeric": ("time_s,voltage_v,force_n", _rows_with(_good_rows(), 10, 1, "abc"), "row 12"),
    "nan": ("time_s,voltage_v,force_n", _rows_with(_good_rows(), 20, 2, "nan"), "row 22"),
    "too_few": ("time_s,voltage_v,force_n", _good_rows(150), "at least 200"),
    "non_monotonic": ("time_s,voltage_v,force_n", _rows_with(_good_rows(), 50, 0, 0.0001), "row 52"),
    "uneven": ("time_s,voltage_v,force_n", _rows_with(_good_rows(), 100, 0, 0.1003), "row 102"),
    "constant_voltage": ("time_s,voltage_v,force_n", [[r[0], 5.0, r[2]] for r in _good_rows()], "never moves"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_identify_data_errors(tmp_path, capsys, case):
    header, rows, needle = CASES[case]
    data = tmp_path / "d.csv"
    if header is None:
        _write(data, ",".join(str(x) for x in rows[0]), rows[1:])
    else:
        _write(data, header, rows)
    out = tmp_path / "out"
    msg = _err(capsys, ["identify", str(data), "--out", str(out), "--iterations", "2", "--particles", "4"])
    assert needle in msg, msg
    assert not out.exists()


def test_identify_other_errors(tmp_path, capsys):
    out = tmp_path / "out"
    assert "not found" in _err(capsys, ["identify", str(tmp_path / "nope.csv"), "--out", str(out)])
    data = tmp_path / "d.csv"
    _write(data, "time_s,voltage_v,force_n,extra", [r + [1] for r in _good_rows()])
    assert "--algorithm" in _err(capsys, ["identify", str(data), "--out", str(out), "--algorithm", "fancy"])
    assert "measure" in _err(capsys, ["identify", str(data), "--out", str(out), "--measure", "max"])
    assert not out.exists()


def test_experiment_identify_compare_control(tmp_path, capsys):
    data = tmp_path / "exp.csv"
    assert main(["piezo-experiment", "--out", str(data), "--noise-n", "0.5", "--seed", "3"]) == 0
    head = data.read_text().splitlines()
    assert head[0] == "time_s,voltage_v,force_n" and len(head) == 3001
    import scipy.io

    mat = scipy.io.loadmat(tmp_path / "exp.mat", simplify_cells=True)
    assert mat["units"]["force_n"] == "N" and mat["force_n"].size == 3000
    out = tmp_path / "id"
    assert main(["identify", str(data), "--out", str(out), "--iterations", "40", "--particles", "20", "--seed", "1"]) == 0
    cap = capsys.readouterr().out
    assert "fitness = sqrt(mean(" in cap  # the definition is printed with the result
    summary = [line for line in cap.splitlines() if line.startswith("result: ")]
    assert len(summary) == 1 and "PSO" in summary[0] and "converged" in summary[0]
    res = json.loads((out / "identified.json").read_text())
    for k in ("algorithm", "params", "fitness", "fitness_definition", "rmse_n", "iterations", "evaluations", "seed",
              "reference_fit"):
        assert k in res
    assert set(res["params"]) == {"k1", "k2", "dp", "alpha", "beta", "lambda"}
    assert res["fitness"] >= res["reference_fit"]["fitness"] and res["evaluations"] == 20 * 41
    assert (out / "convergence.png").stat().st_size > 1000 and (out / "loop.png").stat().st_size > 1000
    cmp_dir = tmp_path / "cmp"
    assert main(["pso-compare", str(data), "--seeds", "3", "--out", str(cmp_dir), "--iterations", "20",
                 "--particles", "10"]) == 0
    c = json.loads((cmp_dir / "comparison.json").read_text())
    assert set(c["variants"]) == {"improved", "standard"} and "verdict" in c
    assert (cmp_dir / "curves.csv").read_text().splitlines()[0].startswith("iteration,improved_seed0")
    assert (cmp_dir / "comparison.png").exists()
    ctl = tmp_path / "ctl"
    assert main(["piezo-control", "--out", str(ctl)]) == 0
    m = json.loads((ctl / "metrics.json").read_text())["metrics"]
    assert m["nominal"]["sine"]["ff"]["rms_error_n"] < 1e-6
    assert (ctl / "control.png").exists()


def test_experiment_errors(tmp_path, capsys):
    assert "--noise-n" in _err(capsys, ["piezo-experiment", "--out", str(tmp_path / "x.csv"), "--noise-n", "-1"])
    assert "folder" in _err(capsys, ["piezo-experiment", "--out", str(tmp_path)])
    assert not (tmp_path / "x.csv").exists()
