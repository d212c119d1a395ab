"""The one compiled integrator entry point shared by every kernel in the composed form (solve/_shared.py)."""

import math
import sys

import numpy as np
from numba import njit

from swashplate.compile import NO_BACKGROUND_ENV
from swashplate.solve import _driver as D
from swashplate.solve import _engine as E
from swashplate.solve import _shared
from swashplate.solve import rosenbrock as R
from swashplate.solve import rosw as W


@njit(cache=True)
def decay(t, y, u, p, po):
    return -p[0] * y


@njit(cache=True)
def relax(t, y, u, p, po):  # the read-only test's own kernel, so its generated module names no kernel above
    return p[0] * (u[0] - y)


@njit(cache=True)
def forced(t, y, u, p, po):
    return np.array([y[1], -p[0] * y[0] + u[0]])


def _args(u, p):
    return np.array(u, dtype=float), np.array(p, dtype=float), np.zeros(1, dtype=np.int64)


def test_composed_form_is_recognised_and_anything_else_is_not():
    u, p, po = _args([0.0], [1.0, 2.0])
    assert _shared.accepts((u, p, po))
    assert not _shared.accepts((np.broadcast_to(u, (1,)), p, po))  # read-only: numba types it apart
    assert not _shared.accepts((u, p, po.astype(np.int32)))
    assert not _shared.accepts((u, p))
    assert not _shared.accepts((u, np.ones((2, 2))[:, 0], po))  # not contiguous
    assert not _shared.accepts((1.0,))


def test_two_kernels_and_both_methods_run_on_one_compiled_entry_point():
    a1, a2 = _args([0.0], [3.0]), _args([2.0], [4.0])
    assert D.runner(decay, None, a1)[1] == D.runner(forced, None, a2)[1] == "shared"
    _, sol, *_ = R.solve(decay, 0.0, 1.0, np.ones(2), 1e-10, 1e-12, args=a1)
    assert abs(sol(1.0)[0] - math.exp(-3.0)) < 1e-8
    # x'' + 4 x = 2 from rest: x = (1 - cos 2t) / 2
    _, sol, *_ = W.solve(forced, 0.0, 2.0, np.zeros(2), 1e-9, 1e-12, args=a2)
    assert abs(sol(2.0)[0] - (1 - math.cos(4.0)) / 2) < 1e-6
    # neither kernel got an integrator copy of its own (a generated per-kernel entry module, named after it)
    import re
    import sys

    tags = [re.sub(r"\W", "_", f"{k.py_func.__module__}_{k.py_func.__qualname__}") for k in (decay, forced)]
    assert not [m for m in sys.modules if m.startswith("_swashplate_rosenbrock_") and any(t in m for t in tags)]


def test_read_only_arguments_take_a_per_kernel_entry_point():
    u, p, po = _args([0.0], [3.0])
    p.flags.writeable = False
    # (integrating on that path is covered by test_solver_rosenbrock's fallback test; it compiles a full copy)
    assert D.runner(relax, None, (u, p, po))[1] == "generated"


def test_dense_output_bisection_matches_the_searchsorted_formula():
    rng = np.random.default_rng(3)
    m, n = 7, 3
    ts = np.cumsum(rng.uniform(0.1, 1.0, m + 1))
    ys, q1s, q2s = rng.normal(size=(m + 1, n)), rng.normal(size=(m, n)), rng.normal(size=(m, n))
    tq = np.concatenate([[ts[0] - 1.0, ts[-1] + 1.0], ts, rng.uniform(ts[0], ts[-1], 40)])
    got = D.dense_eval(ts, ys, q1s, q2s, m, tq)
    i = np.clip(np.searchsorted(ts, tq, side="right") - 1, 0, m - 1)
    s = np.clip((tq - ts[i]) / (ts[i + 1] - ts[i]), 0.0, 1.0)[:, None]
    want = ys[i] * (1 - s) + s * (ys[i + 1] + (1 - s) * (q1s[i] + s * q2s[i]))
    np.testing.assert_allclose(got, want.T, rtol=0, atol=1e-14)
    # the step ends are met exactly, and a run of no step gives its one state everywhere
    np.testing.assert_array_equal(D.dense_eval(ts, ys, q1s, q2s, m, ts)[:, -1], ys[-1])
    np.testing.assert_array_equal(D.dense_eval(ts, ys, q1s, q2s, 0, tq), np.repeat(ys[0][:, None], tq.size, 1))


def test_lock_held_sees_another_process_holding_the_compile_lock(tmp_path):
    import subprocess
    import sys

    from swashplate.compile import lock_held

    lock = tmp_path / "entry.lock"
    code = ("import fcntl, sys, time; f = open(sys.argv[1], 'a'); fcntl.flock(f, fcntl.LOCK_EX); "
            "print('held', flush=True); sys.stdin.readline()")
    p = subprocess.Popen([sys.executable, "-c", code, str(lock)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                         text=True)
    try:
        assert p.stdout.readline().strip() == "held"
        assert lock_held(lock)
    finally:
        p.communicate("\n", timeout=30)
    assert not lock_held(lock)  # released when the holder ends; the try does not keep it either
    assert not lock_held(lock)


class _FakeProcess:
    def __init__(self, args, **kw):
        self.args, self.env, self.done = args, kw["env"], None

    def poll(self):
        return self.done


def test_background_compile_starts_one_child_only_when_the_entry_point_is_missing(monkeypatch):
    started = []

    def popen(args, **kw):
        started.append(_FakeProcess(args, **kw))
        return started[-1]

    from swashplate.compile import background

    monkeypatch.setattr(background.subprocess, "Popen", popen)
    monkeypatch.setattr(_shared, "_BACKGROUND", {})
    monkeypatch.setattr(_shared, "_ENTRY", {})
    monkeypatch.delenv(NO_BACKGROUND_ENV, raising=False)
    monkeypatch.setattr(_shared, "is_cached", lambda: True)
    assert not _shared.compile_in_background() and not started  # cached: nothing to do
    monkeypatch.setattr(_shared, "is_cached", lambda: False)
    monkeypatch.setattr(_shared, "compiling_elsewhere", lambda: True)
    assert not _shared.compile_in_background() and not started  # another process holds the lock: it compiles
    monkeypatch.setattr(_shared, "compiling_elsewhere", lambda: False)
    monkeypatch.setenv(NO_BACKGROUND_ENV, "1")
    assert not _shared.compile_in_background() and not started  # the child itself, or the user said no
    monkeypatch.delenv(NO_BACKGROUND_ENV)
    assert _shared.compile_in_background()
    assert not _shared.compile_in_background()  # one child per process
    (child,) = started
    assert child.env[NO_BACKGROUND_ENV] == "1" and "entry()" in child.args[-1]
    assert _shared.background_started() >= 0.0
    child.done = 0
    assert _shared.background_started() is None  # over: the command waits on the lock no more


def test_cli_starts_the_background_compile_for_commands_that_integrate(monkeypatch):
    from swashplate import cli

    calls = []
    monkeypatch.setattr(_shared, "compile_in_background", lambda: calls.append(1) or True)
    for args, want in ((["step", "--out", "o"], 1), (["--help"], 0), (["step", "--help"], 0),
                       (["params", "--dump", "p.toml"], 0), (["identify", "--data", "d.csv"], 0),
                       (["reproduce", "--out", "o"], 1)):
        calls.clear()
        cli._compile_integrator_in_background(args)
        assert len(calls) == want, args
    # a first run (a child started) imports the modules it needs last while it waits for the children; others do not
    from swashplate.compile import background as _codegen

    monkeypatch.setattr(_codegen, "WHILE_WAITING", [])
    cli._compile_integrator_in_background(["step", "--out", "o"])
    assert _codegen.WHILE_WAITING == [cli._import_late_modules]
    cli._import_late_modules()
    assert all(name in sys.modules for name in cli.LATE_MODULES)
    _codegen.WHILE_WAITING.clear()
    monkeypatch.setattr(_shared, "compile_in_background", lambda: False)
    cli._compile_integrator_in_background(["step", "--out", "o"])
    assert _codegen.WHILE_WAITING == []


@njit(cache=False)
def lonely(t, y, u, p, po):  # compiled by the test below only
    return -y


def test_model_kernels_compile_first_while_another_process_compiles_the_integrator(monkeypatch):
    from types import SimpleNamespace

    from swashplate.solve import backends

    system = SimpleNamespace(kernel=lonely)
    monkeypatch.setattr(_shared, "is_cached", lambda: True)
    backends._precompile_while_waiting(system, None)
    assert not lonely.signatures  # nothing compiles ahead when the integrator is there to load
    monkeypatch.setattr(_shared, "is_cached", lambda: False)
    monkeypatch.setattr(_shared, "compiling_elsewhere", lambda: True)
    backends._precompile_while_waiting(system, None)
    assert lonely.signatures == [_shared.RHS_SIGNATURE.args]


def test_numba_cached_reads_the_index_files_of_every_name_in_one_listing(tmp_path, monkeypatch):
    """``numba_cached(path, *fns)``: every name needs its ``<module>.<fn>-<line>.pyXY.nbi`` beside the module (or
    under ``$NUMBA_CACHE_DIR``) with the module's dependency stamp and a compilation in it; a data file (``.nbc``), a
    longer name, another module's index, a stale stamp or an empty index does not count."""
    import pickle

    import numba

    from swashplate.compile import dependency_stamp, numba_cached

    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    module = tmp_path / "mod.py"
    module.write_text("")
    stamp = dependency_stamp(module)

    def index(path, stamp=stamp, overloads=None):
        with open(path, "wb") as f:
            pickle.dump(numba.__version__, f, protocol=-1)
            f.write(pickle.dumps((stamp, {"key": "mod.rhs-12.py311.1.nbc"} if overloads is None else overloads),
                                 protocol=-1))

    cache = tmp_path / "__pycache__"
    cache.mkdir()
    for name in ("mod.rhs-12.py311.nbi", "mod.jacobian_fd-60.py311.nbi", "other.sample-3.py311.nbi"):
        index(cache / name)
    for name in ("mod.rhs-12.py311.1.nbc", "mod.sample-40.py311.1.nbc"):
        (cache / name).write_text("")
    assert numba_cached(module, "rhs")
    assert not numba_cached(module, "sample") and not numba_cached(module, "jacobian")
    assert not numba_cached(module, "rhs", "sample")
    index(cache / "mod.sample-40.py311.nbi")
    assert numba_cached(module, "rhs", "sample")
    elsewhere = tmp_path / "numba" / "deep"
    elsewhere.mkdir(parents=True)
    index(elsewhere / "mod.evaluate-80.py311.nbi")
    assert not numba_cached(module, "evaluate")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    assert numba_cached(module, "rhs", "sample", "evaluate")
    index(cache / "mod.sample-40.py311.nbi", stamp="an edit ago")  # stale: numba would compile it again
    assert not numba_cached(module, "sample")
    index(cache / "mod.sample-40.py311.nbi", overloads={})  # no compilation in it
    assert not numba_cached(module, "sample")


# ---- the in-place forms (evaluate, jacobian_into) of a composed system -----------------------------------------
# A stiff linear pair y' = A y + b. Its in-place kernels keep (t, y) in the signal scratch w, so the Jacobian kernel
# can check the engine's claim that w holds the outputs at (t, y) already; they count into u (the caller's array).
_A = np.array([[-1.0, 2.0], [0.0, -300.0]])


@njit(cache=True)
def lin_rhs(t, y, u, p, po):
    return np.array([p[0] * y[0] + p[1] * y[1] + 1.0, p[2] * y[0] + p[3] * y[1]])


@njit(cache=True)
def lin_jac(t, y, u, p, po):
    return np.array([[p[0], p[1]], [p[2], p[3]]])


@njit(cache=True)
def lin_evaluate(t, y, u, p, po, w, dy):
    w[0] = t
    w[1] = y[0]
    w[2] = y[1]
    dy[0] = p[0] * y[0] + p[1] * y[1] + 1.0
    dy[1] = p[2] * y[0] + p[3] * y[1]
    u[0] += 1.0


@njit(cache=True)
def lin_jac_into(t, y, u, p, po, w, have_w, J):
    if have_w:
        u[1] += 1.0
        if w[0] != t or w[1] != y[0] or w[2] != y[1]:
            u[3] += 1.0  # the engine said w was at (t, y) and it was not
    else:
        u[2] += 1.0
    J[0, 0], J[0, 1], J[1, 0], J[1, 1] = p[0], p[1], p[2], p[3]


def test_in_place_forms_give_the_same_steps_and_reuse_the_outputs_of_the_accepted_point():
    p = _A.ravel().copy()
    plain = _args([0.0, 0.0, 0.0, 0.0], p)
    inplace = _args([0.0, 0.0, 0.0, 0.0], p)
    assert D.runner(lin_rhs, lin_jac, plain)[1] == "shared"
    y0 = np.array([1.0, 1.0])
    for progress in (None, lambda t: None):  # a paused run resumes with w unknown: an outputs pass there
        inplace[0][:] = 0.0
        ts_a, sol_a, nfev_a, njev_a, *_ = D.solve("Rodas4", R.TABLEAU, lin_rhs, 0.0, 2.0, y0, 1e-8, 1e-10,
                                                  args=plain, jac_kernel=lin_jac, progress=progress, pauses=5)
        ts_b, sol_b, nfev_b, njev_b, *_ = D.solve("Rodas4", R.TABLEAU, lin_rhs, 0.0, 2.0, y0, 1e-8, 1e-10,
                                                  args=inplace, jac_kernel=lin_jac, autonomous=False,
                                                  inplace=(lin_evaluate, lin_jac_into, 3), progress=progress,
                                                  pauses=5)
        np.testing.assert_array_equal(ts_a, ts_b)  # the same steps, to the last bit
        np.testing.assert_array_equal(sol_a(ts_a), sol_b(ts_b))
        assert (nfev_a, njev_a) == (nfev_b, njev_b)
        calls, reused, fresh, wrong = inplace[0]
        assert calls == nfev_b  # every right-hand side went through evaluate
        assert wrong == 0
        assert reused + fresh == njev_b
        # Rodas4 takes a Jacobian after every accepted step, each at the point of the right-hand side call that
        # accepted it; only the first one (after the initial-step estimate) and those after a pause compute w
        assert fresh == (1 if progress is None else 5)
    # y(2) against the matrix exponential
    from scipy.linalg import expm
    b = np.array([1.0, 0.0])
    want = expm(_A * 2.0) @ (y0 + np.linalg.solve(_A, b)) - np.linalg.solve(_A, b)
    np.testing.assert_allclose(sol_b(2.0), want, rtol=1e-6, atol=1e-9)


def test_kernels_reach_the_entry_point_by_an_address_looked_up_once_and_give_the_same_run():
    """The shared entry points' kernels are _Address objects, one per kernel and signature: the address is looked up
    at the first call (the kernel compiled then, as numba does for a dispatcher) and kept; a run with them gives the
    same steps, to the last bit, as with the dispatchers themselves."""
    a1 = _args([0.0], [3.0])
    fns = _shared.by_address(decay, _shared.no_jac, False)
    assert fns == _shared.by_address(decay, _shared.no_jac, False)
    assert [type(f).__name__ for f in fns] == ["_Address", "_Address"]
    assert _shared.by_address(lin_evaluate, lin_jac_into, True)[0].signature() == _shared.EVALUATE_SIGNATURE
    run, kind = D.runner(decay, None, a1)
    assert kind == "shared"
    D.solve("Rodas4", R.TABLEAU, decay, 0.0, 1.0, np.ones(2), 1e-10, 1e-12, args=a1)
    addr = fns[0]._address
    assert isinstance(addr, int) and addr > 0
    D.solve("Rodas4", R.TABLEAU, decay, 0.0, 1.0, np.ones(2), 1e-10, 1e-12, args=a1)
    assert fns[0]._address == addr
    # the same run with the dispatchers passed as they are
    entry = _shared.entry(False)
    outs = []
    for head in (fns, (decay, _shared.no_jac)):
        n = 2
        ist = np.zeros(E.N_IST, dtype=np.int64)
        ist[E.I_STATUS] = E.STATUS_RUNNING
        fst = np.zeros(E.N_FST)
        bufs = (np.ones(n), np.empty(n), np.empty((n, n)), np.empty(n), np.empty((n, n)), np.empty(n, np.int64),
                np.empty(0), np.zeros(8), np.zeros((8, n)), np.empty((8, n)), np.empty((8, n)))
        bufs[8][0] = 1.0
        ts, ys, *_ = entry(*head, False, a1, R.TABLEAU, 1.0, 1e-10, np.full(n, 1e-12), math.inf, 10**6, 1, False,
                           math.inf, ist, fst, *bufs)
        outs.append((ts[: ist[E.I_M] + 1].copy(), ys[: ist[E.I_M] + 1].copy()))
    np.testing.assert_array_equal(outs[0][0], outs[1][0])
    np.testing.assert_array_equal(outs[0][1], outs[1][1])
    assert abs(outs[0][1][-1, 0] - math.exp(-3.0)) < 1e-8


def test_the_two_entry_points_are_two_modules_and_neither_removes_the_other():
    """The in-place entry point (every composed model) and the one for kernels that return arrays live in two files
    of the cache directory; loading one leaves the other (each removes only its own older versions)."""
    _shared.entry(True)
    _shared.entry(False)
    a, b = _shared._path(True), _shared._path(False)
    assert a != b and a.is_file() and b.is_file()
    assert _shared.is_cached(True) and _shared.is_cached(False)


def _hold_lock(path, seconds):
    """A child process holding compile_lock(path) for ``seconds`` (returns once it holds it)."""
    import subprocess
    import sys
    import time

    from swashplate.compile import lock_held

    code = ("import sys, time; from pathlib import Path; from swashplate.compile import compile_lock\n"
            f"with compile_lock(Path({str(path)!r})):\n    print('held', flush=True); time.sleep({seconds})")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "held"
    t0 = time.monotonic()
    while not lock_held(path) and time.monotonic() - t0 < 5:
        time.sleep(0.01)
    return proc


def test_a_waiting_process_does_its_pending_work_first(tmp_path, monkeypatch):
    """load_generated, when another process holds the module's compile lock, runs the WHILE_WAITING callables (once
    each; a failing one skipped) before it waits; without a holder it runs none."""
    from swashplate.compile import background as _codegen
    from swashplate.compile import cache as _cache

    done = []
    monkeypatch.setattr(_codegen, "WHILE_WAITING", [lambda: done.append("a"), lambda: 1 / 0, lambda: done.append("b")])
    path = tmp_path / "_free_module.py"
    _cache.load_generated(path, "X = 1\n", lock=True, before_waiting=_codegen.run_while_waiting)
    assert done == [] and len(_codegen.WHILE_WAITING) == 3
    path = tmp_path / "_held_module.py"
    proc = _hold_lock(path.with_suffix(".lock"), 1.0)
    assert _cache.load_generated(path, "X = 2\n", lock=True, before_waiting=_codegen.run_while_waiting).X == 2
    proc.wait()
    assert done == ["a", "b"] and _codegen.WHILE_WAITING == []


def test_the_shape_jacobian_is_awaited_from_the_child_after_the_right_hand_side(tmp_path, monkeypatch):
    """await_shape_jacobian: with a child holding the module's Jacobian lock, this process compiles evaluate first
    (the child waits for its outputs), runs its pending work, then waits for the lock; a Jacobian compiled already,
    or no child and no holder, costs nothing. The child gives up (lock released, nothing compiled) when its parent
    is gone."""
    import sys
    import time
    import types as pytypes

    from swashplate.compile import background as _codegen
    from swashplate.compile import cache as _cache
    from swashplate.systems import specialise

    path = tmp_path / "_shape_module.py"
    path.write_text("")
    module = pytypes.ModuleType("_shape_module")
    module.__file__ = str(path)
    monkeypatch.setitem(sys.modules, "_shape_module", module)
    compiled = []

    class Fake:
        overloads: dict = {}
        py_func = pytypes.SimpleNamespace(__module__="_shape_module")

        def __init__(self, name):
            self.name = name

        def compile(self, sig):
            compiled.append((self.name, time.monotonic()))

    evaluate, jac = Fake("evaluate"), Fake("jacobian_into")
    monkeypatch.setattr(specialise, "_compile_while_the_child_works", lambda m: compiled.append(("sample", 0.0)))
    specialise.await_shape_jacobian(evaluate, jac)  # no child of ours, no holder
    assert compiled == []
    pending = []
    monkeypatch.setattr(_codegen, "WHILE_WAITING", [lambda: pending.append(1)])
    proc = _hold_lock(specialise.jacobian_lock(path), 1.0)
    t0 = time.monotonic()
    specialise.await_shape_jacobian(evaluate, jac)
    proc.wait()
    assert [c[0] for c in compiled] == ["evaluate", "sample"] and pending == [1]
    assert time.monotonic() - t0 > 0.5  # it waited for the holder
    Fake.overloads = {_shared.JAC_INTO_SIGNATURE.args: object()}
    compiled.clear()
    specialise.await_shape_jacobian(evaluate, jac)
    assert compiled == [] and jac in specialise._JACOBIAN_READY
    # the child, its parent gone: the lock taken and released, the chain rule compiled (it needs no outputs) but
    # not jacobian_into (it waits for the parent's outputs)
    path.write_text("calls = []\n\n\nclass _Kernel:\n    def compile(self, sig):\n        calls.append(sig)\n\n\n"
                    "chain_rule = _Kernel()\njacobian_into = _Kernel()\n")
    dead = proc.pid  # exited above
    t0 = time.monotonic()
    specialise.compile_shape_jacobian(str(path), [], dead)
    assert time.monotonic() - t0 < 5 and not _cache.lock_held(specialise.jacobian_lock(path))
    assert len(sys.modules["_shape_module"].calls) == 1  # chain_rule's, at the types jacobian_into calls it with


def test_the_compile_notice_names_the_entry_point_the_run_needs(monkeypatch, capsys):
    """A run that needs the entry point for kernels that return arrays says it compiles it even when the in-place one
    is cached and the background child (which compiles the in-place one) is running; an in-place run then says
    nothing."""
    from swashplate.solve import backends

    monkeypatch.setattr(backends, "_ANNOUNCED", set())
    monkeypatch.setattr(_shared, "is_cached", lambda inplace=True: inplace)
    monkeypatch.setattr(_shared, "background_started", lambda: 5.0)
    monkeypatch.setattr(_shared, "compiling_elsewhere", lambda inplace=True: False)
    backends._announce("Rodas4", None, None, "shared", True)
    assert capsys.readouterr().err == ""
    backends._announce("Rodas4", None, None, "shared", False)
    err = capsys.readouterr().err
    assert "compiling the compiled integrator" in err and "background" not in err
    backends._announce("Rodas4", None, None, "shared", False)  # once per process
    assert capsys.readouterr().err == ""
