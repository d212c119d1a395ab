"""Golden numbers (``scripts/record_golden.py``): the metrics of the embedded defaults must not move.

Two records (the recorder's docstring says why there are two):

* ``golden.json``, recorded before the blocks redesign with LSODA at rtol 1e-6: LSODA at rtol 1e-6 must still
  give every number within 1e-4 relative (the solver-free cases, linear margins and the piezo identification,
  are computed as they are).
* ``golden_reference.json``, the ODE cases at rtol 1e-10 with two integrators agreeing: the default solver at its
  default tolerance must come within 1e-4 relative of it, and LSODA at rtol 1e-6, the cross-check, within
  ``LSODA_REL`` = 5e-4: its own error at rtol 1e-6 reaches 3.4e-4 (the step's peak nut deflection, a 4 um
  deflection resolved to 1.4 nm; the pump's peak swash moment -1.8e-4), which is why golden.json, recorded with it,
  cannot be the yardstick for another solver.

Floors, each below what a change of physics would produce: metrics that are times read off the sampled trace
(rise, settling, peak, unloaded time) are quantised at the 10 kHz sample rate, so they may move by one sample
(1e-4 s); small angles and percentages (overshoot 0.04 %, steady-state error -0.006 deg) by 1e-5 in their unit, the
solver's own accuracy on an 18 deg angle at rtol 1e-6; ``compression_loss_fraction`` = 1 - eta_v - leakage
fraction, a difference of fractions of the geometric flow, by 1e-4 of that flow (1e-4 relative on eta_v; against
the reference only).
"""

import functools
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
import record_golden  # noqa: E402

GOLDEN = json.loads(record_golden.GOLDEN.read_text())
REFERENCE = json.loads(record_golden.REFERENCE.read_text())["cases"]

REL = 1e-4
LSODA_REL = 5e-4


def _floor(key: str, reference: bool) -> float:
    if key.endswith("_time_s") or key.endswith("unloaded_s"):
        return 1.01e-4
    if key.endswith("_deg") or key.endswith("_pct"):
        return 1e-5
    if reference and key.endswith("loss_fraction"):
        return REL
    return 0.0


@functools.cache
def _run(case: str, solver: str) -> dict:
    """One run per case and solver for the whole session (``golden``: LSODA at rtol 1e-6; ``default``)."""
    if solver == "golden" and case not in record_golden.SOLVER_FREE:
        return record_golden.compute(case, **record_golden.GOLDEN_SOLVER)
    return record_golden.compute(case)


def _compare(case: str, now: dict, want: dict, rel: float = REL, reference: bool = False) -> None:
    assert set(want) <= set(now), f"metrics gone: {sorted(set(want) - set(now))}"
    bad = {k: (now[k], v) for k, v in want.items() if abs(now[k] - v) > rel * abs(v) + _floor(k, reference)}
    assert not bad, f"{case}: changed (now, recorded): {bad}"


@pytest.mark.slow
@pytest.mark.xdist_group("golden")
@pytest.mark.parametrize("case", sorted(GOLDEN))
def test_golden_numbers_unchanged(case):
    _compare(case, _run(case, "golden"), GOLDEN[case])


@pytest.mark.slow
@pytest.mark.xdist_group("golden")
@pytest.mark.parametrize("solver", ["golden", "default"], ids=["lsoda-1e-6", "default-solver"])
@pytest.mark.parametrize("case", sorted(REFERENCE))
def test_within_the_tight_reference(case, solver):
    _compare(case, _run(case, solver), REFERENCE[case], LSODA_REL if solver == "golden" else REL, reference=True)


def test_reference_covers_every_ode_case_and_its_solvers_agree():
    ode_cases = set(record_golden.CASES) - set(record_golden.SOLVER_FREE)
    assert set(REFERENCE) == ode_cases
    ref = json.loads(record_golden.REFERENCE.read_text())
    assert [s["method"] for s in ref["solvers"]] == ["ROS34PW2", "LSODA"]
    assert all(s["rtol"] <= 1e-9 for s in ref["solvers"])
    for case, want in ref["cases"].items():
        assert record_golden.disagreement(ref["cross_check"][case], want) <= record_golden.REFERENCE_AGREEMENT, case
