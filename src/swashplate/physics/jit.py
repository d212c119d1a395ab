"""The decorator of the compiled model kernels: numba ``@njit``, disk-cached, without NRT reference counting.

A numba function that takes arrays increments and decrements each array's reference count (``NRT_incref`` /
``NRT_decref``, an atomic operation behind an indirect call) when it is called, unless LLVM's reference-count
pruning can prove the pair redundant; with early returns it rarely can. On this machine class one pair costs
~30 ns, and a composed right-hand side makes five array arguments per block call and more in the blocks'
helpers taking ``p``: that was most of its 12 µs. Kernels that never allocate (block ``outputs``/``rhs`` kernels
and their helpers: they only read and write slices of the composed system's vectors) need no reference counting,
so they are compiled with NRT off (numba's ``_nrt=False`` target option): the same machine code without the
reference counting, same numbers. A kernel compiled with it cannot create arrays (``np.empty`` fails to compile
with a clear error): allocate in the caller.

    from swashplate.physics.jit import kernel

    @kernel
    def my_out(t, x, u, p, y): ...
"""

from __future__ import annotations

from numba import njit

__all__ = ["kernel"]

#: ``@kernel``: ``@njit(cache=True)`` without NRT reference counting (see the module docstring).
kernel = njit(cache=True, _nrt=False)
