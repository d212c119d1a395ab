"""The one compiled integrator entry point shared by every kernel in the composed form (solve/_shared.py)."""

import math

import numpy as np
from numba import njit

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
    assert E.runner(decay, None, a1)[1] == E.runner(forced, None, a2)[1] == "shared"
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
    assert E.runner(relax, None, (u, p, po))[1] == "generated"
