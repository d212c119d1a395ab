"""Benchmark: the per-chamber pump alone, 1 s at 1500 rpm, 35 MPa, 18 deg.

Prints simulated seconds per wall second for the compiled (numba) right-hand side, through the package's one
solver layer (``simulate``, LSODA), with and without the compiled Jacobian, the compiled Rodas4 backend, and the ratio to the same model with
a pure-Python right-hand side (the same code run in a subprocess with ``NUMBA_DISABLE_JIT=1``, measured in the
same run, over a shorter duration; rates are per simulated second).

    .venv/bin/python benchmarks/bench_pump.py [--duration-s 1.0] [--baseline-duration-s 0.01]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time


def measure(duration_s: float, with_jac: bool, method: str = "LSODA") -> dict:
    import math

    from swashplate.experiments.pump import pump_system_with_jacobian
    from swashplate.params import default_parameters
    from swashplate.solve import SolverOptions, simulate
    from swashplate.systems.models.pump import SwashInput, pump_model, pump_system

    p = default_parameters()
    model = pump_model(p, swash=SwashInput.constant(math.radians(18)), speed_rad_s=1500 * math.pi / 30, delivery_pressure_pa=35e6)
    system = pump_system(model)
    opts = SolverOptions(method=method, progress=False)
    if with_jac and method == "LSODA":
        system = pump_system_with_jacobian(model, opts)
    simulate(system, 2e-4, opts)  # warm-up: numba compile / cache load outside the timing
    t0 = time.perf_counter()
    res = simulate(system, duration_s, opts)
    wall = time.perf_counter() - t0
    return {
        "duration_s": duration_s,
        "wall_s": wall,
        "sim_s_per_wall_s": duration_s / wall,
        "steps": res.stats.steps,
        "rhs_calls": res.stats.rhs_calls,
        "mean_delivery_pressure_mpa": float(res["line_a_pressure_pa"][len(res.time_s) // 2 :].mean() / 1e6),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration-s", type=float, default=1.0)
    ap.add_argument("--baseline-duration-s", type=float, default=0.01)
    ap.add_argument("--child", choices=("jac", "nojac"), default=None)
    a = ap.parse_args()
    if a.child:
        print(json.dumps(measure(a.baseline_duration_s, a.child == "jac")))
        return
    compiled = measure(a.duration_s, True)
    compiled_nojac = measure(a.duration_s, False)
    rodas = measure(a.duration_s, False, "Rodas4")
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run(
        [sys.executable, __file__, "--child", "jac", "--baseline-duration-s", str(a.baseline_duration_s)],
        env=env, capture_output=True, text=True, check=True,
    )
    python = json.loads(out.stdout.strip().splitlines()[-1])
    ratio = compiled["sim_s_per_wall_s"] / python["sim_s_per_wall_s"]
    print("pump alone, 1500 rpm, 35 MPa, 18 deg, per-chamber (9 chambers + lines), simulate() LSODA, rtol 1e-6")
    print(f"  numba RHS + compiled Jacobian : {compiled['sim_s_per_wall_s']:.3f} sim-s/wall-s "
          f"({compiled['duration_s']:g} s in {compiled['wall_s']:.2f} s, {compiled['steps']} steps, {compiled['rhs_calls']} RHS calls)")
    print(f"  numba RHS, FD Jacobian by LSODA: {compiled_nojac['sim_s_per_wall_s']:.3f} sim-s/wall-s "
          f"({compiled_nojac['wall_s']:.2f} s, {compiled_nojac['rhs_calls']} RHS calls)")
    print(f"  pure-Python RHS (NUMBA_DISABLE_JIT=1): {python['sim_s_per_wall_s']:.4f} sim-s/wall-s "
          f"({python['duration_s']:g} s in {python['wall_s']:.2f} s)")
    print(f"  Rodas4, all in numba (compiled FD Jacobian every step): {rodas['sim_s_per_wall_s']:.3f} sim-s/wall-s "
          f"({rodas['wall_s']:.2f} s, {rodas['steps']} steps, {rodas['rhs_calls']} RHS calls)")
    print(f"  ratio compiled / pure Python: {ratio:.0f}x   (real time = 1.0 sim-s/wall-s)")
    print(f"  ratio Rodas4 / LSODA+jac: {rodas['sim_s_per_wall_s'] / compiled['sim_s_per_wall_s']:.2f}x, "
          f"Rodas4 / pure Python: {rodas['sim_s_per_wall_s'] / python['sim_s_per_wall_s']:.0f}x, "
          f"mean delivery pressure LSODA {compiled['mean_delivery_pressure_mpa']:.4f} / "
          f"Rodas4 {rodas['mean_delivery_pressure_mpa']:.4f} MPa")


if __name__ == "__main__":
    main()
