"""Small dense linear algebra and buffer helpers for the compiled integrators (numba, cache=True).

LU factorisation with partial pivoting (Doolittle; Golub & Van Loan, *Matrix Computations*, 4th ed., Alg. 3.4.1)
and the matching forward/back substitution, written out so that they inline into the integrators' loops and
are fast for the 10-50 states of our plant; growth of the per-step output buffers by doubling.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["lu_factor", "lu_solve", "all_finite", "grow", "grow_rows"]


@njit(cache=True)
def lu_factor(a, piv):
    """In-place LU with partial pivoting (Doolittle). Returns False if a pivot is zero or not finite."""
    n = a.shape[0]
    for k in range(n):
        p = k
        amax = abs(a[k, k])
        for i in range(k + 1, n):
            v = abs(a[i, k])
            if v > amax:
                amax = v
                p = i
        piv[k] = p
        if not (amax > 0.0) or not math.isfinite(amax):
            return False
        if p != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            m = a[i, k] * inv
            a[i, k] = m
            if m != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= m * a[k, j]
    return True


@njit(cache=True)
def lu_solve(a, piv, b):
    """Solve ``A x = b`` in place in ``b`` with the factors of :func:`lu_factor`."""
    n = a.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= a[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= a[i, j] * b[j]
        b[i] = s / a[i, i]


@njit(cache=True)
def all_finite(x):
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


@njit(cache=True)
def grow(a, m):
    """1-D ``a`` with room for at least ``m`` entries (doubled when it has fewer; the entries kept). Element loops,
    not ``b[:k] = a``: numba's slice assignment compiles a formatted shape error for every array type."""
    if m <= a.shape[0]:
        return a
    b = np.empty(max(m, 2 * a.shape[0]))
    for i in range(a.shape[0]):
        b[i] = a[i]
    return b


@njit(cache=True)
def grow_rows(a, m):
    """2-D ``a`` with room for at least ``m`` rows (its first axis doubled when it has fewer; the rows kept)."""
    if m <= a.shape[0]:
        return a
    b = np.empty((max(m, 2 * a.shape[0]), a.shape[1]))
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            b[i, j] = a[i, j]
    return b
