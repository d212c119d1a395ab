"""Run a study's cases on Dask, writing each finished case as it completes.

Execution: each case is one task (``client.submit(run_case, case, key=..., retries=...)``), collected with
``distributed.as_completed``. By default an embedded ``LocalCluster`` sized to the machine (one process per
core, one thread each, no dashboard) is started and closed; ``scheduler="tcp://host:port"`` uses an existing
cluster instead (its workers need swashplate installed; the driver writes every file, so workers need no shared
disk; a parameter file's CSV tables must be readable at the same path on the workers).

Nothing lost:

* ``DIR/cases.jsonl`` is the log: one JSON line per finished case, appended, flushed and fsync'ed before the
  next case is looked at. A crash can at most leave a truncated last line, which is ignored on reading.
* ``DIR/results.csv`` and ``DIR/results.parquet`` (one row per case of the spec: inputs, metrics, status, error,
  wall time, worker) are rewritten atomically (temporary file + rename) every couple of seconds and at the end.
* A case whose experiment raises is recorded with ``status = "failed"`` and the message; the study goes on.
  A case whose worker died more often than the scheduler allows (``KilledWorker``) is recorded as ``"lost"``
  and is run again by the next run. A worker killed mid-study is replaced by its nanny and its cases are rerun by
  the scheduler; ``retries`` resubmits a task whose worker-side call failed outside the experiment.
* Re-running into the same DIR skips every case whose key (a hash of the base configuration, experiment, options,
  solver and the case's inputs) is already recorded as ``ok`` or ``failed``.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import socket
import time
import uuid
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError, SwashplateError
from ..workers import start_deaf_to_ctrl_c
from .spec import Case, StudySpec

__all__ = ["run_case", "local_cluster", "open_client", "ResultStore", "evaluate", "run_study", "StudyOutcome", "default_workers"]

DONE_STATUSES = ("ok", "failed")


def run_case(case: Case) -> dict:
    """Run one case (on a worker) and return its row. Never raises for a failure of the experiment itself."""
    from ..solve import SolverOptions
    from .experiments import run_experiment

    started = time.time()
    t0 = time.perf_counter()
    row = {"case_index": case.index, "case_key": case.key, "status": "ok", "error": None,
           "inputs": dict(case.inputs), "metrics": {}}
    try:
        changes = {k: v for k, v in case.inputs.items() if not k.startswith("experiment.")}
        params = case.base.replaced(**changes) if changes else case.base
        solver = SolverOptions(progress=False, **case.solver)
        row["metrics"] = run_experiment(case.experiment, params, case.options, solver)
    except SwashplateError as exc:
        row["status"], row["error"] = "failed", f"{type(exc).__name__}: {exc}"
    except Exception as exc:  # a numerical failure outside the solver layer (e.g. a singular linearisation)
        row["status"], row["error"] = "failed", f"{type(exc).__name__}: {exc}".strip()
    row["wall_time_s"] = time.perf_counter() - t0
    row["started_at"] = started
    row["finished_at"] = time.time()
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return row


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def local_cluster(n_workers: int):
    """An embedded ``LocalCluster``: ``n_workers`` processes of one thread, on localhost, no dashboard (the
    scheduler's small HTTP server takes a free port instead of 8787), quiet logs, no memory limit."""
    from distributed import LocalCluster

    return LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                        dashboard_address=None, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                        silence_logs=logging.ERROR, memory_limit=0)


@contextlib.contextmanager
def open_client(scheduler: str | None = None, workers: int | None = None) -> Iterator:
    """A ``distributed.Client``: on ``scheduler`` if given, else on an embedded LocalCluster closed on exit."""
    from distributed import Client

    if scheduler is not None:
        if workers is not None:
            raise ConfigError("--workers applies to the embedded cluster; with --scheduler the cluster is yours")
        try:
            client = Client(scheduler, timeout=20)
        except OSError as exc:
            raise ConfigError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = default_workers() if workers is None else workers
    if not (isinstance(n, int) and 1 <= n <= 512):
        raise ConfigError(f"--workers {n}: must be an integer in [1, 512]")
    # its processes ignore a terminal's Ctrl-C (sent to the whole group): this process stops them, in one line
    cluster = start_deaf_to_ctrl_c(local_cluster, n)
    timeout = None
    pids: list[int] = []
    try:
        client = Client(cluster)
        try:
            yield client
        except BaseException as exc:
            if not isinstance(exc, Exception):  # interrupted: the signal handler has stopped the workers; the
                timeout = INTERRUPTED_CLOSE_S  # two closes must fit in its watchdog's UNWIND_S (2 s)
                pids = [pid for w in list(cluster.workers.values()) if (pid := getattr(w, "pid", None))]
            raise
        finally:
            _close_quickly(client.close, timeout, pids)
    finally:
        _close_quickly(cluster.close, timeout, pids)


#: Each of the client's and the cluster's closes after an interruption, s.
INTERRUPTED_CLOSE_S = 0.5


def _close_quickly(close, timeout, pids: list[int]) -> None:
    """``close()``; interrupted (``timeout`` set), ``close(timeout=...)``, and should that time out (a loaded
    machine), kill the worker processes ``pids`` rather than leave a traceback on the terminal."""
    if timeout is None:
        close()
        return
    try:
        close(timeout=timeout)
    except Exception:  # noqa: BLE001 - TimeoutError, or a cluster half closed: the workers go at once
        import signal

        for pid in pids:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)


# ------------------------------------------------------------------------------------------------ storage


def _jsonable(v):
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_jsonable(x) for x in v]
    if hasattr(v, "item") and not isinstance(v, str | bytes):
        return v.item()
    return v


class ResultStore:
    """The study's files in DIR: the append-only ``cases.jsonl`` log and the results tables."""

    def __init__(self, out_dir: str | os.PathLike, log_name: str = "cases.jsonl"):
        self.dir = Path(out_dir)
        if self.dir.exists() and not self.dir.is_dir():
            raise ConfigError(f"--out {self.dir}: exists and is not a directory")
        self.log = self.dir / log_name
        self.rows: dict[str, dict] = {}
        if self.log.is_file():
            for line in self.log.read_text(encoding="utf-8").splitlines():
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:  # a line cut by a crash: that case runs again
                    continue
                if isinstance(row, dict) and "case_key" in row:
                    self.rows[row["case_key"]] = row
        self._fh = None

    def done_keys(self) -> set[str]:
        return {k for k, r in self.rows.items() if r.get("status") in DONE_STATUSES}

    def append(self, row: dict) -> None:
        if self._fh is None:
            self.dir.mkdir(parents=True, exist_ok=True)
            self._fh = open(self.log, "a", encoding="utf-8")  # noqa: SIM115 - closed in close()
        self._fh.write(json.dumps(_jsonable(row), allow_nan=True) + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self.rows[row["case_key"]] = row

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def table(self, spec: StudySpec):
        """One row per case of ``spec`` that has a record (pandas DataFrame, in case order)."""
        return results_table(spec, self.rows)

    def write_tables(self, spec: StudySpec) -> None:
        from ..io import atomic_write

        df = self.table(spec)
        self.dir.mkdir(parents=True, exist_ok=True)
        with atomic_write(self.dir / "results.csv", "w") as fh:
            df.to_csv(fh, index=False)
        with atomic_write(self.dir / "results.parquet", "wb") as fh:
            df.to_parquet(fh, index=False, engine="pyarrow")


def results_table(spec: StudySpec, rows: dict[str, dict]):
    import pandas as pd

    recs = [(c, rows[c.key]) for c in spec.cases if c.key in rows]
    cols: dict[str, list] = {"case_index": [c.index for c, _ in recs], "case_key": [c.key for c, _ in recs],
                             "status": [r.get("status") for _, r in recs]}
    for name in spec.swept:
        cols[name] = [c.inputs[name] for c, _ in recs]
    for m in spec.metrics:
        vals = [r.get("metrics", {}).get(m) for _, r in recs]
        if any(isinstance(v, bool) for v in vals):
            cols[m] = pd.array([v if isinstance(v, bool) else None for v in vals], dtype="boolean")
        else:
            cols[m] = [math.nan if v is None else float(v) for v in vals]
    cols["error"] = [r.get("error") for _, r in recs]
    cols["wall_time_s"] = [r.get("wall_time_s", math.nan) for _, r in recs]
    cols["worker"] = [r.get("worker") for _, r in recs]
    cols["finished_at"] = [r.get("finished_at", math.nan) for _, r in recs]
    df = pd.DataFrame(cols)
    df["error"] = df["error"].astype("string")
    df["worker"] = df["worker"].astype("string")
    df["status"] = df["status"].astype("string")
    return df


# ------------------------------------------------------------------------------------------------ execution


def evaluate(client, cases: Iterable[Case], *, retries: int = 3, token: str | None = None) -> Iterator[dict]:
    """Submit every case and yield each row as it completes (order of completion).

    A future that errors (the worker died too often: ``KilledWorker``; or ``run_case`` itself failed after
    ``retries``) yields a row with status ``"lost"``. A case whose result went with its worker after it finished (the
    fetch fails, or the future was cancelled with it) is submitted again, up to ``retries`` times. Outstanding tasks
    are cancelled if the caller stops early.
    """
    from distributed import as_completed

    token = token or uuid.uuid4().hex[:8]
    futures = {}
    for c in cases:
        f = client.submit(run_case, c, key=f"swashplate-case-{c.key}-{c.index}-{token}", pure=False, retries=retries)
        futures[f] = c
    again: dict[int, int] = {}  # case index -> times resubmitted after its result was lost with its worker
    try:
        ac = as_completed(futures)
        for fut in ac:
            case = futures[fut]
            exc = None
            if fut.status == "finished":
                try:
                    row = fut.result()
                except Exception as e:  # noqa: BLE001 - the data was lost between completion and fetch
                    exc, row = e, None
            else:
                exc = fut.exception() if fut.status == "error" else None
                row = None
            if row is None and fut.status != "error" and again.get(case.index, 0) < retries:
                # finished on a worker that died before its result was fetched (or cancelled with it): compute again
                n = again[case.index] = again.get(case.index, 0) + 1
                f = client.submit(run_case, case, key=f"swashplate-case-{case.key}-{case.index}-{token}-again{n}",
                                  pure=False, retries=retries)
                futures[f] = case
                ac.add(f)
                fut.release()
                continue
            if row is None:
                row = _lost_row(case, exc)
            fut.release()
            yield row
    finally:
        pending = [f for f in futures if not f.done()]
        if pending:
            with contextlib.suppress(Exception):
                client.cancel(pending)


def _lost_row(case: Case, exc) -> dict:
    msg = f"{type(exc).__name__}: {exc}" if exc is not None else "task cancelled"
    return {"case_index": case.index, "case_key": case.key, "status": "lost", "error": msg,
            "inputs": dict(case.inputs), "metrics": {}, "wall_time_s": math.nan, "finished_at": time.time(),
            "worker": None}


@dataclass
class StudyOutcome:
    total: int
    skipped: int  # already done before this run
    computed: int  # recorded in this run
    ok: int
    failed: int
    lost: int
    wall_time_s: float
    workers: int
    out_dir: Path

    def as_dict(self) -> dict:
        return {k: (str(v) if isinstance(v, Path) else v) for k, v in self.__dict__.items()}


def run_study(
    spec: StudySpec,
    out_dir: str | os.PathLike,
    *,
    client=None,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    on_row: Callable[[dict], None] | None = None,
    retries: int = 3,
    write_interval_s: float = 2.0,
) -> StudyOutcome:
    """Run every case of ``spec`` not yet recorded in ``out_dir`` and keep the files current (module docstring).

    ``client``: an existing ``distributed.Client`` (else ``scheduler`` or an embedded cluster of ``workers``).
    ``on_row(row)`` is called after each row is on disk (an exception from it stops the study, files intact).
    """
    from tqdm.auto import tqdm

    store = ResultStore(out_dir)
    store.dir.mkdir(parents=True, exist_ok=True)
    done = store.done_keys()
    todo = [c for c in spec.cases if c.key not in done]
    skipped = len(spec.cases) - len(todo)
    counts = {"ok": 0, "failed": 0, "lost": 0}
    for c in spec.cases:
        r = store.rows.get(c.key)
        if r is not None and r.get("status") in DONE_STATUSES:
            counts[r["status"]] += 1
    t0 = time.perf_counter()
    n_workers = 0
    bar = tqdm(total=len(spec.cases), initial=skipped, desc=spec.name or "study", unit="case",
               disable=not progress, dynamic_ncols=True)

    def postfix():
        bar.set_postfix_str(f"done {counts['ok']}, failed {counts['failed'] + counts['lost']}, "
                            f"remaining {len(spec.cases) - counts['ok'] - counts['failed']}")

    postfix()
    computed = 0
    try:
        store.write_tables(spec)
        if todo:
            ctx = contextlib.nullcontext(client) if client is not None else open_client(scheduler, workers)
            with ctx as cl:
                n_workers = len(cl.scheduler_info().get("workers", {}))
                last = time.monotonic()
                for row in evaluate(cl, todo, retries=retries):
                    store.append(row)
                    computed += 1
                    counts[row["status"]] += 1
                    bar.update(1 if row["status"] in DONE_STATUSES else 0)
                    postfix()
                    if time.monotonic() - last > write_interval_s:
                        store.write_tables(spec)
                        last = time.monotonic()
                    if on_row is not None:
                        on_row(row)
    finally:
        bar.close()
        store.close()
        store.write_tables(spec)
    return StudyOutcome(total=len(spec.cases), skipped=skipped, computed=computed, ok=counts["ok"],
                        failed=counts["failed"], lost=counts["lost"], wall_time_s=time.perf_counter() - t0,
                        workers=n_workers, out_dir=store.dir)
