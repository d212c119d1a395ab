"""Record (or check) the golden numbers: the metrics every refactor must leave unchanged.

    python scripts/record_golden.py            # print the current numbers
    python scripts/record_golden.py --write    # overwrite tests/data/golden.json (only when physics changed on purpose)

Recorded before the blocks redesign (issue 9) on the embedded defaults, default solver, no progress display.
``tests/evals/test_golden.py`` recomputes each case with :func:`compute` and compares within 1e-4 relative.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

GOLDEN = Path(__file__).resolve().parents[1] / "tests" / "data" / "golden.json"


def _numbers(d: dict) -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, bool) or v is None:
            continue
        if "wall" in k:  # timings are not golden
            continue
        if isinstance(v, int | float) and math.isfinite(float(v)):
            out[k] = float(v)
    return out


def case_step(params):
    from swashplate.experiments.step import run_step
    from swashplate.solve import SolverOptions

    return _numbers(run_step(params, target_deg=18.0, duration_s=0.2, options=SolverOptions(progress=False)).metrics)


def case_step_pump(params):
    from swashplate.experiments.step import PumpLoad, run_step
    from swashplate.solve import SolverOptions

    run = run_step(params, target_deg=18.0, duration_s=0.15, pump=PumpLoad(speed_rpm=1500, pressure_mpa=35),
                   options=SolverOptions(progress=False))
    return _numbers(run.metrics)


def case_pump(params):
    from swashplate.experiments.pump import run_pump
    from swashplate.solve import SolverOptions

    run = run_pump(params, speed_rpm=1500, pressure_mpa=35, angle_deg=18, duration_s=0.2,
                   options=SolverOptions(progress=False))
    return _numbers(run.summary)


def _switching(params, compensation):
    from swashplate.experiments.switching import run_switching
    from swashplate.solve import SolverOptions

    run = run_switching(params, compensation=compensation, duration_s=0.15, options=SolverOptions(progress=False))
    return _numbers(run.metrics)


def case_switching(params):
    return _switching(params, False)


def case_switching_compensated(params):
    return _switching(params, True)


def case_valve_step(params):
    from swashplate.experiments.valve import run_valve_step
    from swashplate.solve import SolverOptions

    return _numbers(run_valve_step(params, target_deg=18.0, duration_s=0.6, options=SolverOptions(progress=False)).metrics)


def case_bode_margins(params):
    from swashplate.analysis import frequency as fq

    out = {}
    for mech in ("electromechanical", "valve"):
        loop = fq.linear_loop(params, mech, math.radians(9.0))
        for k, v in _numbers(fq.loop_margins(loop)).items():
            out[f"{mech}.{k}"] = v
        cl = fq.closed_loop_response(loop, [1.0, 5.0, 20.0])
        for f, g in zip((1, 5, 20), cl["gain_db"], strict=True):
            out[f"{mech}.closed_gain_db_{f}hz"] = float(g)
    return out


def case_identify(params):
    from swashplate.experiments.piezo import identify, measurement_from_columns, simulate_experiment

    meas = measurement_from_columns(simulate_experiment(params, seed=0))
    res = identify(meas, params, "improved", seed=0, n_particles=20, n_iterations=60)
    out = {"fitness": res["pso"]["fitness"], "reference_fitness": res["reference_fit"]["fitness"]}
    out.update({f"params.{k}": v for k, v in res["pso"]["params"].items()})
    out.update({f"reference.{k}": v for k, v in res["reference_fit"]["params"].items()})
    return _numbers(out)


CASES = {name[5:]: fn for name, fn in dict(globals()).items() if name.startswith("case_")}


def compute(name: str) -> dict:
    from swashplate.params import default_parameters

    return CASES[name](default_parameters())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--write", action="store_true", help="overwrite tests/data/golden.json")
    ap.add_argument("--only", default="", help="comma-separated case names")
    a = ap.parse_args(argv)
    names = [n for n in CASES if not a.only or n in a.only.split(",")]
    data = json.loads(GOLDEN.read_text()) if GOLDEN.exists() else {}
    for n in names:
        data[n] = compute(n)
        print(n, json.dumps(data[n], indent=1), flush=True)
    if a.write:
        GOLDEN.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
        print(f"wrote {GOLDEN}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
