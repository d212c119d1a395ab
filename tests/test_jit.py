"""The compiled-only dispatchers of the block kernels and physics helpers (physics/jit.py)."""

import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
from numba import njit, types

from swashplate.physics.jit import CompiledOnly, compiled_only, kernel


@compiled_only
def scaled_sum(a, b):  # compiled-only: called by the kernel and the caller below, and from Python by the tests
    return 2.0 * a + b


@compiled_only
def scaled_sum_twice(a, b):  # a name that starts with the other's: their Python calls' modules must both stay
    return 2.0 * scaled_sum(a, b)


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
    # the twin is a one-line function of a generated module that calls the compiled-only one: its compilation
    # linked (and so compiled) the compiled-only version at the types of the call, not a second full copy
    twin_module = scaled_sum.python_callable.py_func.__module__
    assert twin_module.startswith("_swashplate_call_") and "test_jit_scaled_sum_" in twin_module
    assert (types.float64, types.float64) in [tuple(s) for s in scaled_sum.signatures]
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


def test_compile_both_keys_serves_the_next_process_whichever_key_it_asks_with(tmp_path):
    """numba caches a compilation under the key it was asked with: the full signature (the integrators' function
    pointers, ``get_compile_result``) or the argument types (``compile(args)``, a call from Python). A kernel
    compiled under one only is compiled again by the next process asking with the other; ``compile_both_keys``
    saves both, so whichever key the next process asks with is loaded."""
    sig = "types.float64(types.float64, types.float64[::1])"
    first = ("from numba import types; import tests.test_jit as m; from swashplate.solve._codegen import "
             f"compile_both_keys; compile_both_keys(m.call_scaled_out, {sig})")
    ask = ("from numba import types; import tests.test_jit as m; m.call_scaled_out.{how}; "
           "s = m.call_scaled_out.stats; print(sum(s.cache_hits.values()), sum(s.cache_misses.values()))")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    root = Path(__file__).resolve().parents[1]
    subprocess.run([sys.executable, "-c", first], cwd=root, env=env, capture_output=True, text=True, check=True)
    for how in (f"get_compile_result({sig})", f"compile({sig}.args)"):  # each in a process of its own
        out = subprocess.run([sys.executable, "-c", ask.format(how=how)], cwd=root, env=env, capture_output=True,
                             text=True, check=True)
        assert out.stdout.split() == ["1", "0"], how  # loaded from the disk cache, not compiled


def test_python_calls_of_two_functions_whose_names_share_a_start_keep_both_modules(tmp_path, monkeypatch):
    """Each Python call's module replaces its own stale fingerprints only: ``scaled_sum``'s must not delete
    ``scaled_sum_twice``'s (a process calling both would then write and compile them again and again)."""
    from swashplate.solve._codegen import python_call

    monkeypatch.setenv("SWASHPLATE_CACHE_DIR", str(tmp_path))
    assert python_call(scaled_sum_twice)(1.0, 0.5) == 5.0
    assert python_call(scaled_sum)(1.0, 0.5) == 2.5
    names = sorted(p.name for p in (tmp_path / "calls").glob("*.py"))
    assert len(names) == 2 and any("_scaled_sum_twice_" in n for n in names), names


def test_the_coupled_model_builds_and_runs_with_numbas_jit_disabled():
    """``NUMBA_DISABLE_JIT=1`` (the pure-Python baseline of the benchmarks): the decorators give the functions
    themselves, and the coupled model's start (the Python body of the swash source) works on them."""
    code = ("from swashplate.params import default_parameters; from swashplate.experiments.step import run_step, "
            "PumpLoad; r = run_step(default_parameters(), target_deg=18.0, duration_s=2e-5, "
            "pump=PumpLoad(pre_roll_s=0.0)); print(r.result.stats.steps > 0)")
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0 and out.stdout.split()[-1] == "True", out.stderr[-2000:]


def test_a_python_call_works_where_the_cache_directory_cannot_be_written(tmp_path, monkeypatch):
    """No module for the Python call can be written (a read-only cache): the function is compiled again with the
    wrappers instead, and the call still works."""
    from swashplate.solve._codegen import python_call

    blocked = tmp_path / "file"
    blocked.write_text("not a directory")
    monkeypatch.setenv("SWASHPLATE_CACHE_DIR", str(blocked))
    assert python_call(scaled_sum) is None
    monkeypatch.delitem(scaled_sum.__dict__, "_python_twin", raising=False)  # as on a first call
    assert scaled_sum(1.0, 0.5) == 2.5
    assert scaled_sum.python_callable.py_func is scaled_sum.py_func  # the full twin
