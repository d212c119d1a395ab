"""The Hopsan 2.24 in-line 9-piston reference case (examples/hopsan_inline.toml) against the reference figures of
../shared/data/hopsan-inline/README.md §5 (clean base case: constant 1500 rpm, fixed K_v load)."""

import math
from pathlib import Path

import numpy as np
import pytest

from swashplate.analysis.ripple import revolution_window
from swashplate.experiments.pump import run_pump
from swashplate.params import load_parameters
from swashplate.solve import SolverOptions

ROOT = Path(__file__).resolve().parents[2]

#: README §5, Hopsan 2.24, Ts = 1e-5 s, 10 whole revolutions 0.56-0.96 s.
REFERENCE = {"delivery_mpa": 20.4171, "flow_l_min": 45.47, "torque_nm": 130.75, "ripple_hz": 225.0,
             "delivery_pp_kpa": 178.8, "torque_pp_nm": 17.8, "chamber_min_mpa": -0.16, "chamber_max_mpa": 37.2}


def hopsan_comparison(duration_s: float = 1.0, settle_revs: int = 14) -> dict:
    params = load_parameters(ROOT / "examples" / "hopsan_inline.toml")
    run = run_pump(params, angle_deg=13.0, duration_s=duration_s, settle_revs=settle_revs,
                   options=SolverOptions(progress=False, sample_rate_hz=100_000))
    s, r = run.summary, run.result
    mask = revolution_window(r["shaft_angle_rad"], settle_revs)
    ch = np.concatenate([r[f"chamber_pressure_{i + 1}_pa"][mask] for i in range(9)])
    return {"delivery_mpa": s["mean_delivery_pressure_mpa"], "flow_l_min": s["mean_flow_l_min"],
            "torque_nm": s["mean_shaft_torque_nm"], "ripple_hz": s["flow_ripple_fundamental_hz"],
            "delivery_pp_kpa": s["pressure_ripple_mpa"] * 1e3, "torque_pp_nm": s["shaft_torque_ripple_nm"],
            "chamber_min_mpa": float(ch.min()) / 1e6, "chamber_max_mpa": float(ch.max()) / 1e6}


@pytest.mark.slow
def test_hopsan_inline_base_case():
    ours = hopsan_comparison()
    for k in ("delivery_mpa", "flow_l_min", "torque_nm"):
        assert ours[k] == pytest.approx(REFERENCE[k], rel=0.01), (k, ours)
    assert ours["ripple_hz"] == pytest.approx(REFERENCE["ripple_hz"], abs=1e-6), ours
    for k in ("delivery_pp_kpa", "torque_pp_nm"):
        assert ours[k] == pytest.approx(REFERENCE[k], rel=0.10), (k, ours)
    span = REFERENCE["chamber_max_mpa"] - REFERENCE["chamber_min_mpa"]
    assert ours["chamber_max_mpa"] - ours["chamber_min_mpa"] == pytest.approx(span, rel=0.10), ours
    assert math.isfinite(ours["chamber_min_mpa"])
