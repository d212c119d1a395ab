"""Studies on a local Dask cluster of 2 workers: results equal direct calls, a killed worker loses no case, an
interrupted study resumes without recomputing, the CLI on an existing scheduler, and tuning through the same path."""

from __future__ import annotations

import json
import math
import os
import signal
import time
import tomllib

import numpy as np
import pandas as pd
import pytest

from swashplate.study import parse_spec, run_study

pytestmark = pytest.mark.slow

SPEC = """
[study]
name = "test sweep"
experiment = "step"
metrics = ["overshoot_pct", "settling_time_s", "rise_time_s", "peak_current_a", "settled_within_trace"]
[experiment]
duration_s = {duration}
[cases]
method = "grid"
[cases.parameters]
"controller.position_bandwidth_hz" = {bandwidths}
"friction.static_n" = {static}
"""


def make_spec(duration=0.1, bandwidths=(8.0, 10.0, 12.0, 15.0, 18.0, 22.0, 26.0, 30.0), static=(30.0, 60.0, 80.0)):
    text = SPEC.format(duration=duration, bandwidths=list(bandwidths), static=list(static))
    return parse_spec(tomllib.loads(text), source="test_sweep.toml")


@pytest.fixture(scope="module")
def client():
    from distributed import Client

    from swashplate.study.runner import local_cluster

    cluster = local_cluster(2)
    c = Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def read_log(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


def same(a, b):
    return (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)) or a == b


def test_every_case_recorded_with_the_metrics_of_a_direct_call(client, tmp_path, paper_params):
    from swashplate.experiments.step import run_step
    from swashplate.solve import SolverOptions

    spec = make_spec()
    assert len(spec.cases) == 24
    out = run_study(spec, tmp_path, client=client, progress=False)
    assert (out.total, out.computed, out.skipped, out.ok, out.failed, out.lost) == (24, 24, 0, 16, 8, 0)
    assert out.workers == 2
    csv = pd.read_csv(tmp_path / "results.csv")
    pq = pd.read_parquet(tmp_path / "results.parquet")
    assert list(pq["case_index"]) == list(range(24)) and len(csv) == 24
    assert {"status", "error", "wall_time_s", "controller.position_bandwidth_hz", "friction.static_n"} <= set(pq)
    opts = SolverOptions(progress=False)
    for case, (_, row) in zip(spec.cases, pq.iterrows(), strict=True):
        assert row["case_key"] == case.key
        if case.inputs["friction.static_n"] < paper_params.friction.coulomb_n:  # fails its cross-field check
            assert row["status"] == "failed"
            assert "friction.static_n = 30.0: must be >= friction.coulomb_n" in row["error"]
            assert pd.isna(row["overshoot_pct"])
            continue
        assert row["status"] == "ok" and pd.isna(row["error"])
        direct = run_step(paper_params.replaced(**case.inputs), target_deg=18.0, duration_s=0.1, options=opts).metrics
        for m in spec.metrics:
            assert same(direct[m], bool(row[m]) if isinstance(direct[m], bool) else float(row[m])), (m, case.inputs)
            c = csv.loc[case.index, m]
            assert same(float(direct[m]), float(c)), (m, "csv")
    # the sweep varies the settling time as the bandwidth varies
    ok = pq[pq.status == "ok"]
    assert ok["settling_time_s"].nunique() > 4


def test_worker_killed_mid_study_loses_no_case(client, tmp_path):
    spec = make_spec(duration=5.0, static=(60.0, 80.0, 100.0))  # long enough that cases finish after the kill
    killed = {}

    def kill_one(row):
        if not killed:
            pids = client.run(os.getpid)
            addr, pid = sorted(pids.items())[0]
            os.kill(pid, signal.SIGKILL)  # the nanny restarts it; the scheduler reruns its cases
            killed.update(addr=addr, pid=pid, at=time.time())

    out = run_study(spec, tmp_path, client=client, progress=False, on_row=kill_one)
    assert killed
    rows = read_log(tmp_path / "cases.jsonl")
    assert out.ok == out.total == 24 and out.lost == 0
    assert sorted(r["case_index"] for r in rows) == list(range(24))  # each case exactly once
    assert all(r["status"] == "ok" for r in rows)
    after = [r for r in rows if r["finished_at"] > killed["at"] + 0.5]
    assert after and all(not r["worker"].endswith(f":{killed['pid']}") for r in after)
    client.wait_for_workers(2, timeout=60)
    assert killed["pid"] not in client.run(os.getpid).values()


class Stop(Exception):
    pass


def test_interrupted_study_resumes_without_recomputing(client, tmp_path):
    spec = make_spec(static=(60.0, 80.0, 100.0))
    k = 7
    seen = []

    def stop_after_k(row):
        seen.append(row)
        if len(seen) == k:
            raise Stop

    with pytest.raises(Stop):
        run_study(spec, tmp_path, client=client, progress=False, on_row=stop_after_k)
    first = read_log(tmp_path / "cases.jsonl")
    assert len(first) == k
    assert len(pd.read_parquet(tmp_path / "results.parquet")) == k  # tables written on the way out
    out = run_study(spec, tmp_path, client=client, progress=False)
    assert (out.skipped, out.computed, out.ok) == (k, 24 - k, 24)
    rows = read_log(tmp_path / "cases.jsonl")
    assert rows[:k] == first  # the log is only appended to
    assert len({r["case_key"] for r in rows}) == len(rows) == 24  # no case computed twice
    again = run_study(spec, tmp_path, client=client, progress=False)
    assert (again.skipped, again.computed) == (24, 0)
    assert len(read_log(tmp_path / "cases.jsonl")) == 24
    # a truncated last line (a crash while writing) is ignored: that case runs again
    log = tmp_path / "cases.jsonl"
    text = log.read_text()
    log.write_text(text[: text.rstrip("\n").rfind("\n") + 1] + text.rstrip("\n").rsplit("\n", 1)[1][:30])
    redo = run_study(spec, tmp_path, client=client, progress=False)
    assert (redo.skipped, redo.computed) == (23, 1)


def test_cli_study_on_an_existing_scheduler_writes_the_report(client, tmp_path, run_cli):
    spec = tmp_path / "mc.toml"
    spec.write_text("""
[study]
name = "robustness"
experiment = "step"
metrics = ["overshoot_pct", "settling_time_s", "settled_within_trace"]
[experiment]
duration_s = 0.1
[cases]
method = "monte_carlo"
n = 20
seed = 5
[cases.parameters]
"friction.coulomb_n" = { distribution = "normal", std_rel = 0.2 }
"controller.position_bandwidth_hz" = { distribution = "uniform", low = 10.0, high = 25.0 }
""")
    out = tmp_path / "out"
    code, stdout, stderr = run_cli("study", spec, "--out", out, "--scheduler", client.scheduler.address,
                                   "--no-progress")
    assert code == 0, stderr
    assert "20 cases (0 already done, 20 run now): 20 ok" in stdout
    html = (out / "report.html").read_text()
    for anchor in ("sensitivity-table", "percentile-table", "histograms", "data:image/png;base64,"):
        assert anchor in html
    analysis = json.loads((out / "analysis.json").read_text())
    src = analysis["sensitivity"]["settling_time_s"]["src"]
    assert src["controller.position_bandwidth_hz"] < -0.5  # a faster position loop settles sooner
    p = analysis["percentiles"]["settling_time_s"]
    assert p["p5"] <= p["p50"] <= p["p95"]
    code, stdout, _ = run_cli("study", spec, "--out", out, "--scheduler", client.scheduler.address, "--no-progress")
    assert code == 0 and "(20 already done, 0 run now)" in stdout


def test_tune_through_the_same_path(client, tmp_path, paper_params):
    from swashplate.params import load_parameters
    from swashplate.study.tune import TuneSettings, tune

    res = tune(paper_params, TuneSettings(particles=4, iterations=2, duration_s=0.12, seed=1), tmp_path,
               client=client, progress=False)
    assert res["cost_after"] <= res["cost_before"]
    tuned = load_parameters(tmp_path / "tuned.toml")
    for name, g in res["gains"].items():
        section, field = name.split(".")
        assert getattr(getattr(tuned, section), field) == g["after"]
        assert g["lower"] <= g["after"] <= g["upper"] or g["after"] == g["before"]
    text = (tmp_path / "tuned.toml").read_text()
    assert text.count("# [T] tuned by swashplate tune") == 3
    saved = json.loads((tmp_path / "tune.json").read_text())
    assert saved["metrics_after"]["settling_time_s"] == pytest.approx(res["metrics_after"]["settling_time_s"])
    assert len(read_log(tmp_path / "evaluations.jsonl")) == res["simulations"] >= 4 * 3
    assert np.all(np.diff(saved["pso"]["history"]) <= 0)


def test_cli_study_on_the_embedded_cluster(tmp_path, run_cli):
    spec = tmp_path / "g.toml"
    spec.write_text(SPEC.format(duration=0.05, bandwidths=[10.0, 20.0], static=[60.0]))
    code, stdout, stderr = run_cli("study", spec, "--out", tmp_path / "out", "--workers", "1", "--no-progress")
    assert code == 0, stderr
    assert "2 cases (0 already done, 2 run now): 2 ok, 0 failed" in stdout
    assert len(pd.read_csv(tmp_path / "out" / "results.csv")) == 2


def test_an_interrupted_close_that_times_out_kills_the_workers_instead_of_raising():
    """Ctrl-C on a loaded machine: should the cluster's ``close(timeout=...)`` time out, the worker processes are
    killed and the one-line message stands (no traceback reaches the terminal)."""
    import subprocess
    import sys

    from swashplate.study.runner import _close_quickly

    worker = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    calls = []

    def close(timeout=None):
        calls.append(timeout)
        raise TimeoutError(f"timed out after {timeout} s.")

    _close_quickly(close, 0.5, [worker.pid])
    assert calls == [0.5]
    assert worker.wait(timeout=10) == -9  # killed
    with pytest.raises(TimeoutError):  # not interrupted: a failing close is the caller's to see
        _close_quickly(close, None, [])


def test_the_interruption_line_is_written_once_per_command(capsys):
    """The main thread and the signal handler's watchdog can both reach the interruption line when the unwinding
    takes about UNWIND_S. The first writes it; the next command writes its own."""
    from swashplate.cli import interrupt

    with interrupt.handle_signals():
        pass
    assert interrupt.say(2) and not interrupt.say(2)
    with interrupt.handle_signals():
        pass
    assert interrupt.say(15)
    lines = capsys.readouterr().err.splitlines()
    assert [ln.split(":")[0] for ln in lines] == ["interrupted (SIGINT)", "interrupted (SIGTERM)"]


def test_a_result_lost_with_its_worker_after_it_finished_is_computed_again(monkeypatch):
    """evaluate: a finished case whose result cannot be fetched (its worker died first) is submitted again, up to
    ``retries`` times, then recorded as lost; a case whose task errored is lost at once."""
    import distributed

    from swashplate.study import runner

    class Fut:
        def __init__(self, key, status, value=None):
            self.key, self.status, self.value = key, status, value

        def result(self):
            if isinstance(self.value, Exception):
                raise self.value
            return self.value

        def exception(self):
            return self.value

        def release(self):
            pass

        def done(self):
            return True

    fates = {"a": ["gone", "ok"], "b": ["gone", "gone", "gone"], "c": ["error"]}
    submitted = []

    class Client:
        def submit(self, fn, case, key, pure, retries):
            submitted.append(key)
            fate = fates[case.key].pop(0) if fates[case.key] else "gone"
            if fate == "ok":
                return Fut(key, "finished", {"case_index": case.index, "status": "ok"})
            if fate == "error":
                return Fut(key, "error", RuntimeError("boom"))
            return Fut(key, "finished", KeyError("lost with its worker"))

        def cancel(self, futs):
            pass

    class AsCompleted:
        def __init__(self, futs):
            self.queue = list(futs)

        def add(self, f):
            self.queue.append(f)

        def __iter__(self):
            while self.queue:
                yield self.queue.pop(0)

    monkeypatch.setattr(distributed, "as_completed", AsCompleted)
    cases = [runner.Case(index=i, key=k, inputs={}, experiment="step", options={}, solver={}) for i, k in enumerate("abc")]
    rows = {r["case_index"]: r for r in runner.evaluate(Client(), cases, retries=2, token="t")}
    assert rows[0]["status"] == "ok"
    assert rows[1]["status"] == "lost" and "lost with its worker" in rows[1]["error"]
    assert rows[2]["status"] == "lost" and "boom" in rows[2]["error"]
    assert sorted(k for k in submitted if "-b-" in k) == ["swashplate-case-b-1-t", "swashplate-case-b-1-t-again1",
                                                          "swashplate-case-b-1-t-again2"]
    assert [k for k in submitted if "-c-" in k] == ["swashplate-case-c-2-t"]
