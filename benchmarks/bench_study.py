"""Benchmark: study throughput (cases per second) on an embedded Dask cluster with 1 and 2 workers.

The same study (a grid of 0 -> 18 deg steps without the pump, ``--duration-s`` of simulated time each, varying the
position-loop bandwidth) runs through :func:`swashplate.study.run_study` -- Dask tasks, the crash-safe log and
the results tables -- on a fresh LocalCluster of 1 and of 2 worker processes (one thread each). Each worker first
runs one case outside the timing (imports, numba cache load); cluster start-up is reported separately.
Prints cases per second for each and the ratio 2 workers / 1 worker, measured in the same run.

    .venv/bin/python benchmarks/bench_study.py [--cases 40] [--duration-s 0.1] [--json]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
import tomllib


def make_spec(n_cases: int, duration_s: float):
    from swashplate.study import parse_spec

    bandwidths = [8.0 + 22.0 * i / max(n_cases - 1, 1) for i in range(n_cases)]
    text = f"""
[study]
name = "bench"
experiment = "step"
metrics = ["overshoot_pct", "settling_time_s"]
[experiment]
duration_s = {duration_s}
[cases]
method = "grid"
[cases.parameters]
"controller.position_bandwidth_hz" = {bandwidths}
"""
    return parse_spec(tomllib.loads(text), source="bench.toml")


def measure(n_workers: int, spec) -> dict:
    from distributed import Client

    from swashplate.study import run_case, run_study
    from swashplate.study.runner import local_cluster

    t0 = time.perf_counter()
    cluster = local_cluster(n_workers)
    client = Client(cluster)
    try:
        client.wait_for_workers(n_workers)
        client.run(run_case, spec.cases[0])  # every worker: imports and compiled kernels from the cache
        startup = time.perf_counter() - t0
        with tempfile.TemporaryDirectory() as d:
            t1 = time.perf_counter()
            out = run_study(spec, d, client=client, progress=False)
            wall = time.perf_counter() - t1
        assert out.ok == len(spec.cases), out
    finally:
        client.close()
        cluster.close()
    return {"workers": n_workers, "cases": len(spec.cases), "wall_s": wall, "cases_per_s": len(spec.cases) / wall,
            "startup_s": startup}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=40)
    ap.add_argument("--duration-s", type=float, default=0.1)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    spec = make_spec(a.cases, a.duration_s)
    one = measure(1, spec)
    two = measure(2, spec)
    ratio = two["cases_per_s"] / one["cases_per_s"]
    if a.json:
        print(json.dumps({"one_worker": one, "two_workers": two, "ratio": ratio}, indent=2))
        return
    print(f"study of {a.cases} step cases ({a.duration_s} s simulated each)")
    for r in (one, two):
        print(f"  {r['workers']} worker(s): {r['cases_per_s']:6.2f} cases/s  ({r['wall_s']:.2f} s; cluster start-up "
              f"{r['startup_s']:.1f} s)")
    print(f"  ratio 2 workers / 1 worker: {ratio:.2f}x")


if __name__ == "__main__":
    main()
