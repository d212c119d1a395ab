"""Benchmark: the 0 -> 18 deg step of the electromechanical mechanism (and the same step driving the pump).

Prints simulated seconds per wall second for the model with its compiled (numba) right-hand side through the
package's solver layer (``simulate``, scipy LSODA), and the ratio to the *same model* with a pure-Python
right-hand side under ``scipy.integrate.solve_ivp`` — the same code run in a subprocess with
``NUMBA_DISABLE_JIT=1`` — measured in the same run. Medians of ``--repeat`` runs; compile time excluded.

    .venv/bin/python benchmarks/bench_step.py [--repeat 5] [--pump] [--method LSODA]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time


def measure(pump: bool, duration_s: float, repeat: int, method: str) -> dict:
    from swashplate.experiments.step import PumpLoad, run_step
    from swashplate.params import default_parameters
    from swashplate.solve import SolverOptions

    p = default_parameters()
    opts = SolverOptions(progress=False, method=method)
    load = PumpLoad(pre_roll_s=0.0) if pump else None
    run_step(p, target_deg=18.0, duration_s=1e-3, options=opts, pump=load)  # compile / load the cache
    walls, steps = [], 0
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = run_step(p, target_deg=18.0, duration_s=duration_s, options=opts, pump=load)
        walls.append(time.perf_counter() - t0)
        steps = r.result.stats.steps
    wall = statistics.median(walls)
    return {"duration_s": duration_s, "wall_s": wall, "sim_s_per_wall_s": duration_s / wall, "steps": steps,
            "rhs_calls": r.result.stats.rhs_calls, "settling_time_s": r.metrics["settling_time_s"]}


_BASELINE: dict = {}


def slow_rate(a, pump: bool, base_dur: float, env: dict) -> float:
    """sim-s per wall-s of the pure-Python baseline (run once per case, in a subprocess)."""
    key = (pump, base_dur)
    if key not in _BASELINE:
        cmd = [sys.executable, __file__, "--child", "--duration-s", str(base_dur), "--method", a.method]
        if pump:
            cmd.append("--child-pump")
        out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True).stdout
        _BASELINE[key] = json.loads(out.strip().splitlines()[-1])
    return _BASELINE[key]["sim_s_per_wall_s"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--duration-s", type=float, default=0.2)
    ap.add_argument("--baseline-duration-s", type=float, default=None, help="shorter run for the slow baseline")
    ap.add_argument("--pump", action="store_true", help="also benchmark the step driving the per-chamber pump")
    ap.add_argument("--method", default="LSODA")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--child-pump", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        print(json.dumps(measure(a.child_pump, a.duration_s, 1, a.method)))
        return
    cases = [("mechanism, 0->18 deg step", False, a.duration_s, a.baseline_duration_s or a.duration_s)]
    if a.pump:
        cases.append(("mechanism + 9-chamber pump, 0->18 deg step", True, 0.1, a.baseline_duration_s or 0.02))
    print(f"{'case':44s} {'RHS':>14s} {'sim-s/wall-s':>13s} {'steps':>8s}  ratio")
    for label, pump, dur, base_dur in cases:
        fast = measure(pump, dur, a.repeat, a.method)
        rodas = measure(pump, dur, a.repeat, "Rodas4")  # integrator and RHS both compiled
        env = dict(os.environ, NUMBA_DISABLE_JIT="1")
        slow_rate(a, pump, base_dur, env)
        slow = _BASELINE[(pump, base_dur)]
        ratio = fast["sim_s_per_wall_s"] / slow["sim_s_per_wall_s"]
        print(f"{label:44s} {'numba':>14s} {fast['sim_s_per_wall_s']:13.3f} {fast['steps']:8d}  ({a.method})")
        print(f"{'':44s} {'numba':>14s} {rodas['sim_s_per_wall_s']:13.3f} {rodas['steps']:8d}  (Rodas4, compiled "
              f"integrator: {rodas['sim_s_per_wall_s'] / slow_rate(a, pump, base_dur, env):.1f}x the baseline)")
        print(f"{'':44s} {'pure Python':>14s} {slow['sim_s_per_wall_s']:13.3f} {slow['steps']:8d}  "
              f"numba is {ratio:.1f}x faster (baseline: same model, NUMBA_DISABLE_JIT=1, {base_dur:g} s)")


if __name__ == "__main__":
    main()
