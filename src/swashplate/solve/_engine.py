"""The one compiled stepping loop of the Rosenbrock integrators (Rodas4 and ROS34PW2), in numba.

A Rosenbrock method of ``s`` stages in the transformed variables of Hairer & Wanner, *Solving ODEs II*, 2nd ed.
1996, §IV.7 eq. (7.23) (``u = Γ k``)::

    (I/(hγ) - J) u_i = f(t + c_i h, y + Σ_{j<i} a_ij u_j) + d_i h f_t + Σ_{j<i} (C_ij / h) u_j     i = 1..s
    y_new = y + Σ m_j u_j,     error = Σ e_j u_j

is given by its tableau ``(a, C, m, e, c, d, H, γ)`` (:mod:`.rosenbrock`, :mod:`.rosw`). Stage 1 reuses
``f(t, y)`` of the previous step (the right-hand side at the accepted point). ``J = ∂f/∂y`` comes from the
system's compiled ``jac_kernel``, else by compiled forward differences with increments
``δ_j = √ε max(|y_j|, atol_j / rtol)``, and ``f_t`` by a forward difference in ``t`` (zero without one for an
autonomous system: every model whose inputs are held constant between its breakpoints). ``J`` is computed at the
start, after ``jac_max_age`` accepted steps (1: every step, as a classical Rosenbrock method needs; more: a
W-method, which keeps its order with a held ``J``), after an error-test failure when it is older than the current
step and after a non-finite stage. ``I/(hγ) - J`` is factored (:mod:`._linalg`) only when ``J`` or ``h`` changes;
a proposed step increase below ``hold`` keeps ``h`` and the factors.

Step-size control: Hairer's weighted RMS norm ``‖e‖ = sqrt(mean((e_i / (atol_i + rtol max(|y_i|, |y_new,i|)))²))``,
the Gustafsson predictive controller of ``rodas.f`` (exponent ``1/(q+1)`` for the embedded order ``q``, safety
0.9, step ratio in [0.2, 6], no increase right after a rejection), ``max_step``; a non-finite stage rejects the step
with ``h / 4``. First step: Hairer, Nørsett & Wanner I, §II.4.

Dense output, for both methods in one form: ``y(t + s h) = (1 - s) y + s (y_new + (1 - s) (q_1 + s q_2))``. With
two rows ``H`` (Rodas4's continuous extension, eq. 7.25) ``q_r = Σ_j H_rj u_j``; with none, the cubic Hermite
interpolant through ``(y, f)`` at both ends: ``q_1 = h f - Δ``, ``q_2 = 2Δ - h (f + f_new)``, ``Δ = y_new - y``.

The run can pause after any accepted step (``t_pause``) and resume with exactly the same state (integer state
``ist``, float state ``fst``), so a progress display does not change a single step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import types
from numba.extending import overload

from ..compile import compiled_only, njit
from ._linalg import all_finite, grow, grow_rows, lu_factor, lu_pattern, lu_solve

__all__ = ["advance", "advance_inline", "no_jac", "STATUS_MESSAGES", "STATUS_RUNNING", "Tableau"]

SAFE = 0.9
FAC_MIN = 0.2  # smallest h_new / h
FAC_MAX = 6.0  # largest h_new / h
FAC_NONFINITE = 0.25  # h_new / h after a non-finite stage
EPS = float(np.finfo(np.float64).eps)  # a constant: numba would compile np.finfo's code
SQRT_EPS = math.sqrt(EPS)

STATUS_RUNNING = -1
STATUS_OK = 0
STATUS_MAX_STEPS = 1
STATUS_STEP_UNDERFLOW = 2
STATUS_NONFINITE = 3
STATUS_SINGULAR = 4
STATUS_MESSAGES = {
    STATUS_OK: "the solver successfully reached the end of the integration interval",
    STATUS_MAX_STEPS: "reached the step-count cap max_steps = {max_steps} before the end of the interval; "
    "raise backend_options max_steps or loosen rtol",
    STATUS_STEP_UNDERFLOW: "step size fell below the floating-point resolution of t (error test failing); "
    "the problem may be discontinuous or singular there",
    STATUS_NONFINITE: "the right-hand side is not finite (NaN or inf) at every step size tried",
    STATUS_SINGULAR: "the iteration matrix I/(h gamma) - J is singular",
}

# integer state (ist) and float state (fst) slots, in the order _store writes them
I_M, I_NFEV, I_NJEV, I_NREJ, I_STATUS, I_FIRST, I_REJECT, I_JAC_AGE, I_NONFIN, I_NEED_JAC, I_NLU, I_STARTED = range(12)
F_T, F_H, F_HACC, F_ERRACC, F_TFAIL, F_HLU = range(6)
N_IST, N_FST = 12, 6


def Tableau(a, C, m, e, c, d, H, gamma: float, err_exp: float, hold: float) -> tuple:
    """The run-time tableau tuple ``(a, C, m, e, c, d, H, (γ, err_exp, hold))`` of :func:`advance`."""
    arr = [np.ascontiguousarray(x, dtype=float) for x in (a, C, m, e, c, d, H)]
    return (*arr, np.array([gamma, err_exp, hold], dtype=float))


@njit(cache=True)
def no_jac(t, y, *args):  # pragma: no cover - placeholder, never called
    """Stand-in for a missing ``jac_kernel`` (the integrator then uses finite differences)."""
    return np.empty((0, 0))


@compiled_only
def _store(a, vals):
    for k in range(len(vals)):
        a[k] = vals[k]


# Element loops instead of slice assignment (``a[:] = b``): the same copies, but numba's slice assignment compiles
# a shape-mismatch error path with string formatting for every array type, a large part of the entry point's
# compilation. Plain functions, not inlined at numba IR level: LLVM inlines them all the same, and the entry point
# compiles faster than with an IR copy per call site.
@njit
def _copy(dst, src):
    if src.shape[0] != dst.shape[0]:
        raise ValueError("the kernel returned an array of the wrong length")
    for i in range(dst.shape[0]):
        dst[i] = src[i]


@njit
def _copy_row(dst, r, src):
    if src.shape[0] != dst.shape[1]:
        raise ValueError("the kernel returned an array of the wrong length")
    for i in range(dst.shape[1]):
        dst[r, i] = src[i]


@njit
def _copy2(dst, src):
    if src.shape[0] != dst.shape[0] or src.shape[1] != dst.shape[1]:
        raise ValueError("the jacobian kernel returned an array of the wrong shape")
    for i in range(dst.shape[0]):
        for j in range(dst.shape[1]):
            dst[i, j] = src[i, j]


def _call(kernel, ekernel, inplace, t, y, args, w, dst):
    """``dst = f(t, y)``: ``kernel(t, y, *args)`` returning a new array, or, with ``inplace``, the composed form's
    in-place kernel ``ekernel(t, y, u, p, po, w, dst)`` (``w`` its signal scratch, which then holds every output
    and input at ``(t, y)``). The shared in-place entry point passes ``kernel = None``, the others ``ekernel = None``:
    numba then types the one form alone (:func:`_call_typed`); this body is the JIT-disabled path."""
    if ekernel is not None and inplace:
        ekernel(t, y, *args, w, dst)
    else:
        _copy(dst, kernel(t, y, *args))


@overload(_call, inline="always")
def _call_typed(kernel, ekernel, inplace, t, y, args, w, dst):
    # every entry point passes one form and None for the other (the in-place shared one: kernel = None)
    if isinstance(kernel, types.NoneType):
        def impl(kernel, ekernel, inplace, t, y, args, w, dst):
            ekernel(t, y, args[0], args[1], args[2], w, dst)
    else:
        def impl(kernel, ekernel, inplace, t, y, args, w, dst):
            _copy(dst, kernel(t, y, *args))
    return impl


def _jac_call(jac, ejac, inplace, t, y, args, w, have_w, J):
    """``J = ∂f/∂y (t, y)``: ``jac(t, y, *args)``, or with ``inplace`` the composed form's
    ``ejac(t, y, u, p, po, w, have_w, J)``, which skips the outputs pass when ``have_w`` (``w`` holds the outputs at
    ``(t, y)`` already: the engine's last right-hand side call was there)."""
    if ejac is not None and inplace:
        ejac(t, y, *args, w, have_w, J)
    else:
        _copy2(J, jac(t, y, *args))


@overload(_jac_call, inline="always")
def _jac_call_typed(jac, ejac, inplace, t, y, args, w, have_w, J):
    if isinstance(jac, types.NoneType):  # as _call_typed
        def impl(jac, ejac, inplace, t, y, args, w, have_w, J):
            ejac(t, y, args[0], args[1], args[2], w, have_w, J)
    else:
        def impl(jac, ejac, inplace, t, y, args, w, have_w, J):
            _copy2(J, jac(t, y, *args))
    return impl


@njit(inline="always")
def _first_step(kernel, ekernel, inplace, args, w, t, y, f0, rtol, atol, span, max_step, err_exp, yy, f1):
    """Initial step (Hairer, Nørsett & Wanner I, §II.4): ``h = min(100 h_a, h_b)``; 1 right-hand side call."""
    n = y.shape[0]
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol[i] + rtol * abs(y[i])
        d0 += (y[i] / sc) ** 2
        d1 += (f0[i] / sc) ** 2
    d0 = math.sqrt(d0 / n)
    d1 = math.sqrt(d1 / n)
    ha = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    ha = min(ha, span, max_step)
    for i in range(n):
        yy[i] = y[i] + ha * f0[i]
    _call(kernel, ekernel, inplace, t + ha, yy, args, w, f1)
    d2 = 0.0
    for i in range(n):
        sc = atol[i] + rtol * abs(y[i])
        d2 += ((f1[i] - f0[i]) / sc) ** 2
    d2 = math.sqrt(d2 / n) / ha
    if not math.isfinite(d2):
        return 1e-6 * ha
    dm = max(d1, d2)
    hb = max(1e-6, ha * 1e-3) if dm <= 1e-15 else (0.01 / dm) ** err_exp
    return min(100.0 * ha, hb)


@njit(inline="always")
def _jacobian(kernel, jac, use_jac, ekernel, ejac, inplace, args, w, have_w, t, t1, y, f0, rtol, atol, J, ft, yy, fj):
    """``J`` at ``(t, y)``, from ``jac`` or by forward differences (``fj`` their scratch); returns the right-hand
    side calls."""
    n = y.shape[0]
    sq = SQRT_EPS
    calls = 0
    if use_jac:
        _jac_call(jac, ejac, inplace, t, y, args, w, have_w, J)
    else:
        for j in range(n):
            yj = y[j]
            dj = sq * max(abs(yj), atol[j] / rtol)
            _copy(yy, y)
            yy[j] = yj + dj
            dj = yy[j] - yj
            _call(kernel, ekernel, inplace, t, yy, args, w, fj)
            for i in range(n):
                J[i, j] = (fj[i] - f0[i]) / dj
        calls += n
    return calls


@njit(inline="always")
def _time_derivative(kernel, ekernel, inplace, autonomous, args, w, t, t1, y, f0, ft, fj):
    """``f_t`` at ``(t, y)`` by a forward difference in ``t``, or zero for an ``autonomous`` system; returns the
    right-hand side calls."""
    n = y.shape[0]
    if autonomous:
        for i in range(n):
            ft[i] = 0.0
        return 0
    tt = t + SQRT_EPS * max(abs(t), abs(t1))
    _call(kernel, ekernel, inplace, tt, y, args, w, fj)
    for i in range(n):
        ft[i] = (fj[i] - f0[i]) / (tt - t)
    return 1


def _advance(kernel, jac, use_jac, ekernel, ejac, inplace, args, tab, t1, rtol, atol, max_step, max_steps, jac_max_age,
             autonomous, t_pause, ist, fst, y, f0, J, ft, E, piv, w, ts, ys, q1s, q2s):
    """Advance from the state in ``ist``/``fst``/``y``/``f0``/``J``/``ft``/``E``/``piv`` towards ``t1``.

    Returns after the first accepted step at or beyond ``t_pause`` (status stays ``STATUS_RUNNING``), at ``t1``
    (``STATUS_OK``) or on failure. Step ``i`` runs from ``ts[i]`` to ``ts[i + 1]`` with states ``ys[i]``,
    ``ys[i + 1]`` and dense coefficients ``q1s[i]``, ``q2s[i]``; the buffers may be reallocated, so they are returned.

    ``inplace`` (composed models): the right-hand side is ``ekernel(t, y, u, p, po, w, dy)`` and the Jacobian
    ``ejac(t, y, u, p, po, w, have_w, J)``, with ``w`` the model's signal scratch; the Jacobian after an accepted
    step reuses the outputs in ``w`` of the right-hand side call at the new point (the same numbers, one outputs
    pass fewer). Else ``kernel(t, y, *args) -> dy`` and ``jac(t, y, *args) -> J``.
    """
    TA, TC, TM, TE, TCI, TD, TH, consts = tab
    gamma, err_exp, hold = consts[0], consts[1], consts[2]
    ns = TM.shape[0]
    n_h = TH.shape[0]
    n = y.shape[0]
    eps = EPS
    t = fst[F_T]
    U = np.empty((ns, n))
    yy = np.empty(n)
    ynew = np.empty(n)
    fnew = np.empty(n)
    lu_ptr = np.empty(2 * n + 1, dtype=np.int64)  # the factors' nonzero pattern (_linalg.lu_factor)
    lu_idx = np.empty(max(n * n, 1), dtype=np.int64)
    lu_w = np.empty(n)
    m = ist[I_M]
    nfev = ist[I_NFEV]
    have_w = False  # whether w holds the outputs at (t, y) (in place only; not kept across calls)
    if ist[I_STARTED] == 0:
        ist[I_STARTED] = 1
        _call(kernel, ekernel, inplace, t, y, args, w, f0)
        have_w = True
        nfev += 1
        if not all_finite(f0):
            ist[I_NFEV] = nfev
            ist[I_STATUS] = STATUS_NONFINITE
            fst[F_TFAIL] = t
            return ts, ys, q1s, q2s
        if not fst[F_H] > 0.0:
            fst[F_H] = _first_step(kernel, ekernel, inplace, args, w, t, y, f0, rtol, atol, t1 - t, max_step, err_exp,
                                   yy, fnew)
            have_w = False
            nfev += 1
        fst[F_H] = min(fst[F_H], max_step, t1 - t)
        ist[I_FIRST] = 1
        ist[I_NEED_JAC] = 1
        fst[F_HACC] = fst[F_H]
        fst[F_ERRACC] = 1.0
        fst[F_HLU] = -1.0
    h = fst[F_H]
    njev = ist[I_NJEV]
    nrej = ist[I_NREJ]
    nlu = ist[I_NLU]
    first = ist[I_FIRST] != 0
    reject = ist[I_REJECT] != 0
    jac_age = ist[I_JAC_AGE]
    n_nonfinite = ist[I_NONFIN]
    need_jac = ist[I_NEED_JAC] != 0
    hacc = fst[F_HACC]
    erracc = fst[F_ERRACC]
    h_lu = fst[F_HLU]
    if h_lu > 0.0:  # resuming with the factors of the last call in E: their pattern
        lu_pattern(E, piv, lu_ptr, lu_idx)
    status = STATUS_RUNNING
    t_fail = t

    while True:
        if t >= t1:
            status = STATUS_OK
            break
        if m >= max_steps:
            status = STATUS_MAX_STEPS
            t_fail = t
            break
        if h < 16.0 * eps * max(abs(t), abs(t1)):
            status = STATUS_NONFINITE if n_nonfinite > 0 else STATUS_STEP_UNDERFLOW
            t_fail = t
            break
        h = min(h, max_step)
        if t + 1.0001 * h >= t1:
            h = t1 - t
        if need_jac:
            nfev += _jacobian(kernel, jac, use_jac, ekernel, ejac, inplace, args, w, have_w, t, t1, y, f0, rtol, atol, J,
                              ft, yy, fnew)
            if not use_jac:
                have_w = False
            nfev += _time_derivative(kernel, ekernel, inplace, autonomous, args, w, t, t1, y, f0, ft, fnew)
            if not autonomous:
                have_w = False
            njev += 1
            need_jac = False
            jac_age = 0
            h_lu = -1.0
        if h != h_lu:
            fac = 1.0 / (h * gamma)
            for i in range(n):
                for j in range(n):
                    E[i, j] = -J[i, j]
                E[i, i] += fac
            nlu += 1
            if not lu_factor(E, piv, lu_ptr, lu_idx):
                h_lu = -1.0
                if jac_age > 0:
                    need_jac = True
                    continue
                status = STATUS_SINGULAR if all_finite(J.ravel()) else STATUS_NONFINITE
                t_fail = t
                break
            h_lu = h

        # ---- stages ----
        ih = 1.0 / h
        ok = True
        for st in range(ns):
            if st == 0:
                _copy_row(U, 0, f0)
            else:
                for i in range(n):
                    v = y[i]
                    for j in range(st):
                        v += TA[st, j] * U[j, i]
                    yy[i] = v
                _call(kernel, ekernel, inplace, t + TCI[st] * h, yy, args, w, U[st])
                have_w = False
                nfev += 1
            hd = TD[st] * h
            for i in range(n):
                v = U[st, i] + hd * ft[i]
                for j in range(st):
                    v += ih * TC[st, j] * U[j, i]
                U[st, i] = v
            lu_solve(E, piv, lu_ptr, lu_idx, U[st], lu_w)
            if not all_finite(U[st]):
                ok = False
                break

        err = 0.0
        if ok:
            for i in range(n):
                v = y[i]
                e = 0.0
                for j in range(ns):
                    v += TM[j] * U[j, i]
                    e += TE[j] * U[j, i]
                ynew[i] = v
                sc = atol[i] + rtol * max(abs(y[i]), abs(v))
                err += (e / sc) ** 2
            err = math.sqrt(err / n)
            ok = math.isfinite(err)
        tn = t + h
        if ok and err <= 1.0:
            _call(kernel, ekernel, inplace, tn, ynew, args, w, fnew)
            have_w = False
            nfev += 1
            ok = all_finite(fnew)
        if not ok:
            if jac_age > 0:
                need_jac = True
            n_nonfinite += 1
            nrej += 1
            h *= FAC_NONFINITE
            reject = True
            continue

        fac = min(1.0 / FAC_MIN, max(1.0 / FAC_MAX, err**err_exp / SAFE))
        hnew = h / fac
        if err <= 1.0:
            # ---- accept ----
            if not first:
                facgus = (hacc / h) * (err * err / erracc) ** err_exp / SAFE
                facgus = min(1.0 / FAC_MIN, max(1.0 / FAC_MAX, facgus))
                fac = max(fac, facgus)
                hnew = h / fac
            first = False
            hacc = h
            erracc = max(1e-2, err)
            m += 1
            ts = grow(ts, m + 1)
            ys = grow_rows(ys, m + 1)
            q1s = grow_rows(q1s, m)
            q2s = grow_rows(q2s, m)
            for i in range(n):
                if n_h > 0:
                    a = 0.0
                    b = 0.0
                    for j in range(ns):
                        a += TH[0, j] * U[j, i]
                        b += TH[1, j] * U[j, i]
                else:
                    d = ynew[i] - y[i]
                    a = h * f0[i] - d
                    b = 2.0 * d - h * (f0[i] + fnew[i])
                q1s[m - 1, i] = a
                q2s[m - 1, i] = b
            t = t1 if tn >= t1 or h == t1 - t else tn  # the last step lands on t1 exactly
            ts[m] = t
            _copy(y, ynew)
            _copy(f0, fnew)
            _copy_row(ys, m, y)
            have_w = t == tn  # w: the outputs at (tn, ynew), the new (t, y) but where the last step was cut to t1
            if reject:
                hnew = min(hnew, h)
            elif h < hnew < hold * h:
                hnew = h  # keep the factorisation
            reject = False
            n_nonfinite = 0
            jac_age += 1
            if jac_age >= jac_max_age:
                need_jac = True
            h = hnew
            if t >= t_pause and t < t1:
                break
        else:
            # ---- reject ----
            nrej += 1
            h = hnew * 0.1 if first else hnew
            reject = True
            if jac_age > 0:  # a held Jacobian may be the culprit: refresh it at this point
                need_jac = True

    _store(ist, (m, nfev, njev, nrej, status, int(first), int(reject), jac_age, n_nonfinite, int(need_jac), nlu, 1))
    _store(fst, (t, h, hacc, erracc, t_fail, h_lu))
    return ts, ys, q1s, q2s


#: The loop with the kernel as a run-time argument (first-class function dispatch). numba cannot cache a function
#: that takes another jitted function as an argument, so this compiles once per process and kernel.
advance = njit(_advance)
#: The same, inlined at numba IR level into a generated per-kernel entry point (:mod:`._codegen`), where the kernel
#: is a module global, so that the entry point is cached on disk like any other kernel (``cache=True``).
advance_inline = njit(inline="always")(_advance)


#: the parameters of :func:`_advance` after the kernels, as source text (the entry modules' signatures)
_PARAMS = ("args, tab, t1, rtol, atol, max_step, max_steps, jac_max_age, autonomous, t_pause, ist, fst, y, f0, J, ft, E, piv, "
           "w, ts, ys, q1s, q2s")
