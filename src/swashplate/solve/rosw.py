"""A compiled Rosenbrock-W integrator that reuses its Jacobian and LU factors across steps: ROS34PW2, in numba.

Method: ROS34PW2 of Rang & Angermann, "New Rosenbrock W-methods of order 3 for partial differential algebraic
equations of index 1", BIT 45 (2005) 761-787: four stages, order 3 with an embedded order-2 solution, L-stable,
stiffly accurate, and a **W-method**: it keeps order 3 for *any* matrix ``W`` in place of the Jacobian
``J = ∂f/∂y`` (Hairer & Wanner, *Solving ODEs II*, 2nd ed. 1996, §IV.7 "W-methods", Steihaug & Wolfbrandt 1979).
The error estimate then still measures the true local error, so ``J`` need not be fresh: it is computed (from the
system's compiled ``jac_kernel``, else by compiled forward differences with increments
``δ_j = √ε max(|y_j|, atol_j / rtol)``, plus ``f_t`` by a forward difference in ``t``) at the start, after an
error-test failure when it is older than the current step, after a non-finite stage, and after
``jac_max_age`` accepted steps — and reused in between, as CVODE and LSODA reuse theirs. The iteration matrix
``I/(hγ) - J`` is factored (LU with partial pivoting, :mod:`swashplate.solve._linalg`) only when ``J`` or ``h``
changes; a proposed step increase below ``HOLD_FACTOR`` keeps ``h`` and the factors.

In the transformed variables of Hairer & Wanner eq. (7.23) (``u = Γ k``), with ``γ = 0.4358665215``::

    (I/(hγ) - J) u_i = f(t + c_i h, y + Σ_{j<i} a_ij u_j) + d_i h f_t + Σ_{j<i} (C_ij / h) u_j     i = 1..4
    y_new = y + Σ m_j u_j,     error = Σ (m_j - m̂_j) u_j

where ``a = α Γ⁻¹``, ``C = diag(1/γ) - Γ⁻¹``, ``m = b Γ⁻¹``, ``c``, ``d`` the row sums of ``α`` and ``Γ``
(computed below from the published ``α, Γ, b, b̂``). Stage 1 reuses ``f(t, y)`` of the previous step (its last
right-hand side call, at the accepted point): 3 new calls per step plus one at the accepted point.

Step-size control: Hairer's weighted RMS norm, the Gustafsson predictive controller with exponent 1/3 (safety
0.9, step ratio in [0.2, 6], no increase right after a rejection), ``max_step``; a non-finite stage rejects the
step with ``h / 4``. Dense output: the cubic Hermite interpolant through ``(y, f)`` at both ends of each step
(third order, as the method). The run can pause after any accepted step (``t_pause``) and resume with exactly
the same state, so a progress display does not change a single step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._linalg import all_finite, grow1, grow2, lu_factor, lu_solve
from .rosenbrock import (
    STATUS_MAX_STEPS,
    STATUS_MESSAGES,
    STATUS_NONFINITE,
    STATUS_OK,
    STATUS_SINGULAR,
    STATUS_STEP_UNDERFLOW,
    no_jac,
)

__all__ = ["solve", "runner", "hermite_eval", "STATUS_RUNNING", "TABLEAU"]

# ---- ROS34PW2 in the form of Rang & Angermann (2005), Table 3.1 -------------------------------------------
_G = 0.435866521508459
_ALPHA = np.array([
    [0.0, 0.0, 0.0, 0.0],
    [0.87173304301691801, 0.0, 0.0, 0.0],
    [0.84457060015369423, -0.11299064236484185, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
])
_GAMMA = np.array([
    [_G, 0.0, 0.0, 0.0],
    [-0.87173304301691801, _G, 0.0, 0.0],
    [-0.90338057013044082, 0.054180672388095326, _G, 0.0],
    [0.24212380706095346, -1.2232505839045147, 0.54526025533510214, _G],
])
_B = np.array([0.24212380706095346, -1.2232505839045147, 1.5452602553351020, _G])
_BHAT = np.array([0.37810903145819369, -0.096042292212423178, 0.5, 0.2179332607542295])


def _transformed():
    gi = np.linalg.inv(_GAMMA)
    a = _ALPHA @ gi
    c = np.diag(1.0 / np.diag(_GAMMA)) - gi
    m = _B @ gi
    me = (_B - _BHAT) @ gi
    return np.tril(a, -1), np.tril(c, -1), m, me, _ALPHA.sum(axis=1), _GAMMA.sum(axis=1)


#: (a, C, m, m - m̂, c, d) of the transformed form (module docstring).
TABLEAU = _transformed()
TA, TC, TM, TE, TCI, TD = (np.ascontiguousarray(x) for x in TABLEAU)
GAMMA = _G
NSTAGE = 4
ERR_EXP = 1.0 / 3.0  # embedded order 2: error ~ h^3

SAFE = 0.9
FAC_MIN = 0.2
FAC_MAX = 6.0
FAC_NONFINITE = 0.25
#: A proposed step increase by less than this factor keeps h and the LU factors of I/(h gamma) - J.
HOLD_FACTOR = 1.2

STATUS_RUNNING = -1
# integer state (ist) and float state (fst) slots: the run can stop at t_pause and resume unchanged
I_M, I_NFEV, I_NJEV, I_NREJ, I_STATUS, I_FIRST, I_REJECT, I_JAC_AGE, I_NONFIN, I_NEED_JAC, I_NLU, I_STARTED = range(12)
F_T, F_H, F_HACC, F_ERRACC, F_TFAIL, F_HLU = range(6)


def _rosw(kernel, jac, use_jac, args, t1, rtol, atol, max_step, max_steps, jac_max_age, t_pause,
          ist, fst, y, f0, J, ft, E, piv, ts, ys, fs):
    """Advance ROS34PW2 from the state in ``ist``/``fst``/``y``/``f0``/``J``/``ft``/``E``/``piv`` towards ``t1``.

    Returns after the first accepted step at or beyond ``t_pause`` (status stays ``STATUS_RUNNING``), at ``t1``
    (``STATUS_OK``) or on failure; the output buffers ``ts``, ``ys`` (states) and ``fs`` (derivatives) at the
    accepted points may be reallocated, so they are returned.
    """
    n = y.shape[0]
    eps = np.finfo(np.float64).eps
    sq = math.sqrt(eps)
    t = fst[F_T]
    span = t1 - t
    U = np.empty((NSTAGE, n))
    yy = np.empty(n)
    rhs = np.empty(n)
    ynew = np.empty(n)
    fnew = np.empty(n)
    m = ist[I_M]
    nfev = ist[I_NFEV]
    if ist[I_STARTED] == 0:
        ist[I_STARTED] = 1
        fk = kernel(t, y, *args)
        nfev += 1
        for i in range(n):
            f0[i] = fk[i]
        fs[0, :] = f0
        if not all_finite(f0):
            ist[I_NFEV] = nfev
            ist[I_STATUS] = STATUS_NONFINITE
            fst[F_TFAIL] = t
            return ts, ys, fs
        h = fst[F_H]
        if not h > 0.0:  # automatic first step (Hairer, Norsett & Wanner I, §II.4), order 3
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
            f1 = kernel(t + ha, yy, *args)
            nfev += 1
            d2 = 0.0
            for i in range(n):
                sc = atol[i] + rtol * abs(y[i])
                d2 += ((f1[i] - f0[i]) / sc) ** 2
            d2 = math.sqrt(d2 / n) / ha
            if not math.isfinite(d2):
                h = 1e-6 * ha
            else:
                dm = max(d1, d2)
                hb = max(1e-6, ha * 1e-3) if dm <= 1e-15 else (0.01 / dm) ** ERR_EXP
                h = min(100.0 * ha, hb)
        fst[F_H] = min(h, max_step, span)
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
        hmin = 16.0 * eps * max(abs(t), abs(t1))
        if h < hmin:
            status = STATUS_NONFINITE if n_nonfinite > 0 else STATUS_STEP_UNDERFLOW
            t_fail = t
            break
        h = min(h, max_step)
        if t + 1.0001 * h >= t1:
            h = t1 - t
        if need_jac:
            if use_jac:
                J[:, :] = jac(t, y, *args)
            else:
                for j in range(n):
                    yj = y[j]
                    dj = sq * max(abs(yj), atol[j] / rtol)
                    yy[:] = y
                    yy[j] = yj + dj
                    dj = yy[j] - yj
                    fj = kernel(t, yy, *args)
                    for i in range(n):
                        J[i, j] = (fj[i] - f0[i]) / dj
                nfev += n
            dt = sq * max(abs(t), abs(t1))
            tt = t + dt
            dt = tt - t
            fj = kernel(tt, y, *args)
            nfev += 1
            for i in range(n):
                ft[i] = (fj[i] - f0[i]) / dt
            njev += 1
            need_jac = False
            jac_age = 0
            h_lu = -1.0
        if h != h_lu:
            fac = 1.0 / (h * GAMMA)
            for i in range(n):
                for j in range(n):
                    E[i, j] = -J[i, j]
                E[i, i] += fac
            nlu += 1
            if not lu_factor(E, piv):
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
        for st in range(NSTAGE):
            if st == 0:
                for i in range(n):
                    rhs[i] = f0[i]
            else:
                for i in range(n):
                    v = y[i]
                    for j in range(st):
                        v += TA[st, j] * U[j, i]
                    yy[i] = v
                fk = kernel(t + TCI[st] * h, yy, *args)
                nfev += 1
                for i in range(n):
                    rhs[i] = fk[i]
            hd = TD[st] * h
            for i in range(n):
                v = rhs[i] + hd * ft[i]
                for j in range(st):
                    v += ih * TC[st, j] * U[j, i]
                U[st, i] = v
            lu_solve(E, piv, U[st])
            if not all_finite(U[st]):
                ok = False
                break

        err = 0.0
        if ok:
            for i in range(n):
                v = y[i]
                e = 0.0
                for j in range(NSTAGE):
                    v += TM[j] * U[j, i]
                    e += TE[j] * U[j, i]
                ynew[i] = v
                sc = atol[i] + rtol * max(abs(y[i]), abs(v))
                err += (e / sc) ** 2
            err = math.sqrt(err / n)
            ok = math.isfinite(err)
        tn = t + h
        if ok and err <= 1.0:
            fk = kernel(tn, ynew, *args)
            nfev += 1
            for i in range(n):
                fnew[i] = fk[i]
            ok = all_finite(fnew)
        if not ok:
            if jac_age > 0:
                need_jac = True
            n_nonfinite += 1
            nrej += 1
            h *= FAC_NONFINITE
            reject = True
            continue

        fac = min(1.0 / FAC_MIN, max(1.0 / FAC_MAX, err**ERR_EXP / SAFE))
        hnew = h / fac
        if err <= 1.0:
            # ---- accept ----
            if not first:
                facgus = (hacc / h) * (err * err / erracc) ** ERR_EXP / SAFE
                facgus = min(1.0 / FAC_MIN, max(1.0 / FAC_MAX, facgus))
                fac = max(fac, facgus)
                hnew = h / fac
            first = False
            hacc = h
            erracc = max(1e-2, err)
            m += 1
            if m + 1 > ts.shape[0]:
                ts = grow1(ts, m + 1)
                ys = grow2(ys, m + 1)
                fs = grow2(fs, m + 1)
            t = t1 if tn >= t1 or h == t1 - t else tn  # the last step lands on t1 exactly
            ts[m] = t
            for i in range(n):
                y[i] = ynew[i]
                f0[i] = fnew[i]
            ys[m, :] = y
            fs[m, :] = f0
            if reject:
                hnew = min(hnew, h)
            elif h < hnew < HOLD_FACTOR * h:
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

    ist[I_M] = m
    ist[I_NFEV] = nfev
    ist[I_NJEV] = njev
    ist[I_NREJ] = nrej
    ist[I_NLU] = nlu
    ist[I_STATUS] = status
    ist[I_FIRST] = 1 if first else 0
    ist[I_REJECT] = 1 if reject else 0
    ist[I_JAC_AGE] = jac_age
    ist[I_NONFIN] = n_nonfinite
    ist[I_NEED_JAC] = 1 if need_jac else 0
    fst[F_T] = t
    fst[F_H] = h
    fst[F_HACC] = hacc
    fst[F_ERRACC] = erracc
    fst[F_TFAIL] = t_fail
    fst[F_HLU] = h_lu
    return ts, ys, fs


#: The integrator with the kernel as a run-time argument (compiled once per process and kernel).
rosw = njit(_rosw)
#: The same, for inlining into the generated, disk-cached per-kernel entry points (:mod:`._codegen`).
rosw_inline = njit(inline="always")(_rosw)


@njit(cache=True)
def hermite_eval(ts, ys, fs, m, tq):
    """Cubic Hermite interpolant through ``(y, f)`` at the step ends, at times ``tq`` (clamped): ``(n, len(tq))``."""
    n = ys.shape[1]
    nt = tq.shape[0]
    out = np.empty((n, nt))
    if m == 0:
        for k in range(nt):
            out[:, k] = ys[0]
        return out
    tsv = ts[: m + 1]
    for k in range(nt):
        tk = tq[k]
        i = np.searchsorted(tsv, tk, side="right") - 1
        i = min(max(i, 0), m - 1)
        hk = tsv[i + 1] - tsv[i]
        s = min(max((tk - tsv[i]) / hk, 0.0), 1.0)
        s2 = s * s
        s3 = s2 * s
        h00 = 2.0 * s3 - 3.0 * s2 + 1.0
        h10 = (s3 - 2.0 * s2 + s) * hk
        h01 = 3.0 * s2 - 2.0 * s3
        h11 = (s3 - s2) * hk
        for j in range(n):
            out[j, k] = h00 * ys[i, j] + h10 * fs[i, j] + h01 * ys[i + 1, j] + h11 * fs[i + 1, j]
    return out


# ---- per-kernel compiled entry points -----------------------------------------------------------------------

_RUNNERS: dict = {}
_PARAMS = "args, t1, rtol, atol, max_step, max_steps, jac_max_age, t_pause, ist, fst, y, f0, J, ft, E, piv, ts, ys, fs"


def runner(kernel, jac_kernel=None):
    """``(run, generated)``: the compiled entry point for ``kernel`` (disk-cached when the kernel is importable)."""
    from pathlib import Path

    from ._codegen import generated_entry

    key = (kernel, jac_kernel)
    r = _RUNNERS.get(key)
    if r is None:
        own = [Path(__file__), Path(__file__).with_name("_linalg.py")]
        run = generated_entry("_swashplate_rosw_", rosw_inline, _PARAMS, kernel, jac_kernel, own)
        generated = run is not None
        if run is None:
            jac = no_jac if jac_kernel is None else jac_kernel
            use_jac = jac_kernel is not None

            def run(args, t1, rtol, atol, max_step, max_steps, jac_max_age, t_pause, ist, fst, y, f0, J, ft, E,
                    piv, ts, ys, fs):
                return rosw(kernel, jac, use_jac, args, t1, rtol, atol, max_step, max_steps, jac_max_age, t_pause,
                            ist, fst, y, f0, J, ft, E, piv, ts, ys, fs)

        r = _RUNNERS[key] = (run, generated)
    return r


def solve(kernel, t0, t1, y0, rtol, atol, *, args=(), jac_kernel=None, max_step=math.inf, first_step=None,
          max_steps=None, jac_max_age=None, progress=None, pauses: int = 100):
    """Integrate with ROS34PW2 and return ``(t_steps, sol, nfev, njev, n_rejected, status, message, n_lu)``.

    ``sol(t)`` evaluates the dense output: shape ``(n,)`` for a scalar ``t``, else ``(n, len(t))``.
    ``progress(t)``, if given, is called ``pauses`` times along the run (the steps do not depend on it).
    """
    from ._constants import ROSENBROCK_MAX_STEPS, ROSW_JAC_MAX_AGE

    max_steps = ROSENBROCK_MAX_STEPS if max_steps is None else int(max_steps)
    jac_max_age = ROSW_JAC_MAX_AGE if jac_max_age is None else int(jac_max_age)
    y = np.array(y0, dtype=float)
    n = y.shape[0]
    atol = np.ascontiguousarray(np.broadcast_to(np.asarray(atol, dtype=float), y.shape))
    run, _ = runner(kernel, jac_kernel)
    ist = np.zeros(12, dtype=np.int64)
    fst = np.zeros(6)
    fst[F_T] = t0
    fst[F_H] = 0.0 if first_step is None else float(first_step)
    cap = 256
    ts, ys, fs = np.empty(cap), np.empty((cap, n)), np.empty((cap, n))
    ts[0] = t0
    ys[0] = y
    f0, ft = np.empty(n), np.empty(n)
    J, E = np.empty((n, n)), np.empty((n, n))
    piv = np.empty(n, dtype=np.int64)
    marks = [t0 + (t1 - t0) * k / pauses for k in range(1, pauses)] if progress is not None else []
    marks.append(math.inf)
    ist[I_STATUS] = STATUS_RUNNING
    for t_pause in marks:
        ts, ys, fs = run(tuple(args), float(t1), float(rtol), atol, float(max_step), max_steps, jac_max_age,
                         float(t_pause), ist, fst, y, f0, J, ft, E, piv, ts, ys, fs)
        if progress is not None:
            progress(float(fst[F_T]))
        if ist[I_STATUS] != STATUS_RUNNING:
            break
    m, status = int(ist[I_M]), int(ist[I_STATUS])
    ts, ys, fs = ts[: m + 1].copy(), ys[: m + 1].copy(), fs[: m + 1].copy()

    def sol(t):
        tq = np.asarray(t, dtype=float)
        out = hermite_eval(ts, ys, fs, m, np.ascontiguousarray(np.atleast_1d(tq).ravel()))
        return out[:, 0] if tq.ndim == 0 else out

    msg = STATUS_MESSAGES[status].format(max_steps=max_steps)
    if status != STATUS_OK:
        msg = f"ROS34PW2: {msg} (t = {fst[F_TFAIL]:.9g} s, {m} steps accepted, {int(ist[I_NREJ])} rejected)"
    return ts, sol, int(ist[I_NFEV]), int(ist[I_NJEV]), int(ist[I_NREJ]), status, msg, int(ist[I_NLU])
