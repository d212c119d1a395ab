"""The compiled-only dispatchers of the block kernels and physics helpers (swashplate.compile)."""

import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
from numba import njit

from swashplate.compile import CompiledOnly, compiled_only, kernel


@compiled_only
def scaled_sum(a, b):  # compiled-only: called by the kernel and the caller below, and from Python by the tests
    return 2.0 * a + b


@kernel
def scaled_out(t, x, y):
    y[0] = scaled_sum(t, x[0])


@njit(cache=True)
def call_scaled_out(t, x):
    y = np.zeros(1)
    scaled_out(t, x, y)
    return y[0]


def test_compiled_code_calls_the_compiled_only_version_and_python_a_twin_with_the_wrappers():
    assert isinstance(scaled_sum, CompiledOnly) and isinstance(scaled_out, CompiledOnly)
    assert call_scaled_out(1.5, np.array([0.25])) == 3.25  # compiled code: no wrapper needed
    for opt in ("no_cpython_wrapper", "no_cfunc_wrapper"):
        assert scaled_sum.targetoptions[opt] is True
        assert opt not in scaled_sum.python_callable.targetoptions
    assert scaled_out.targetoptions["_nrt"] is False and scaled_out.python_callable.targetoptions["_nrt"] is False
    # from Python: the twin (the compiled-only one has no wrapper to jump to), the same function
    assert scaled_sum(1.5, 0.25) == 3.25
    y = np.zeros(1)
    scaled_out(1.5, np.array([0.25]), y)
    assert y[0] == 3.25
    assert scaled_sum.python_callable is scaled_sum.python_callable  # made once
    assert scaled_sum.python_callable.py_func is scaled_sum.py_func  # the same function, with the wrappers
    # pickled (a pool worker): still compiled-only, its Python calls still go to a twin
    back = pickle.loads(pickle.dumps(scaled_sum))
    assert isinstance(back, CompiledOnly) and back(1.0, 1.0) == 3.0


def test_the_two_versions_keep_cache_files_of_their_own(tmp_path):
    """The compiled-only compilation sits under ``<name>__compiled-<line>``, never under numba's usual name (which a
    build with the wrappers, the twin or another version of the package, reads); a second process loads both."""
    code = ("import numpy as np, tests.test_jit as m; "
            "r = m.call_scaled_out(1.5, np.array([0.25])) + m.scaled_sum(1.0, 1.0); "
            "print(r, sum(m.scaled_sum.stats.cache_hits.values()), sum(m.scaled_sum.python_callable.stats.cache_hits.values()))")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    root = Path(__file__).resolve().parents[1]
    first = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True, text=True, check=True)
    assert first.stdout.split() == ["6.25", "0", "0"]
    names = sorted(p.name for p in tmp_path.rglob("*.nbi") if "scaled_sum" in p.name)
    assert len(names) == 2 and sum("scaled_sum__compiled-" in n for n in names) == 1, names
    # the next process: the caller from its cache (it holds the compiled-only code it links), the twin from its own
    second = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True, text=True, check=True)
    assert second.stdout.split() == ["6.25", "0", "1"]


def test_the_coupled_model_builds_and_runs_with_numbas_jit_disabled():
    """``NUMBA_DISABLE_JIT=1`` (the pure-Python baseline of the benchmarks): the decorators give the functions
    themselves, and the coupled model's start (the Python body of the swash source) works on them."""
    code = ("from swashplate.params import default_parameters; from swashplate.experiments.step import run_step, "
            "PumpLoad; r = run_step(default_parameters(), target_deg=18.0, duration_s=2e-5, "
            "pump=PumpLoad(pre_roll_s=0.0)); print(r.result.stats.steps > 0)")
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0 and out.stdout.split()[-1] == "True", out.stderr[-2000:]
