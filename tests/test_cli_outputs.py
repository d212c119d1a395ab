"""CLI outputs: nothing in --out is lost, bad --out is refused before any work, help is rendered as written,
and SIGINT / SIGTERM stop every worker process and exit 130 / 143 with one line and no partial output."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

SRC = str(Path(__file__).resolve().parents[1] / "src")


def _leftovers(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if ".swashplate-" in p.name)


def test_files_in_out_that_the_command_did_not_write_survive(tmp_path, run_cli):
    out = tmp_path / "out"
    (out / "mine").mkdir(parents=True)
    (out / "notes.txt").write_text("keep me")
    (out / "mine" / "data.csv").write_text("1,2\n")
    (out / "metrics.json").write_text("old")  # the command's own file: replaced
    code, _, err = run_cli("step", "--target-deg", 5, "--duration-s", 0.05, "--out", out)
    assert code == 0, err
    assert (out / "notes.txt").read_text() == "keep me"
    assert (out / "mine" / "data.csv").read_text() == "1,2\n"
    assert (out / "metrics.json").read_text() != "old"
    assert {"trace.csv", "trace.mat", "metrics.json", "step.png"} <= {p.name for p in out.iterdir()}
    assert _leftovers(tmp_path) == [] and _leftovers(out) == []


@pytest.mark.slow
def test_reproduce_out_dot_deletes_nothing(tmp_path, monkeypatch, run_cli):
    (tmp_path / "precious.txt").write_text("do not delete")
    (tmp_path / "friction").mkdir()
    (tmp_path / "friction" / "my_notes.md").write_text("mine")
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli("reproduce", "--out", ".", "--only", "friction", "--workers", "1", "--pso-seeds", 2)
    assert code == 0, err
    assert (tmp_path / "precious.txt").read_text() == "do not delete"
    assert (tmp_path / "friction" / "my_notes.md").read_text() == "mine"
    assert (tmp_path / "friction" / "friction.png").is_file() and (tmp_path / "summary.json").is_file()
    assert _leftovers(tmp_path) == [] and _leftovers(tmp_path.parent) == []


@pytest.mark.parametrize("cmd", [["step"], ["pump"], ["valve-step"], ["bode"], ["friction"], ["switching"],
                                 ["piezo-control"], ["reproduce", "--only", "pump"], ["calibrate"]])
def test_out_that_is_a_file_is_refused_before_any_work_and_left_alone(tmp_path, run_cli, cmd):
    f = tmp_path / "results"
    f.write_text("user data")
    t0 = time.perf_counter()
    code, _, err = run_cli(*cmd, "--out", f)
    assert code == 2 and err.startswith("error: --out ") and "is a file" in err and err.count("\n") == 1
    assert time.perf_counter() - t0 < 5.0  # refused up front, not after a simulation
    assert f.read_text() == "user data" and sorted(p.name for p in tmp_path.iterdir()) == ["results"]


def test_impossible_and_unwritable_out(tmp_path, run_cli):
    (tmp_path / "f").write_text("x")
    code, _, err = run_cli("step", "--out", tmp_path / "f" / "sub")
    assert code == 2 and "is a file, so the folder cannot be created" in err
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    target = ro / "out" if os.geteuid() != 0 else Path("/proc/1/swashplate-out")  # root writes anywhere else
    code, _, err = run_cli("step", "--out", target)
    assert code == 2 and err.startswith(f"error: --out {target}: cannot write into") and err.count("\n") == 1
    assert not target.exists()


def test_help_is_rendered_as_written_and_flags_are_flags(run_cli):
    code, out, _ = run_cli("step", "--help")
    assert code == 0
    text = " ".join(out.split())
    assert "the [load] section's moment" in text
    line = next(ln for ln in out.splitlines() if "--no-friction" in ln)
    assert "<bool>" not in line and "BOOLEAN" not in line and "bool" not in line.split("Switch")[0]


def test_main_returns_the_exit_code(run_cli):
    assert run_cli("--help")[0] == 0
    code, _, err = run_cli("step")  # --out missing
    assert code == 2 and err.startswith("error: ") and err.count("\n") == 1


@pytest.mark.parametrize("how", ["typer.Exit", "SystemExit"])
def test_main_passes_a_commands_exit_code_through(monkeypatch, how):
    """A command that ends with ``typer.Exit(code)`` (or ``sys.exit(code)``) exits with that code, not 0."""
    import typer

    from swashplate.cli import app, main

    monkeypatch.setattr(app, "registered_commands", list(app.registered_commands))  # the probe is removed after

    @app.command("exit-probe")
    def probe(code: int = 0) -> None:
        raise typer.Exit(code) if how == "typer.Exit" else SystemExit(code)

    assert main(["exit-probe", "--code", "3"]) == 3
    assert main(["exit-probe", "--code", "0"]) == 0
    assert main(["exit-probe", "--code", "17"]) == 17


def _spawn(args, cwd, group=False):
    """The CLI in a process of its own; ``group``: in a session (and process group) of its own, as a terminal
    starts a command, so that :func:`_signal_and_wait` can signal the whole group as a terminal's Ctrl-C does."""
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""), MPLBACKEND="Agg")
    return subprocess.Popen([sys.executable, "-m", "swashplate", *args], cwd=cwd, env=env, start_new_session=group,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _is_tracker(cmd: str) -> bool:
    """multiprocessing's resource tracker (not a worker). Matched on the module it runs: the workers' command
    lines can contain 'multiprocessing.resource_tracker' too (a -W filter inherited through PYTHONWARNINGS)."""
    return "from multiprocessing.resource_tracker import main" in cmd


def _descendants(ps) -> dict[int, tuple[psutil.Process, str]]:
    out = {}
    try:
        kids = ps.children(recursive=True)
    except psutil.Error:
        return out
    for k in kids:
        try:
            out[k.pid] = (k, " ".join(k.cmdline()))
        except psutil.Error:  # gone or a zombie meanwhile
            pass
    return out


def _wait_for_children(proc, n, timeout):
    """Every descendant seen until ``n`` distinct worker processes (resource tracker aside) have been seen, not
    necessarily at one instant (a pool may recycle its workers). Fails with a clear message if the command has
    already finished: then its workload was too short for the test."""
    ps = psutil.Process(proc.pid)
    seen: dict[int, tuple[psutil.Process, str]] = {}
    t_end = time.time() + timeout
    while time.time() < t_end:
        seen.update(_descendants(ps))
        if sum(not _is_tracker(cmd) for _, cmd in seen.values()) >= n:
            return seen
        if proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"the command finished (exit {proc.returncode}) before {n} worker processes were seen "
                        f"({len(seen)} seen): its workload is too short for this test\n{err[-2000:]}")
        time.sleep(0.05)
    pytest.fail(f"fewer than {n} worker processes seen after {timeout} s: {[c for _, c in seen.values()]}")


def _signal_and_wait(proc, seen, sig, group=False, timeout=10.0):
    """Send ``sig`` to the command (its process only, or with ``group`` to its whole process group: every worker
    gets it too); return (stderr, seconds until it exited, every descendant seen before the signal)."""
    seen.update(_descendants(psutil.Process(proc.pid)))
    t0 = time.time()
    if group:
        os.killpg(proc.pid, sig)
    else:
        os.kill(proc.pid, sig)
    try:
        _, err = proc.communicate(timeout=timeout)
    finally:
        proc.kill()
    return err, time.time() - t0, [k for k, _ in seen.values()]


def _alive(procs):
    out = []
    for p in procs:
        try:
            if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                out.append(p)
        except psutil.NoSuchProcess:
            pass
    return out


REPRODUCE = ["reproduce", "--workers", "2", "--pso-seeds", "2"]


@pytest.mark.slow
@pytest.mark.parametrize("sig, code, args, group, busy_s", [
    # long workloads (the whole reproduction; 60 Bode points per mechanism): the signal comes seconds after the
    # workers are seen, so they cost no time, and the command cannot finish first however fast the code gets
    (signal.SIGINT, 130, REPRODUCE, False, 2.0),
    (signal.SIGTERM, 143, REPRODUCE, False, 2.0),  # a pool's workers must not be left orphaned by SIGTERM
    # a terminal's Ctrl-C reaches every process of the group, here while the workers are still importing
    (signal.SIGINT, 130, REPRODUCE, True, 1.0),
    (signal.SIGTERM, 143, ["bode", "--mechanism", "both", "--amplitude-deg", "1", "--points", "60", "--workers",
                           "2"], False, 2.0),
    (signal.SIGINT, 130, ["bode", "--mechanism", "both", "--amplitude-deg", "1", "--points", "60", "--workers",
                          "2"], True, 2.0),
], ids=["reproduce-sigint", "reproduce-sigterm", "reproduce-ctrl-c-group", "bode-sigterm", "bode-ctrl-c-group"])
def test_signal_stops_every_worker_exit_code_one_line_no_partial_output(tmp_path, sig, code, args, group, busy_s):
    out = tmp_path / "out"
    proc = _spawn([*args, "--out", str(out)], tmp_path, group)
    seen = _wait_for_children(proc, 2, timeout=180)
    time.sleep(busy_s)  # the workers are busy simulating (0: still starting)
    assert proc.poll() is None, "the command finished before the signal: give it a longer workload"
    err, elapsed, kids = _signal_and_wait(proc, seen, sig, group)
    assert proc.returncode == code, err
    assert elapsed < 5.0
    lines = [ln for ln in err.replace("\r", "\n").splitlines() if ln.strip() and "%|" not in ln]
    assert len(lines) == 1 and lines[0].startswith("interrupted ("), err
    assert "Traceback" not in err
    time.sleep(0.5)
    assert _alive(kids) == [], "orphaned worker processes"
    assert not out.exists() and _leftovers(tmp_path) == []


def _study_spec(path: Path, targets) -> Path:
    """A study of 1 s steps, one case per target angle."""
    path.write_text('[study]\nexperiment = "step"\nmetrics = ["rise_time_s"]\n[experiment]\nduration_s = 1.0\n'
                    '[cases]\nmethod = "grid"\n[cases.parameters]\n'
                    f'"experiment.target_deg" = [{", ".join(f"{t:.1f}" for t in targets)}]\n')
    return path


def _done_cases(out: Path) -> list[dict]:
    import json

    log = out / "cases.jsonl"
    if not log.is_file():
        return []
    rows = []
    for line in log.read_text().splitlines():
        try:
            rows.append(json.loads(line))
        except ValueError:  # a line being written
            pass
    return rows


@pytest.mark.slow
@pytest.mark.parametrize("group, starting", [(False, False), (True, True), (True, False)],
                         ids=["process", "ctrl-c-group-workers-starting", "ctrl-c-group-workers-busy"])
def test_study_sigint_stops_the_dask_cluster_in_one_line_and_resumes(tmp_path, group, starting, run_cli):
    """SIGINT to the command alone (``kill -INT``) or to its whole process group (a terminal's Ctrl-C: the Dask
    workers get it too, here while they import or while they simulate): exit 130, one line, no worker or nanny
    traceback, every worker gone, and the cases finished before the signal are kept: a rerun skips them."""
    targets = [4.0 + 0.2 * i for i in range(60)]  # minutes of work on 2 workers: the signal comes long before
    spec = _study_spec(tmp_path / "s.toml", targets)
    out = tmp_path / "st"
    proc = _spawn(["study", str(spec), "--out", str(out), "--workers", "2", "--no-progress"], tmp_path, group)
    seen = _wait_for_children(proc, 2, timeout=180)  # the two worker processes (the nannies run in-process)
    t_end = time.time() + (1.5 if starting else 180)  # starting: the workers are importing distributed
    while (starting or not _done_cases(out)) and proc.poll() is None and time.time() < t_end:  # else: a case done
        seen.update(_descendants(psutil.Process(proc.pid)))
        time.sleep(0.05)
    assert proc.poll() is None, "the study finished before the signal: give it a longer workload"
    err, elapsed, kids = _signal_and_wait(proc, seen, signal.SIGINT, group)
    assert proc.returncode == 130, err
    assert elapsed < 5.0
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("interrupted (SIGINT): stopped all worker processes; "), err
    assert lines[0].endswith(f"kept in {out}/cases.jsonl: the same command resumes the study"), err
    time.sleep(0.5)
    assert _alive(kids) == [], "orphaned Dask processes"
    done = [r["inputs"]["experiment.target_deg"] for r in _done_cases(out)]
    assert len(done) < len(targets) and (done or starting)
    if group:
        return  # the resumption is the same after either signal: checked once, below
    new = next(t for t in targets if t not in done)
    code, stdout, err = run_cli("study", _study_spec(tmp_path / "s2.toml", [*done, new]), "--out", out,
                                "--workers", "1", "--no-progress")
    assert code == 0, err
    assert f"({len(done)} already done, 1 run now)" in stdout


@pytest.mark.parametrize("cmd", ["step", "valve-step"])
def test_trace_memory_estimate_counts_the_signals_the_system_records(tmp_path, run_cli, cmd):
    """duration x rate x (recorded signals + time) x 8 bytes, with the run's own signals: as many as the columns
    of the trace it writes (time included), not a fixed number (the two systems record different numbers)."""
    code, _, err = run_cli(cmd, "--duration-s", 0.02, "--sample-rate-hz", 1000, "--out", tmp_path / "small")
    assert code == 0, err
    n_cols = len((tmp_path / "small" / "trace.csv").read_text().splitlines()[0].split(","))
    rate, duration = 1e9, 0.02
    code, _, err = run_cli(cmd, "--duration-s", duration, "--sample-rate-hz", rate, "--out", tmp_path / "big")
    assert code == 2 and err.count("\n") == 1 and err.startswith("error: --sample-rate-hz "), err
    assert f" x {n_cols} signals (with time) x 8 bytes = " in err, err
    gib = (duration * rate + 1) * n_cols * 8 / 1024**3
    assert f"= {gib:.3g} GiB" in err, err
    assert not (tmp_path / "big").exists()
