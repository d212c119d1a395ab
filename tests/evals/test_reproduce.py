"""The README's main job: `swashplate reproduce` — every number from a run, reproducible, report in a browser."""

import json
import os
import re
import shutil
import subprocess
import tempfile

import pytest

from swashplate.experiments.reproduce import SUMMARY_KEYS
from swashplate.report.html import SUMMARY_ROWS

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory):
    from swashplate.cli import main

    out = tmp_path_factory.mktemp("repro") / "out"
    assert main(["reproduce", "--out", str(out), "--pso-seeds", "3", "--seed", "7"]) == 0
    return out


def test_summary_has_every_key_computed(reproduction):
    s = json.loads((reproduction / "summary.json").read_text())
    for k in SUMMARY_KEYS:
        assert isinstance(s[k], float), k
    # the paper's orderings that our physics reproduces
    assert s["em_response_time_s"] < s["valve_response_time_s"]
    assert s["em_cutoff_hz"] > s["valve_cutoff_hz"]
    assert s["em_phase_margin_deg"] > s["valve_phase_margin_deg"]
    assert s["pso_fitness_improved"] >= s["pso_fitness_reference"] * (1 - 1e-12)
    assert s["pso_fitness_standard"] >= s["pso_fitness_reference"] * (1 - 1e-12)
    # the calibrated column: the same keys, computed on paper_calibrated.toml (the lever and loop values moved)
    cal = s["calibrated"]
    assert set(SUMMARY_KEYS) <= set(cal)
    assert all(isinstance(cal[k], float) for k in SUMMARY_KEYS)
    assert cal["em_response_time_s"] != s["em_response_time_s"]
    assert cal["pso_fitness_improved"] == s["pso_fitness_improved"]  # not rerun: it does not depend on them
    # the paper-like controller's windup makes the overshoot; our cascade does not overshoot
    assert s["switching_overshoot_paper_controller_pct"] >= 15.0
    assert s["switching_overshoot_pct"] <= 1.0
    assert s["switching_unloaded_time_compensated_s"] <= 0.7 * s["switching_unloaded_time_s"]


def test_every_figure_has_png_svg_and_data(reproduction):
    dirs = [d for d in reproduction.iterdir() if d.is_dir()]
    assert len(dirs) >= 8
    for d in dirs:
        pngs = list(d.glob("*.png"))
        assert pngs, d
        for p in pngs:
            assert p.with_suffix(".svg").exists()
            assert p.stat().st_size > 5000
        assert list(d.glob("*.csv")), d
        json.loads((d / "numbers.json").read_text())
    assert not list(reproduction.parent.glob(".*"))  # no temporary folders left behind


def test_same_seed_gives_the_same_numbers(reproduction, tmp_path):
    from swashplate.cli import main

    full = json.loads((reproduction / "summary.json").read_text())
    out = tmp_path / "again"
    assert main(["reproduce", "--out", str(out), "--pso-seeds", "3", "--seed", "7", "--only",
                 "hysteresis,friction,switching", "--workers", "1", "--no-calibrated"]) == 0
    again = json.loads((out / "summary.json").read_text())
    for k in ("pso_fitness_standard", "pso_fitness_improved", "switching_overshoot_pct",
              "switching_settling_time_compensated_s", "friction_overshoot_pct"):
        assert again[k] == full[k], k
    # rerunning into the same folder replaces this run's files and touches nothing else (nothing lost)
    (out / "notes.txt").write_text("mine")
    assert main(["reproduce", "--out", str(out), "--pso-seeds", "3", "--seed", "7", "--only", "friction",
                 "--workers", "1", "--no-calibrated"]) == 0
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["friction", "hysteresis", "switching"]
    assert (out / "notes.txt").read_text() == "mine"
    assert list(json.loads((out / "summary.json").read_text())["experiment_wall_times_s"]) == ["friction"]


def test_bad_experiment_name_fails_cleanly(tmp_path, run_cli):
    code, _, err = run_cli("reproduce", "--out", tmp_path / "x", "--only", "nope")
    assert code == 2 and "no such experiment" in err and "Traceback" not in err
    assert not (tmp_path / "x").exists()


def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    if os.environ.get("CI"):
        pytest.fail("no chromium in CI: .ci/run installs Debian's chromium for this test")
    pytest.skip("chromium not installed (make test installs it where it can)")


def test_report_opens_in_a_real_browser(reproduction):
    exe = _chromium()
    page = (reproduction / "report.html").resolve()
    with tempfile.TemporaryDirectory() as profile:
        dom = subprocess.run(
            [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={profile}", "--virtual-time-budget=10000", "--dump-dom", page.as_uri()],
            capture_output=True, text=True, timeout=180, check=True,
        ).stdout
    body = re.search(r"<body([^>]*)>", dom).group(1)
    n_img = int(re.search(r'data-images="(\d+)"', body).group(1))
    n_ok = int(re.search(r'data-images-loaded="(\d+)"', body).group(1))
    assert n_img >= 10 and n_ok == n_img  # every figure decoded by the browser
    table = dom[dom.index("id=\"summary-table\""):]
    table = table[: table.index("</table>")]
    rows = re.findall(r"<tr data-key=\"(\w+)\">(.*?)</tr>", table, flags=re.S)
    assert [k for k, _ in rows] == list(SUMMARY_ROWS)
    for key, row in rows:
        cells = re.findall(r"<td[^>]*>(.*?)</td>", row, flags=re.S)
        assert cells[2] not in ("", "n/a"), key
