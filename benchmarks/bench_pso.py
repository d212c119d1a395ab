"""Benchmark: one improved-PSO identification of Eq 17 (40 particles × 300 iterations, 2000 samples).

Baseline, measured in the same run: the same search (same swarm, iterations, bounds and data) with
pyswarms' ``GlobalBestPSO`` (constant w, c1, c2 = the standard-PSO constants) and a numpy cost vectorised
over particles (a Python loop over samples, the same exact operator update written with numpy).
Prints both wall times and their ratio; also the serial vs ``prange`` cost kernel.

    .venv/bin/python benchmarks/bench_pso.py
"""

from __future__ import annotations

import logging
import time

import numpy as np

from swashplate.identify import pso
from swashplate.identify.bouc_wen_fit import BoucWenProblem, swarm_cost
from swashplate.params import load_parameters
from swashplate.physics import piezo as pz


def numpy_cost(theta, u, y):
    """Same fitness (nrmse_range) as the compiled kernel, numpy over particles."""
    k1, k2, dp, a, b, lam = theta.T
    c1, c2 = b + lam, b - lam
    h = np.zeros(theta.shape[0])
    acc = np.zeros(theta.shape[0])

    def piece(g, d, c):
        x = c * d
        em = np.expm1(-x)
        small = np.abs(x) < 1e-8
        xs = np.where(small, 1.0, x)
        return g * (1 + em) + np.where(small, a * d * (1 - 0.5 * x), -a * d * em / xs)

    def advance(g, d):
        neg = g < 0
        ge = piece(g, d, c2)
        x = -c2 * g / np.where(a > 0, a, 1.0)
        ratio = np.where(np.abs(x) < 1e-8, 1.0, np.log1p(np.maximum(x, -0.999999)) / np.where(np.abs(x) < 1e-8, 1.0, x))
        ds = np.minimum((-g / np.where(a > 0, a, 1.0)) * ratio, d)
        crossed = neg & (ge > 0)
        g0 = np.where(crossed, 0.0, g)
        d0 = np.where(crossed, d - ds, d)
        return np.where(neg & ~crossed, ge, piece(g0, d0, c1))

    for i in range(u.size):
        if i > 0:
            du = u[i] - u[i - 1]
            s = 1.0 if du >= 0 else -1.0
            h = s * advance(s * h, abs(du))
        e = y[i] - (((k1 * u[i] + k2) * u[i] + dp) * u[i] - h)
        acc += e * e
    f = np.sqrt(acc / u.size) / (y.max() - y.min())
    return np.where(np.isfinite(f), f, 1e10)


def main() -> None:
    logging.getLogger("pyswarms").setLevel(logging.ERROR)
    import pyswarms as ps

    p = load_parameters(None)
    th = np.array([pz.TABLE2[k] for k in pz.PARAM_NAMES])
    t = np.arange(2000) / 1000.0
    u = 30 + 30 * np.sin(2 * np.pi * t)
    y = pz.bouc_wen_force(u, th)[0] + 0.5 * np.random.default_rng(0).standard_normal(u.size)
    lo, hi = np.array(p.pso.lower_bounds), np.array(p.pso.upper_bounds)
    prob = BoucWenProblem(u, y)
    T = lo + np.random.default_rng(1).random((40, 6)) * (hi - lo)
    assert np.allclose(numpy_cost(T, u, y), np.minimum(prob.cost(T), 1e10), rtol=1e-9), "numpy cost disagrees"

    for par in (False, True):  # warm up (compile / load cache) and time the kernel
        swarm_cost(T, u, y, parallel=par)
        t0 = time.perf_counter()
        for _ in range(50):
            swarm_cost(T, u, y, parallel=par)
        print(f"cost kernel, 40 particles x 2000 samples, {'prange' if par else 'serial'}: "
              f"{(time.perf_counter() - t0) / 50 * 1e3:.3f} ms")
    t0 = time.perf_counter()
    numpy_cost(T, u, y)
    print(f"numpy cost, same swarm: {(time.perf_counter() - t0) * 1e3:.1f} ms")

    s = pso.PsoSettings.from_params(p.pso, "improved", n_particles=40, n_iterations=300)
    t0 = time.perf_counter()
    r = pso.minimize(prob.cost, lo, hi, s, seed=0)
    ours = time.perf_counter() - t0
    print(f"swashplate improved PSO 40 x 300 on 2000 samples: {ours:.3f} s, fitness {r.fitness:.5g}")

    opt = ps.single.GlobalBestPSO(
        n_particles=40, dimensions=6, options={"c1": p.pso.standard_c1, "c2": p.pso.standard_c2, "w": p.pso.standard_w},
        bounds=(lo, hi),
    )
    t0 = time.perf_counter()
    best, _ = opt.optimize(lambda x: numpy_cost(x, u, y), iters=300, verbose=False)
    base = time.perf_counter() - t0
    print(f"pyswarms GlobalBestPSO + numpy cost, 40 x 300:    {base:.3f} s, fitness {best:.5g}")
    print(f"ratio (pyswarms+numpy / swashplate): {base / ours:.1f}x")


if __name__ == "__main__":
    main()
