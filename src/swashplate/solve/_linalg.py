"""Small dense linear algebra and buffer helpers for the compiled integrators (numba, cache=True).

LU factorisation with partial pivoting (Doolittle; Golub & Van Loan, *Matrix Computations*, 4th ed., Alg. 3.4.1)
and the matching forward/back substitution, written out so that they inline into the integrators' loops and
are fast for the 10-50 states of our plant (dense storage, the zeros skipped); growth of the per-step output buffers by doubling.
"""

from __future__ import annotations

import math

import numpy as np

from ..compile import compiled_only

__all__ = ["lu_factor", "lu_pattern", "lu_solve", "all_finite", "grow", "grow_rows"]


@compiled_only
def lu_factor(a, perm, ptr, idx):
    """In-place LU with partial pivoting (Doolittle), rows swapped through ``perm``. False if a pivot is zero or
    not finite.

    ``perm[k]`` is the row of ``a`` that holds the ``k``-th pivot row (the rows themselves stay in place). The
    elimination skips the zeros of the pivot row and of the multipliers and records the factors' pattern for
    :func:`lu_solve`: for step ``k``, ``idx[ptr[2k]:ptr[2k+1]]`` are the columns ``j > k`` of the pivot row's nonzeros
    (row ``k`` of ``U``), ``idx[ptr[2k+1]:ptr[2k+2]]`` the rows of the nonzero multipliers (column ``k`` of ``L``);
    ``ptr`` has ``2 n + 1`` entries, ``idx`` room for ``n (n - 1)``. Pivots, multipliers and updates are those of the
    dense loop with row swaps, in the same order (a skipped term is ``m * 0``): the same factors to the last bit. The
    work is that of the nonzeros: for the system Jacobians of our plant (chambers coupled only through the lines and
    the swash plate, a mechanism chain) a fraction of the dense ``n^3 / 3``.
    """
    n = a.shape[0]
    for i in range(n):
        perm[i] = i
    q = 0
    for k in range(n):
        p = k
        amax = abs(a[perm[k], k])
        for i in range(k + 1, n):
            v = abs(a[perm[i], k])
            if v > amax:
                amax = v
                p = i
        if not (amax > 0.0) or not math.isfinite(amax):
            return False
        rk = perm[p]
        perm[p] = perm[k]
        perm[k] = rk
        ptr[2 * k] = q
        q = _upper_nonzeros(a, rk, k, idx, q)
        ptr[2 * k + 1] = q
        u1 = q
        inv = 1.0 / a[rk, k]
        for i in range(k + 1, n):
            r = perm[i]
            m = a[r, k] * inv
            a[r, k] = m
            if m != 0.0:
                idx[q] = r
                q += 1
                for c in range(ptr[2 * k], u1):
                    j = idx[c]
                    a[r, j] -= m * a[rk, j]
    ptr[2 * n] = q
    return True


@compiled_only
def _upper_nonzeros(a, r, k, idx, q):
    """Append to ``idx`` (from ``q``) the columns ``j > k`` where row ``r`` of ``a`` is nonzero; the new end."""
    for j in range(k + 1, a.shape[1]):
        if a[r, j] != 0.0:
            idx[q] = j
            q += 1
    return q


@compiled_only
def lu_pattern(a, perm, ptr, idx):
    """The pattern ``ptr``, ``idx`` of the factors in ``a``, ``perm`` of :func:`lu_factor` (to resume with them)."""
    n = a.shape[0]
    q = 0
    for k in range(n):
        ptr[2 * k] = q
        q = _upper_nonzeros(a, perm[k], k, idx, q)
        ptr[2 * k + 1] = q
        for i in range(k + 1, n):
            r = perm[i]
            if a[r, k] != 0.0:
                idx[q] = r
                q += 1
    ptr[2 * n] = q


@compiled_only
def lu_solve(a, perm, ptr, idx, b, w):
    """Solve ``A x = b`` in place in ``b`` with the factors of :func:`lu_factor` (``w``: ``n`` floats of scratch).

    Forward substitution by columns of ``L`` over the rows in place, back substitution by rows of ``U``: each sum
    takes the terms of the dense row-wise substitutions in the same order, without the zero ones."""
    n = a.shape[0]
    for i in range(n):
        w[i] = b[i]
    for k in range(n):
        yk = w[perm[k]]
        b[k] = yk
        for c in range(ptr[2 * k + 1], ptr[2 * k + 2]):
            r = idx[c]
            w[r] -= a[r, k] * yk
    for k in range(n - 1, -1, -1):
        rk = perm[k]
        s = b[k]
        for c in range(ptr[2 * k], ptr[2 * k + 1]):
            j = idx[c]
            s -= a[rk, j] * b[j]
        b[k] = s / a[rk, k]


@compiled_only
def all_finite(x):
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


@compiled_only
def grow(a, m):
    """1-D ``a`` with room for at least ``m`` entries (doubled when it has fewer; the entries kept). Element loops,
    not ``b[:k] = a``: numba's slice assignment compiles a formatted shape error for every array type."""
    if m <= a.shape[0]:
        return a
    b = np.empty(max(m, 2 * a.shape[0]))
    for i in range(a.shape[0]):
        b[i] = a[i]
    return b


@compiled_only
def grow_rows(a, m):
    """2-D ``a`` with room for at least ``m`` rows (its first axis doubled when it has fewer; the rows kept)."""
    if m <= a.shape[0]:
        return a
    b = np.empty((max(m, 2 * a.shape[0]), a.shape[1]))
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            b[i, j] = a[i, j]
    return b
