"""The sine test's periodic steady-state detector gives today's fixed-length answer at a fraction of the cost."""

import math

import pytest

from swashplate.analysis import frequency as fq
from swashplate.analysis.sine import _settled
from swashplate.solve import SolverOptions

QUIET = SolverOptions(progress=False)


@pytest.mark.parametrize("mech, amp_deg, f_hz", [
    ("electromechanical", 1.0, 2.0),
    ("electromechanical", 1.0, 9.0),
    ("electromechanical", 1.0, 30.0),
    ("valve", 0.25, 5.0),
])
def test_steady_state_detector_agrees_with_fixed_length_test(paper_params, mech, amp_deg, f_hz):
    off, amp = math.radians(9.0), math.radians(amp_deg)
    fixed = fq.sine_test(paper_params, mech, off, amp, f_hz, QUIET, steady_state=False)
    fast = fq.sine_test(paper_params, mech, off, amp, f_hz, QUIET, steady_state=True)
    assert abs(20 * math.log10(fast.gain / fixed.gain)) < 0.2
    assert abs((fast.phase_deg - fixed.phase_deg + 180) % 360 - 180) < 2.0
    assert fast.duration_s < fixed.duration_s  # simulated time, not wall time
    assert fast.distortion == pytest.approx(fixed.distortion, abs=0.02)


def test_settled_needs_successive_agreement():
    from swashplate.analysis import sine

    tol_db, tol_deg = sine.STEADY_TOL_DB, sine.STEADY_TOL_DEG
    steady = [(-3.0, -60.0)] * 3
    assert _settled(steady)
    assert not _settled(steady[:2])  # one pair is not enough
    assert not _settled([(-3.0, -60.0), (-3.0 + 2 * tol_db, -60.0), (-3.0, -60.0)])
    assert not _settled([(-3.0, -60.0), (-3.0, -60.0 + 2 * tol_deg), (-3.0, -60.0)])
    assert _settled([(0.0, 179.95), (0.0, -179.95), (0.0, 179.95)])  # phase wraps at +-180


def test_default_sine_test_integrator_is_compiled_and_agrees_with_lsoda(paper_params):
    off, amp, f = math.radians(9.0), math.radians(1.0), 9.0
    default = fq.sine_test(paper_params, "electromechanical", off, amp, f)
    rosw = fq.sine_test(paper_params, "electromechanical", off, amp, f,
                        SolverOptions(progress=False, method="ROS34PW2"))
    lsoda = fq.sine_test(paper_params, "electromechanical", off, amp, f, QUIET)
    assert (default.gain, default.phase_deg) == (rosw.gain, rosw.phase_deg)
    assert abs(20 * math.log10(default.gain / lsoda.gain)) < 0.01
    assert abs(default.phase_deg - lsoda.phase_deg) < 0.1
