"""Record (or check) the golden numbers: the metrics every refactor must leave unchanged.

    python scripts/record_golden.py                        # print the numbers of golden.json, recomputed
    python scripts/record_golden.py --write                # re-record tests/data/golden.json (LSODA, rtol 1e-6)
    python scripts/record_golden.py --reference --write    # re-record tests/data/golden_reference.json

Two files, both read by ``tests/evals/test_golden.py``:

* ``golden.json``: the embedded defaults with LSODA at rtol 1e-6, no progress display: LSODA must keep
  reproducing it within 1e-4 relative.
* ``golden_reference.json``: the cases that integrate an ODE, recorded at a tight tolerance (rtol 1e-10, every
  absolute tolerance x 1e-3) with two unrelated integrators, ROS34PW2 and LSODA, that must agree within
  ``REFERENCE_AGREEMENT`` relative on every metric (else nothing is written); the file holds ROS34PW2's numbers
  (``cases``) and LSODA's (``cross_check``). Both LSODA at rtol 1e-6 and the default solver at its default tolerance must come within
  1e-4 relative of it. Why a second file: the LSODA record carries LSODA's own error at rtol 1e-6 (e.g. the step's
  peak nut deflection is 3.4e-4 below the converged value, the pump's peak swash moment 1.8e-4), so another
  correct solver cannot be asked to repeat it; the converged numbers are what both must approach.
Re-record only when physics changed on purpose, and say why in the commit.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

DATA = Path(__file__).resolve().parents[1] / "tests" / "data"
GOLDEN = DATA / "golden.json"
REFERENCE = DATA / "golden_reference.json"
#: Solver of the record in golden.json.
GOLDEN_SOLVER = {"method": "LSODA", "rtol": 1e-6}
#: Solvers and tolerances of the tight reference: the first one's numbers are written.
REFERENCE_SOLVERS = ({"method": "ROS34PW2", "rtol": 1e-10, "atol_scale": 1e-3},
                     {"method": "LSODA", "rtol": 1e-10, "atol_scale": 1e-3})
#: Largest relative disagreement between the reference solvers on any metric.
REFERENCE_AGREEMENT = 1e-5
#: Cases whose numbers do not come from an ODE solver (linear analysis; the piezo rig's own fixed-step model).
SOLVER_FREE = ("bode_margins", "identify")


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


def case_step(params, options):
    from swashplate.experiments.step import run_step

    return _numbers(run_step(params, target_deg=18.0, duration_s=0.2, options=options).metrics)


def case_step_pump(params, options):
    from swashplate.experiments.step import PumpLoad, run_step

    run = run_step(params, target_deg=18.0, duration_s=0.15, pump=PumpLoad(speed_rpm=1500, pressure_mpa=35),
                   options=options)
    return _numbers(run.metrics)


def case_pump(params, options):
    from swashplate.experiments.pump import run_pump

    run = run_pump(params, speed_rpm=1500, pressure_mpa=35, angle_deg=18, duration_s=0.2,
                   options=options)
    return _numbers(run.summary)


def _switching(params, compensation, options):
    from swashplate.experiments.switching import run_switching

    run = run_switching(params, compensation=compensation, duration_s=0.15, options=options)
    return _numbers(run.metrics)


def case_switching(params, options):
    return _switching(params, False, options)


def case_switching_compensated(params, options):
    return _switching(params, True, options)


def case_valve_step(params, options):
    from swashplate.experiments.valve import run_valve_step

    return _numbers(run_valve_step(params, target_deg=18.0, duration_s=0.6, options=options).metrics)


def case_bode_margins(params, options):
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


def case_identify(params, options):
    from swashplate.experiments.piezo import identify, measurement_from_columns, simulate_experiment

    meas = measurement_from_columns(simulate_experiment(params, seed=0))
    res = identify(meas, params, "improved", seed=0, n_particles=20, n_iterations=60)
    out = {"fitness": res["pso"]["fitness"], "reference_fitness": res["reference_fit"]["fitness"]}
    out.update({f"params.{k}": v for k, v in res["pso"]["params"].items()})
    out.update({f"reference.{k}": v for k, v in res["reference_fit"]["params"].items()})
    return _numbers(out)


CASES = {name[5:]: fn for name, fn in dict(globals()).items() if name.startswith("case_")}


def compute(name: str, method: str | None = None, rtol: float | None = None, atol_scale: float | None = None) -> dict:
    """The metrics of case ``name`` on the embedded defaults (solver: the default unless given)."""
    from swashplate.params import default_parameters
    from swashplate.solve import SolverOptions

    kw = {k: v for k, v in (("method", method), ("rtol", rtol), ("atol_scale", atol_scale)) if v is not None}
    return CASES[name](default_parameters(), SolverOptions(progress=False, **kw))


def disagreement(a: dict, b: dict) -> float:
    """Largest relative difference between the metrics ``a`` and ``b`` (absolute where ``b`` is zero)."""
    return max((abs(a[k] - v) / abs(v) if v else abs(a[k]) for k, v in b.items()), default=0.0)


def record_reference(names, path: Path = REFERENCE) -> dict:
    """The tight-tolerance reference of the ODE cases in ``names`` (updating ``path``); raises if the two solvers
    disagree."""
    data = json.loads(path.read_text()) if path.exists() else {"cases": {}, "cross_check": {}}
    data["solvers"] = list(REFERENCE_SOLVERS)
    for n in names:
        if n in SOLVER_FREE:
            continue
        first, second = (compute(n, **s) for s in REFERENCE_SOLVERS)
        worst = disagreement(second, first)
        if worst > REFERENCE_AGREEMENT:
            raise SystemExit(f"error: {n}: the reference solvers disagree by {worst:.2g} relative; nothing written")
        data["cases"][n], data["cross_check"][n] = first, second
        print(n, f"(solvers agree within {worst:.1e})", json.dumps(first, indent=1), flush=True)
    return data


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--write", action="store_true", help="overwrite the golden file")
    ap.add_argument("--reference", action="store_true", help="the tight-tolerance reference (golden_reference.json)")
    ap.add_argument("--only", default="", help="comma-separated case names")
    ap.add_argument("--out", type=Path, default=None, help="write here instead (e.g. one file per case, in parallel)")
    a = ap.parse_args(argv)
    names = [n for n in CASES if not a.only or n in a.only.split(",")]
    if a.reference:
        path = a.out or REFERENCE
        data = record_reference(names, path)
    else:
        path = a.out or GOLDEN
        data = json.loads(path.read_text()) if path.exists() else {}
        for n in names:
            data[n] = compute(n, **({} if n in SOLVER_FREE else GOLDEN_SOLVER))
            print(n, json.dumps(data[n], indent=1), flush=True)
    if a.write:
        path.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
