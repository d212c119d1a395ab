"""The Hopsan in-line valve-plate table (scripts/hopsan_valve_plate.py) against the timing of the reference
README (../shared/data/hopsan-inline/README.md §3.3, piston 0, shaft angle ψ = θ)."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from swashplate.params.tables import read_valve_plate_table

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
import hopsan_valve_plate as hv  # noqa: E402

A_MAX = 1.083574e-4


def _areas(psi_deg):
    return hv.area(psi_deg + hv.U_OFFSET_DEG), hv.area(psi_deg + hv.U_OFFSET_DEG - 180.0)


def test_area_law_timing_matches_the_reference_table():
    a, b = _areas(317.9)
    assert a == 0.0 and b > 0.0  # A closed just before its notch starts (317.997 deg); B still in its notch
    assert _areas(318.2)[0] > 0.0
    assert _areas(8.7)[0] == pytest.approx(A_MAX, rel=1e-6) and _areas(105.9)[0] == pytest.approx(A_MAX, rel=1e-6)
    assert _areas(156.2)[0] == 0.0 and _areas(155.9)[0] > 0.0  # A closes at 156.097 deg
    assert _areas(188.7)[1] == pytest.approx(A_MAX, rel=1e-6) and _areas(336.2)[1] == 0.0
    assert hv.notch(hv.G1) == pytest.approx(1.166227e-6, rel=1e-5) and hv.notch(hv.G2) == pytest.approx(1.109485e-6, rel=1e-5)


def test_shipped_csv_is_the_generator_output_in_swashplate_angles():
    ang, a_del, a_suc = read_valve_plate_table(ROOT / "examples" / "hopsan_inline" / "valve_plate.csv")
    t = hv.table()
    assert np.allclose(np.rad2deg(ang), t[:, 0]) and np.allclose(a_suc, t[:, 1], rtol=1e-8, atol=1e-15)
    # phi = psi + 4.8 rad - 90 deg: Hopsan's BDC (psi = 174.98 deg) is swashplate's phi = 0 (largest volume)
    assert math.degrees(hv.OFFSET_RAD) - 90.0 + 174.98 == pytest.approx(360.0, abs=0.01)
    # delivery (B) open from 37 deg before BDC to 18.9 deg before TDC: phi 323.0 ... 161.1 deg
    k = np.searchsorted(t[:, 0], [322.9, 323.2, 161.0, 161.3])
    assert t[k[0], 2] == 0.0 and t[k[1], 2] > 0.0 and t[k[2], 2] > 0.0 and t[k[3], 2] == 0.0
