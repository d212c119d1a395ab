"""Validation on data no one here produced: the Noël–Schoukens hysteretic benchmark (doi:10.4121/12967592).

m ÿ + c ẏ + k y + z = u,  ż = α ẏ − β(γ|ẏ||z|^{ν−1}z + δ ẏ|z|^ν); with ν = 1 this is our operator
ż = α ẏ − β'|ẏ|z − λ' ẏ|z| driven by ẏ, with β' = βγ = 800 and λ' = βδ = −1100 (note the sign: δ < 0, so
β' + λ' = −300 < 0 and the branch is *unbounded* in principle; the benchmark's displacements stay small).
z enters the oscillator with a plus sign, exactly as the operator output (no sign flip).

Input between samples (README: integrated at 15 kHz = 20 × 750 Hz, then decimated). Tried here:
zero-order hold ~16 % NRMSE, linear interpolation ~1 %, band-limited (FFT) interpolation 0.04 % on the
multisine: the organisers' input was band-limited, i.e. generated at 15 kHz. The sine sweep is the analytic
chirp u = 40 sin(2π(18 t + t²/12)) (matches the file to 6e-10 N), reproduced to ~0.39 %; their Newmark scheme
at 15 kHz (average acceleration, trapezoidal z) reproduces it equally (0.38 %), so the residual is neither our
integrator (converged: 20× and 40× upsampling agree to 1e-7) nor the input convention.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from swashplate.physics.piezo import hysteretic_oscillator

MAT = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "bouc-wen-benchmark" / "bouc-wen.mat"
NS = dict(mass_kg=2.0, damping_n_s_per_m=10.0, stiffness_n_per_m=5e4, alpha=5e4, beta=1e3 * 0.8, lam=1e3 * -1.1)


@pytest.fixture(scope="module")
def data():
    if not MAT.is_file():
        pytest.skip(f"Noël–Schoukens data not found at {MAT} (a copy of shared/ must sit beside the repo)")
    from scipy.io import loadmat

    return loadmat(MAT)


def _nrmse(y, ref):
    return float(np.sqrt(np.mean((y - ref) ** 2)) / np.sqrt(np.mean(ref**2)))


def test_multisine_steady_state(data):
    u = data["uval_multisine"].ravel()
    yref = data["yval_multisine"].ravel()
    y = hysteretic_oscillator(u, 750.0, upsample=20, interpolation="fft", periods=4, **NS)
    e = _nrmse(y, yref)
    print(f"NS multisine NRMSE = {e:.2e}")
    assert e < 1e-3
    # the input convention matters: zero-order hold does not reproduce the benchmark
    y_zoh = hysteretic_oscillator(u, 750.0, upsample=20, interpolation="zoh", periods=4, **NS)
    assert _nrmse(y_zoh, yref) > 0.05


@pytest.mark.slow
def test_sine_sweep_from_rest(data):
    u = data["uval_sinesweep"].ravel()
    yref = data["yval_sinesweep"].ravel()
    y = hysteretic_oscillator(u, 750.0, upsample=20, interpolation="fft", **NS)
    e = _nrmse(y, yref)
    print(f"NS sine sweep NRMSE = {e:.2e}")
    assert e < 5e-3


def test_wrong_sign_fails(data):
    """Mapping check: flipping the sign of λ' (βδ) destroys the fit."""
    u = data["uval_multisine"].ravel()
    yref = data["yval_multisine"].ravel()
    bad = {**NS, "lam": -NS["lam"]}
    y = hysteretic_oscillator(u, 750.0, upsample=20, interpolation="fft", periods=4, **bad)
    assert _nrmse(y, yref) > 0.05
