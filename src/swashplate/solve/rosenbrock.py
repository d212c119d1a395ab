"""A compiled, adaptive, stiff integrator: Rodas4, entirely in numba.

Method: the L-stable, stiffly accurate Rosenbrock method RODAS of order 4 with an embedded order-3 error
estimate and a continuous extension of order 3 (Hairer & Wanner, *Solving Ordinary Differential Equations II*,
2nd ed. 1996, §IV.7, Table 7.2 and eq. (7.25)). Coefficients: Hairer's Fortran code ``rodas.f`` (subroutine
``ROCOE``, ``METH = 1``), in the transformed form of Hairer & Wanner eq. (7.23) (the same table as
DifferentialEquations.jl ``Rodas4``). For ``y' = f(t, y)`` with ``J = ∂f/∂y``, ``f_t = ∂f/∂t``, ``γ = 1/4``::

    (I/(hγ) - J) k_i = f(t + c_i h, y + Σ_j a_ij k_j) + d_i h f_t + Σ_j (C_ij / h) k_j      i = 1..6
    y_new = y + Σ_{j<5} a_5j k_j + k_5 + k_6          (stages 5 and 6 sit at t + h: stiffly accurate)
    error = k_6 (difference between the order-4 and the embedded order-3 solutions)
    y(t + s h) = (1 - s) y + s (y_new + (1 - s) (q_1 + s q_2)),   q_1 = Σ h_1j k_j,  q_2 = Σ h_2j k_j.

Rosenbrock methods keep their order only with the exact Jacobian, so ``J`` and ``f_t`` are recomputed at every
accepted step (from ``jac_kernel`` when the system has one, else by compiled forward differences with scaled
increments ``δ_j = √ε max(|y_j|, atol_j / rtol)``); a rejected step keeps ``J`` and refactors ``I/(hγ) - J``
(hand-written LU with partial pivoting, fast for the 10-50 states of our plant). Step-size control: Hairer's
weighted RMS norm ``‖e‖ = sqrt(mean((e_i / (atol_i + rtol max(|y_i|, |y_new,i|)))²))``, the Gustafsson predictive
controller of ``rodas.f`` (safety 0.9, step ratio in [0.2, 6], no increase right after a rejection), ``max_step``,
a non-finite stage or right-hand side at the new point rejects the step with ``h / 4``.

The right-hand side is a numba ``@njit`` function ``kernel(t, y, *kernel_args) -> dy``, passed to the compiled
integrator as an argument; :func:`integrate` returns the accepted steps and dense-output coefficients, which
:func:`dense_eval` interpolates.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._linalg import all_finite, grow1, grow2, lu_factor, lu_solve

__all__ = ["integrate", "dense_eval", "STATUS_MESSAGES"]

# ---- Rodas4 tableau (Hairer's rodas.f, ROCOE, METH = 1) -------------------------------------------------
GAMMA = 0.25
C2 = 0.386
C3 = 0.21
C4 = 0.63
D1 = 0.25
D2 = -0.1043
D3 = 0.1035
D4 = -0.3620000000000023e-01
A21 = 0.1544000000000000e01
A31 = 0.9466785280815826e00
A32 = 0.2557011698983284e00
A41 = 0.3314825187068521e01
A42 = 0.2896124015972201e01
A43 = 0.9986419139977817e00
A51 = 0.1221224509226641e01
A52 = 0.6019134481288629e01
A53 = 0.1253708332932087e02
A54 = -0.6878860361058950e00
C21 = -0.5668800000000000e01
C31 = -0.2430093356833875e01
C32 = -0.2063599157091915e00
C41 = -0.1073529058151375e00
C42 = -0.9594562251023355e01
C43 = -0.2047028614809616e02
C51 = 0.7496443313967647e01
C52 = -0.1024680431464352e02
C53 = -0.3399990352819905e02
C54 = 0.1170890893206160e02
C61 = 0.8083246795921522e01
C62 = -0.7981132988064893e01
C63 = -0.3152159432874371e02
C64 = 0.1631930543123136e02
C65 = -0.6058818238834054e01
H21 = 0.1012623508344586e02
H22 = -0.7487995877610167e01
H23 = -0.3480091861555747e02
H24 = -0.7992771707568823e01
H25 = 0.1025137723295662e01
H31 = -0.6762803392801253e00
H32 = 0.6087714651680015e01
H33 = 0.1643084320892478e02
H34 = 0.2476722511418386e02
H35 = -0.6594389125716872e01

# ---- step-size control (rodas.f defaults) ----------------------------------------------------------------
SAFE = 0.9
FAC_MIN = 0.2  # smallest h_new / h
FAC_MAX = 6.0  # largest h_new / h
FAC_NONFINITE = 0.25  # h_new / h after a non-finite stage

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


@njit(cache=True)
def no_jac(t, y, *args):  # pragma: no cover - placeholder, never called
    """Stand-in for a missing ``jac_kernel`` (the integrator then uses finite differences)."""
    return np.empty((0, 0))


def _integrate(kernel, jac, use_jac, args, t0, t1, y0, rtol, atol, max_step, h0, max_steps, jac_every):
    """Integrate ``y' = kernel(t, y, *args)`` from ``t0`` to ``t1 > t0`` with Rodas4.

    ``jac(t, y, *args) -> (n, n)`` is used when ``use_jac`` (else compiled forward differences). ``atol``: per-state
    array. ``h0 <= 0``: automatic first step. Returns ``(ts, ys, q1, q2, m, nfev, njev, nrej, status, t_fail)``:
    the ``m`` accepted steps run from ``ts[i]`` to ``ts[i + 1]`` with states ``ys[i]``, ``ys[i + 1]`` and
    dense-output coefficients ``q1[i]``, ``q2[i]`` (arrays are over-allocated; use the first ``m + 1`` rows).
    """
    n = y0.shape[0]
    eps = np.finfo(np.float64).eps
    sq = math.sqrt(eps)
    span = t1 - t0
    cap = 64
    ts = np.empty(cap)
    ys = np.empty((cap, n))
    q1s = np.empty((cap, n))
    q2s = np.empty((cap, n))
    t = t0
    y = y0.copy()
    ts[0] = t
    ys[0, :] = y
    m = 0
    nfev = 0
    njev = 0
    nrej = 0
    status = STATUS_OK

    f0 = kernel(t, y, *args).copy()
    nfev += 1
    if not all_finite(f0):
        return ts, ys, q1s, q2s, m, nfev, njev, nrej, STATUS_NONFINITE, t

    # ---- first step (Hairer & Wanner I, §II.4): h = min(100 h_a, h_b), order 4 ----
    if h0 > 0.0:
        h = h0
    else:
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
        y1 = y + ha * f0
        f1 = kernel(t + ha, y1, *args)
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
            hb = max(1e-6, ha * 1e-3) if dm <= 1e-15 else (0.01 / dm) ** 0.25
            h = min(100.0 * ha, hb)
    h = min(h, max_step, span)

    J = np.empty((n, n))
    E = np.empty((n, n))
    piv = np.empty(n, dtype=np.int64)
    ft = np.empty(n)
    yy = np.empty(n)
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    k5 = np.empty(n)
    k6 = np.empty(n)
    ynew = np.empty(n)
    fnew = np.empty(n)
    need_jac = True
    jac_age = 0
    reject = False
    first = True
    hacc = h
    erracc = 1.0
    n_nonfinite = 0
    t_fail = t

    while t < t1:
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
            dt = sq * max(abs(t), abs(span))
            tt = t + dt
            dt = tt - t
            fj = kernel(tt, y, *args)
            nfev += 1
            for i in range(n):
                ft[i] = (fj[i] - f0[i]) / dt
            njev += 1
            need_jac = False
            jac_age = 0

        # ---- iteration matrix ----
        fac = 1.0 / (h * GAMMA)
        for i in range(n):
            for j in range(n):
                E[i, j] = -J[i, j]
            E[i, i] += fac
        if not lu_factor(E, piv):
            if all_finite(J.ravel()):
                status = STATUS_SINGULAR
            else:
                status = STATUS_NONFINITE
            t_fail = t
            break

        # ---- stages ----
        hd1 = h * D1
        hd2 = h * D2
        hd3 = h * D3
        hd4 = h * D4
        ih = 1.0 / h
        for i in range(n):
            k1[i] = f0[i] + hd1 * ft[i]
        lu_solve(E, piv, k1)

        for i in range(n):
            yy[i] = y[i] + A21 * k1[i]
        fs = kernel(t + C2 * h, yy, *args)
        for i in range(n):
            k2[i] = fs[i] + hd2 * ft[i] + ih * (C21 * k1[i])
        lu_solve(E, piv, k2)

        for i in range(n):
            yy[i] = y[i] + A31 * k1[i] + A32 * k2[i]
        fs = kernel(t + C3 * h, yy, *args)
        for i in range(n):
            k3[i] = fs[i] + hd3 * ft[i] + ih * (C31 * k1[i] + C32 * k2[i])
        lu_solve(E, piv, k3)

        for i in range(n):
            yy[i] = y[i] + A41 * k1[i] + A42 * k2[i] + A43 * k3[i]
        fs = kernel(t + C4 * h, yy, *args)
        for i in range(n):
            k4[i] = fs[i] + hd4 * ft[i] + ih * (C41 * k1[i] + C42 * k2[i] + C43 * k3[i])
        lu_solve(E, piv, k4)

        for i in range(n):
            yy[i] = y[i] + A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]
        tn = t + h
        fs = kernel(tn, yy, *args)
        for i in range(n):
            k5[i] = fs[i] + ih * (C51 * k1[i] + C52 * k2[i] + C53 * k3[i] + C54 * k4[i])
        lu_solve(E, piv, k5)

        for i in range(n):
            yy[i] += k5[i]
        fs = kernel(tn, yy, *args)
        for i in range(n):
            k6[i] = fs[i] + ih * (C61 * k1[i] + C62 * k2[i] + C63 * k3[i] + C64 * k4[i] + C65 * k5[i])
        lu_solve(E, piv, k6)
        nfev += 5

        err = 0.0
        for i in range(n):
            ynew[i] = yy[i] + k6[i]
            sc = atol[i] + rtol * max(abs(y[i]), abs(ynew[i]))
            err += (k6[i] / sc) ** 2
        err = math.sqrt(err / n)

        ok = math.isfinite(err)
        if ok and err <= 1.0:
            fs = kernel(tn, ynew, *args)
            nfev += 1
            fnew[:] = fs
            ok = all_finite(fnew)
        if not ok:
            if jac_age > 0:
                need_jac = True
            n_nonfinite += 1
            nrej += 1
            h *= FAC_NONFINITE
            reject = True
            continue

        fac = min(1.0 / FAC_MIN, max(1.0 / FAC_MAX, err**0.25 / SAFE))
        hnew = h / fac
        if err <= 1.0:
            # ---- accept ----
            if not first:
                facgus = (hacc / h) * (err * err / erracc) ** 0.25 / SAFE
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
                q1s = grow2(q1s, m + 1)
                q2s = grow2(q2s, m + 1)
            for i in range(n):
                q1s[m - 1, i] = H21 * k1[i] + H22 * k2[i] + H23 * k3[i] + H24 * k4[i] + H25 * k5[i]
                q2s[m - 1, i] = H31 * k1[i] + H32 * k2[i] + H33 * k3[i] + H34 * k4[i] + H35 * k5[i]
            # the last step lands on t1 exactly
            t = t1 if tn >= t1 or h == t1 - t else tn
            ts[m] = t
            for i in range(n):
                y[i] = ynew[i]
                f0[i] = fnew[i]
            ys[m, :] = y
            if reject:
                hnew = min(hnew, h)
            reject = False
            n_nonfinite = 0
            jac_age += 1
            need_jac = jac_age >= jac_every
            h = hnew
        else:
            # ---- reject ----
            nrej += 1
            h = hnew * 0.1 if first else hnew
            reject = True
            if jac_age > 0:  # a held Jacobian may be the culprit: refresh it at this point
                need_jac = True
    if status == STATUS_OK and t < t1:
        t_fail = t
    return ts, ys, q1s, q2s, m, nfev, njev, nrej, status, t_fail


#: The integrator with the kernel as a run-time argument (first-class function dispatch). numba cannot cache a
#: function that takes another jitted function as an argument, so this compiles once per process and kernel.
integrate = njit(_integrate)
#: The same, inlined at IR level into a per-kernel entry point generated by :func:`runner`; there ``kernel`` is a
#: module global, so the entry point is cached on disk like any other kernel (``cache=True``).
integrate_inline = njit(inline="always")(_integrate)


@njit(cache=True)
def dense_eval(ts, ys, q1s, q2s, m, tq):
    """Rodas4's continuous extension at times ``tq`` (clamped to the steps' range): array ``(n, len(tq))``."""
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
        if i < 0:
            i = 0
        if i > m - 1:
            i = m - 1
        hk = tsv[i + 1] - tsv[i]
        s = (tk - tsv[i]) / hk
        s = min(max(s, 0.0), 1.0)
        s1 = 1.0 - s
        for j in range(n):
            out[j, k] = ys[i, j] * s1 + s * (ys[i + 1, j] + s1 * (q1s[i, j] + s * q2s[i, j]))
    return out


# ---- per-kernel compiled entry points, cached on disk (see :mod:`swashplate.solve._codegen`) --------------

_RUNNERS: dict = {}
_PARAMS = "args, t0, t1, y0, rtol, atol, max_step, h0, max_steps, jac_every"


def runner(kernel, jac_kernel=None):
    """Compiled entry point ``run(args, t0, t1, y0, rtol, atol, max_step, h0, max_steps, jac_every)``.

    An importable kernel gets a generated, disk-cached entry module (:func:`swashplate.solve._codegen.generated_entry`);
    other kernels (closures, ``__main__``) fall back to :data:`integrate`, compiled per process.
    """
    from pathlib import Path

    from ._codegen import generated_entry

    key = (kernel, jac_kernel)
    r = _RUNNERS.get(key)
    if r is None:
        own = [Path(__file__), Path(__file__).with_name("_linalg.py")]
        r = generated_entry("_swashplate_rodas4_", integrate_inline, _PARAMS, kernel, jac_kernel, own)
        if r is None:
            jac = no_jac if jac_kernel is None else jac_kernel
            use_jac = jac_kernel is not None

            def r(args, t0, t1, y0, rtol, atol, max_step, h0, max_steps, jac_every):
                return integrate(
                    kernel, jac, use_jac, args, t0, t1, y0, rtol, atol, max_step, h0, max_steps, jac_every
                )

        _RUNNERS[key] = r
    return r


def solve(kernel, t0, t1, y0, rtol, atol, *, args=(), jac_kernel=None, max_step=math.inf, first_step=None,
          max_steps=None, jac_every=1):
    """Integrate with Rodas4 and return ``(t_steps, sol, nfev, njev, n_rejected, status, message)``.

    ``sol(t)`` evaluates the continuous extension: shape ``(n,)`` for a scalar ``t``, else ``(n, len(t))``.
    """
    from ._constants import ROSENBROCK_MAX_STEPS

    max_steps = ROSENBROCK_MAX_STEPS if max_steps is None else int(max_steps)
    y0 = np.ascontiguousarray(y0, dtype=float)
    atol = np.ascontiguousarray(np.broadcast_to(np.asarray(atol, dtype=float), y0.shape))
    run = runner(kernel, jac_kernel)
    h0 = 0.0 if first_step is None else float(first_step)
    ts, ys, q1, q2, m, nfev, njev, nrej, status, t_fail = run(
        tuple(args), float(t0), float(t1), y0, float(rtol), atol, float(max_step), h0, max_steps, int(jac_every)
    )
    ts, ys, q1, q2 = ts[: m + 1].copy(), ys[: m + 1].copy(), q1[:m].copy(), q2[:m].copy()

    def sol(t):
        tq = np.asarray(t, dtype=float)
        out = dense_eval(ts, ys, q1, q2, m, np.ascontiguousarray(np.atleast_1d(tq).ravel()))
        return out[:, 0] if tq.ndim == 0 else out

    msg = STATUS_MESSAGES[status].format(max_steps=max_steps)
    if status != STATUS_OK:
        msg = f"Rodas4: {msg} (t = {t_fail:.9g} s, {m} steps accepted, {nrej} rejected)"
    return ts, sol, int(nfev), int(njev), int(nrej), int(status), msg
