"""Golden numbers: the metrics recorded before the blocks redesign (``scripts/record_golden.py``) must not move.

Each case reruns the experiment on the embedded defaults with the default solver and compares every recorded
metric within 1e-4 relative. Two floors, both below what a change of physics would produce: metrics that are
times read off the sampled trace (rise, settling, peak, unloaded time) are quantised at the 10 kHz sample rate,
so they may move by one sample (1e-4 s); small angles and percentages (overshoot 0.04 %, steady-state error
-0.006 deg) by 1e-5 in their unit, the solver's own accuracy on an 18 deg angle at rtol 1e-6.
"""

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = json.loads((ROOT / "tests" / "data" / "golden.json").read_text())
sys.path.insert(0, str(ROOT / "scripts"))
import record_golden  # noqa: E402

REL = 1e-4


def _floor(key: str) -> float:
    if key.endswith("_time_s") or key.endswith("unloaded_s"):
        return 1.01e-4
    if key.endswith("_deg") or key.endswith("_pct"):
        return 1e-5
    return 0.0


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(GOLDEN))
def test_golden_numbers_unchanged(case):
    now = record_golden.compute(case)
    want = GOLDEN[case]
    assert set(want) <= set(now), f"metrics gone: {sorted(set(want) - set(now))}"
    bad = {k: (now[k], v) for k, v in want.items() if abs(now[k] - v) > REL * abs(v) + _floor(k)}
    assert not bad, f"{case}: changed (now, golden): {bad}"
