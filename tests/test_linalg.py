"""The integrators' LU (solve/_linalg.py): partial pivoting through a row permutation, zeros skipped."""

import numpy as np

from swashplate.solve._linalg import lu_factor, lu_pattern, lu_solve


def _buffers(n):
    return (np.empty(n, dtype=np.int64), np.empty(2 * n + 1, dtype=np.int64), np.empty(max(n * n, 1), dtype=np.int64))


def _arrow(n, rng):
    """A sparse, badly scaled matrix of the plant's shape: a dense border (the lines, the swash plate) around a
    diagonal (the chambers), with entries spanning 12 decades so that partial pivoting moves rows."""
    a = np.zeros((n, n))
    a[np.diag_indices(n)] = rng.uniform(1.0, 2.0, n)
    a[:, -3:] = rng.normal(size=(n, 3)) * 10.0 ** rng.integers(-6, 6, size=(n, 3))
    a[-3:, :] = rng.normal(size=(3, n)) * 10.0 ** rng.integers(-6, 6, size=(3, n))
    return a


def test_solves_sparse_and_dense_systems_like_numpy():
    rng = np.random.default_rng(1)
    for n, make in ((1, lambda n, r: np.array([[3.0]])), (7, _arrow), (24, _arrow), (12, lambda n, r: r.normal(size=(n, n)))):
        a = make(n, rng)
        b = rng.normal(size=n)
        lu = a.copy()
        perm, ptr, idx = _buffers(n)
        assert lu_factor(lu, perm, ptr, idx)
        x = b.copy()
        lu_solve(lu, perm, ptr, idx, x, np.empty(n))
        ref = np.linalg.solve(a, b)
        assert np.allclose(x, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())
        assert sorted(perm) == list(range(n))
        if n == 24:
            assert ptr[-1] < n * (n - 1) // 2  # the zeros were skipped: fewer stored entries than a dense LU's


def test_pattern_rebuilt_for_a_resume_gives_the_same_solution_bit_for_bit():
    rng = np.random.default_rng(2)
    a = _arrow(20, rng)
    lu = a.copy()
    perm, ptr, idx = _buffers(20)
    assert lu_factor(lu, perm, ptr, idx)
    assert (perm != np.arange(20)).any()  # the case of interest: rows moved
    ptr2, idx2 = np.empty_like(ptr), np.empty_like(idx)
    lu_pattern(lu, perm, ptr2, idx2)
    assert (ptr2 == ptr).all()
    b = rng.normal(size=20)
    x1, x2 = b.copy(), b.copy()
    lu_solve(lu, perm, ptr, idx, x1, np.empty(20))
    lu_solve(lu, perm, ptr2, idx2, x2, np.empty(20))
    assert (x1 == x2).all()


def test_singular_and_non_finite_matrices_are_refused():
    perm, ptr, idx = _buffers(3)
    singular = np.array([[1.0, 2.0, 0.0], [2.0, 4.0, 0.0], [0.0, 0.0, 1.0]])
    assert not lu_factor(singular, perm, ptr, idx)
    assert not lu_factor(np.array([[np.nan, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), perm, ptr, idx)
