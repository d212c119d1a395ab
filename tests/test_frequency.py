"""Frequency-response analysis: closed forms for the helpers, loop breaking, linearised margins."""

import math

import control
import numpy as np
import pytest

from swashplate.analysis import frequency as fq


def test_cutoff_of_first_order_lag():
    fc = 7.0
    sys = control.tf([1], [1 / (2 * math.pi * fc), 1])
    f = np.logspace(-1, 2, 300)
    g = 20 * np.log10(np.abs(fq._freqresp(sys, f)))
    # |T| = 1/sqrt(1 + (f/fc)^2) = 10^(-3/20) at f = fc sqrt(10^0.3 - 1)
    assert fq.cutoff_frequency(f, g) == pytest.approx(fc * math.sqrt(10**0.3 - 1), rel=1e-3)
    assert fq.cutoff_frequency(f, np.zeros_like(f)) is None


def test_fit_fundamental_recovers_amplitude_and_phase():
    t = np.linspace(0, 2, 4001)
    y = 0.3 + 0.7 * np.sin(2 * np.pi * 3 * t - 0.4) + 0.05 * np.sin(2 * np.pi * 9 * t)
    amp, ph, off, rms = fq.fit_fundamental(t, y, 3.0)
    assert amp == pytest.approx(0.7, rel=1e-6) and ph == pytest.approx(-0.4, abs=1e-6) and off == pytest.approx(0.3)
    assert rms == pytest.approx(0.05 / math.sqrt(2), rel=1e-3)


def test_rate_limiter_describing_function():
    # triangle output: fundamental 8a/pi^2 with a = R/(4f) -> gain 4/(pi nu); -3 dB at nu = 4 sqrt(2)/pi
    assert fq.rate_limit_nu() == pytest.approx(4 * math.sqrt(2) / math.pi, rel=0.01)
    est = fq.rate_limit_cutoff_hz(2.0, 0.1)
    assert est["onset_hz"] == pytest.approx(2.0 / (2 * math.pi * 0.1))


def test_margins_from_closed_loop_match_control_margin():
    s = control.tf("s")
    loop = 2 * math.pi * 10 / s / (s / (2 * math.pi * 40) + 1) / (s / (2 * math.pi * 80) + 1)
    gm, pm, wpc, wgc = control.margin(loop)
    f = np.logspace(0, 2.5, 400)
    t = fq._freqresp(control.feedback(loop, 1), f)
    m = fq.margins_from_closed_loop(f, t)
    assert m["phase_margin_deg"] == pytest.approx(pm, abs=0.5)
    assert m["gain_margin_db"] == pytest.approx(20 * math.log10(gm), abs=0.2)
    assert m["crossover_hz"] == pytest.approx(wgc / (2 * math.pi), rel=0.01)


@pytest.fixture(scope="module")
def loops(paper_params):
    return {m: fq.linear_loop(paper_params, m, math.radians(9.0)) for m in fq.MECHANISMS}


@pytest.mark.parametrize("mech", fq.MECHANISMS)
def test_broken_loop_closes_to_the_closed_loop(loops, mech):
    """T = L / (1 + L): the loop is broken at the position controller's output, error-driven, unity feedback."""
    lp = loops[mech]
    f = np.logspace(-1, 2.5, 60)
    t_direct = fq._freqresp(lp.closed, f)
    t_loop = fq._freqresp(control.feedback(lp.loop, 1), f)
    assert np.max(np.abs(t_direct - t_loop)) < 1e-6


def test_linearised_design_margins_and_cutoffs(loops):
    f = np.logspace(-1, 2.5, 400)
    out = {}
    for mech, lp in loops.items():
        m = fq.loop_margins(lp)
        assert m["phase_margin_deg"] >= 45.0
        assert m["gain_margin_db"] >= 10.0
        r = fq.closed_loop_response(lp, f)
        assert r["dc_gain"] == pytest.approx(1.0, abs=2e-3)
        out[mech] = fq.cutoff_frequency(f, r["gain_db"])
    # small signal: both tens of Hz; the electronic mechanism a little above the valve-controlled one
    assert out["electromechanical"] > out["valve"] > 5.0


def test_bad_mechanism_is_a_config_error(paper_params):
    from swashplate.errors import ConfigError

    with pytest.raises(ConfigError, match="mechanism"):
        fq.linear_loop(paper_params, "hydrostatic", 0.1)
