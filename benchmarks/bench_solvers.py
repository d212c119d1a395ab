"""Benchmark: the default solver (and others) on the four models and reproduce, against LSODA and a pure-Python RHS.

Cases (embedded defaults, rtol 1e-6): the per-chamber pump alone (1500 rpm, 35 MPa, 18 deg), the mechanism alone
(0 -> 18 deg step), the mechanism driving the pump (``run_step(..., pump=PumpLoad(...))``, 0.04 s pre-roll
included in the simulated time) and the same with the pump and the piezo stiffness compensation
(``run_switching(compensation=True)``). For each: simulated seconds per wall second of each backend, its ratio
to LSODA (the current default path) and to the pure-Python right-hand side (the same LSODA code run in a
subprocess with ``NUMBA_DISABLE_JIT=1``, over a shorter span; rates are per simulated second), steps, RHS calls.
Each backend is run once to compile / load its caches, then timed (median of ``--repeat``). ``--reproduce``
also times ``swashplate reproduce`` end to end (warm caches) in a subprocess, with the default solver and with
the LSODA path (every default ``SolverOptions`` and the sine tests on LSODA, set in each process, workers
included, by a ``sitecustomize`` on ``PYTHONPATH``), one after the other. ``make bench`` runs this with
``--reproduce``; ``auto`` (the default method) resolves to Rodas4 with the composed Jacobian for the three models
with the pump and to Rodas4 at atol x 0.3 for the mechanism alone (the row says which); ``Rodas4`` takes the composed Jacobian
on every model (``OdeSystem.composed_jacobian``: the blocks' hand-derived Jacobians by the chain rule).
Every row runs on the kernels generated for its model shape (``SWASHPLATE_KERNELS=generated``: what the default
policy runs once its background child has compiled them), except ``auto@runtime``: the default method on the
run-time composition (what a model shape's first run gets; ``systems/specialise.py``). ``--reproduce`` runs under
the default policy and waits, after the warm-up run, for the children to compile every shape's module.

    .venv/bin/python benchmarks/bench_solvers.py [--repeat 3] [--methods auto,ROS34PW2,Rodas4] [--reproduce]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time


def run_case(case: str, method: str, scale: float = 1.0):
    """One run: (simulated s, wall s end to end, steps, rhs calls, integration wall s, method). End to end: building the
    model (its kernels loaded from the caches), integrating, computing the outputs; integration: the solver's own
    wall time (``SolverStats.wall_time_s``: the steps and the dense-output sampling)."""
    import math

    from swashplate.experiments.pump import pump_system_with_jacobian
    from swashplate.experiments.step import PumpLoad, run_step
    from swashplate.experiments.switching import run_switching
    from swashplate.params import default_parameters
    from swashplate.solve import SolverOptions, simulate
    from swashplate.systems.models.pump import SwashInput, pump_model

    p = default_parameters()
    o = SolverOptions(progress=False, method=method)
    t0 = time.perf_counter()
    if case == "pump":
        model = pump_model(p, swash=SwashInput.constant(math.radians(18)), speed_rad_s=1500 * math.pi / 30,
                           delivery_pressure_pa=35e6)
        res = simulate(pump_system_with_jacobian(model, o), 0.2 * scale, o)
    elif case == "mechanism":
        res = run_step(p, target_deg=18.0, duration_s=0.2 * scale, options=o).result
    elif case == "mechanism+pump":
        res = run_step(p, target_deg=18.0, duration_s=0.15 * scale, options=o,
                       pump=PumpLoad(speed_rpm=1500, pressure_mpa=35)).result
    elif case == "mechanism+pump+compensation":
        res = run_switching(p, compensation=True, duration_s=0.15 * scale, options=o).result
    else:
        raise ValueError(case)
    wall = time.perf_counter() - t0
    return (float(res.time_s[-1] - res.time_s[0]), wall, res.stats.steps, res.stats.rhs_calls, res.stats.wall_time_s,
            res.stats.method)


CASES = ("pump", "mechanism", "mechanism+pump", "mechanism+pump+compensation")
#: scale of the pure-Python baseline's span (it runs far slower than the compiled kernels)
PY_SCALE = {"pump": 0.05, "mechanism": 0.25, "mechanism+pump": 0.05, "mechanism+pump+compensation": 0.05}


def python_rate(case: str) -> float:
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, __file__, "--child", case], env=env, capture_output=True, text=True,
                         check=True).stdout
    sim, wall = json.loads(out.strip().splitlines()[-1])
    return sim / wall


_LSODA_PATH = """
import swashplate.analysis.sine as _sine
import swashplate.solve.options as _o

_init = _o.SolverOptions.__init__
_init.__defaults__ = ("LSODA",) + _init.__defaults__[1:]
_sine.SINE_TEST_METHOD = "LSODA"
"""


def reproduce_wall(lsoda: bool = False) -> float:
    """Wall seconds of ``swashplate reproduce`` (warm caches: run once before timing)."""
    exe = os.path.join(os.path.dirname(sys.executable), "swashplate")
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ)
        if lsoda:
            with open(os.path.join(d, "sitecustomize.py"), "w") as f:
                f.write(_LSODA_PATH)
            env["PYTHONPATH"] = os.pathsep.join(x for x in (d, env.get("PYTHONPATH")) if x)
        t0 = time.perf_counter()
        subprocess.run([exe, "reproduce", "--out", os.path.join(d, "out"), "--seed", "0"], check=True,
                       capture_output=True, env=env)
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--methods", default="auto,auto@runtime,ROS34PW2,Rodas4",
                    help="besides LSODA, always run as the baseline; NAME@runtime: on the run-time composition")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--reproduce", action="store_true")
    ap.add_argument("--child", default=None, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        sim, wall, *_ = run_case(a.child, "LSODA", PY_SCALE[a.child])
        print(json.dumps([sim, wall]))
        return
    methods = a.methods.split(",")
    if "LSODA" not in methods:
        methods.insert(0, "LSODA")
    # every row on the kernels generated for its model shape (what `auto` runs once the background child has compiled
    # them, systems/specialise.py), except the NAME@runtime rows: the run-time composition (a shape's first run)
    users = os.environ.get("SWASHPLATE_KERNELS")
    kernels = users or "generated"
    print("sim-s/wall-s: end to end (model build from the caches + integration + outputs) and integration only "
          "(the solver's steps and dense output); x LSODA on both; x pure Py end to end")
    print(f"{'case':30s} {'backend':20s} {'sim-s/wall-s':>12s} {'integr.':>8s} {'wall s':>8s} {'steps':>7s} "
          f"{'RHS calls':>10s} {'x LSODA':>8s} {'(integr.)':>9s} {'x pure Py':>10s}")
    for case in a.cases.split(","):
        py = python_rate(case)
        rates, irates = {}, {}
        for m in methods:
            method, _, on = m.partition("@")
            os.environ["SWASHPLATE_KERNELS"] = on or kernels
            run_case(case, method, 0.1)  # compile / load caches
            runs = [run_case(case, method) for _ in range(a.repeat)]
            os.environ["SWASHPLATE_KERNELS"] = kernels
            wall = statistics.median(r[1] for r in runs)
            iwall = statistics.median(r[4] for r in runs)
            sim, _, steps, rhs, _, used = runs[0]
            rates[m], irates[m] = sim / wall, sim / iwall
            label = m.replace("auto", f"auto={used}") if m.startswith("auto") else m
            print(f"{case:30s} {label:20s} {rates[m]:12.3f} {irates[m]:8.3f} {wall:8.2f} {steps:7d} {rhs:10d} "
                  f"{rates[m] / rates['LSODA']:8.2f} {irates[m] / irates['LSODA']:9.2f} {rates[m] / py:10.1f}",
                  flush=True)
        print(f"{case:30s} {'pure Py':20s} {py:12.4f} {'':8s} {'':8s} {'':7s} {'':10s} {py / rates['LSODA']:8.3f} "
              f"{'':9s} {1.0:10.1f}")
    if a.reproduce:
        if users is None:  # the default policy, as a user runs it
            os.environ.pop("SWASHPLATE_KERNELS", None)
        else:
            os.environ["SWASHPLATE_KERNELS"] = users
        reproduce_wall()  # warm the caches: its children compile every shape's module (waited for)
        from swashplate.compile import cache_dir
        from swashplate.systems.specialise import wait_for_background

        wait_for_background(timeout_s=900, directory=cache_dir("systems"))
        new, old = reproduce_wall(), reproduce_wall(lsoda=True)
        print(f"reproduce (warm caches, 2 workers): {new:.1f} s wall with the default solver, {old:.1f} s with "
              f"LSODA: {old / new:.2f}x")
    print(f"(load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs at the end)")


if __name__ == "__main__":
    main()
