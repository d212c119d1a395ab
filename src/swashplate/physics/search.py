"""Table search inside compiled kernels: one bisection for every sorted table (input signals, valve-plate port
areas, the integrators' dense output).

Written out rather than ``np.searchsorted``, whose generic numba implementation is slow to compile wherever it is
used; the answer is the same (``np.searchsorted(a[lo:hi], t, side="right") - 1 + lo`` under the bounds below).
"""

from __future__ import annotations

from ..compile import kernel

__all__ = ["last_at_or_before"]


@kernel
def last_at_or_before(a, lo, hi, t):
    """The last ``k`` in ``[lo, hi)`` with ``a[k] <= t``, by bisection over the sorted ``a``, given
    ``a[lo] <= t`` (else ``lo``) and ``t < a[hi]`` (or ``hi`` past the end)."""
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if a[mid] <= t:
            lo = mid
        else:
            hi = mid
    return lo
