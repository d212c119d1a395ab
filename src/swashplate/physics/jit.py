"""The decorators of the compiled model kernels: numba ``@njit``, disk-cached; without NRT reference counting, and
without the wrappers a call from Python needs where only compiled code calls them.

**No reference counting.** A numba function that takes arrays increments and decrements each array's reference count
(``NRT_incref`` / ``NRT_decref``, an atomic operation behind an indirect call) when it is called, unless LLVM's
reference-count pruning can prove the pair redundant; with early returns it rarely can. On this machine class one
pair costs ~30 ns, and a composed right-hand side makes five array arguments per block call and more in the blocks'
helpers taking ``p``: that was most of its 12 µs. Kernels that never allocate (block ``outputs``/``rhs`` kernels
and their helpers: they only read and write slices of the composed system's vectors) need no reference counting,
so they are compiled with NRT off (numba's ``_nrt=False`` target option): the same machine code without the
reference counting, same numbers. A kernel compiled with it cannot create arrays (``np.empty`` fails to compile
with a clear error): allocate in the caller.

**No wrappers** (:func:`compiled_only`). numba compiles every function twice more: a wrapper that unboxes Python
arguments (a call from Python) and one with the C calling convention (a function pointer), and emits machine code
for both. A block kernel or a physics helper is called by compiled code only, on every path that matters (the
composed systems' kernels link it), so the package compiles those without either wrapper (numba's
``no_cpython_wrapper``, ``no_cfunc_wrapper`` options; the same function, the same numbers): half the compilation of
a small function (measured: 88 against 44 ms each, cold, disk cache on), ~2.5 s of a first ``step --pump``. A call
from Python (the tests, a notebook, the models' start values) goes to a twin made on its first call
(``CompiledOnly.python_callable``): a one-line function with the wrappers that calls the compiled-only one
(:func:`swashplate.solve._codegen.python_call`, a module in the cache directory), so compiling it links the
compiled-only compilation, which compiled callers reuse, instead of compiling the whole function again. The
compiled-only compilations keep cache files of their own (``<name>__compiled-<line>``), which no build with the
wrappers reads.

    from swashplate.physics.jit import kernel, compiled_only

    @kernel
    def my_out(t, x, u, p, y): ...

    @compiled_only
    def my_helper(a, b): ...

:data:`exported_kernel` is ``@kernel`` with the wrappers, for the functions the integrators take by address or a
user calls: the composed systems' ``outputs`` and ``evaluate``.
"""

from __future__ import annotations

from numba import njit
from numba.core import config
from numba.core.caching import CompileResultCacheImpl, FunctionCache
from numba.core.registry import CPUDispatcher

__all__ = ["CompiledOnly", "compiled_only", "kernel", "exported_kernel"]

_NO_WRAPPERS = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}
#: what ``@njit`` itself sets among the target options
_SET_HERE = {"nopython": True, "boundscheck": None}


class _CompiledOnlyCacheImpl(CompileResultCacheImpl):
    """numba's cache of a function, under file names of its own (``<module>.<name>__compiled-<line>...``)."""

    def get_filename_base(self, fullname, abiflags):
        return super().get_filename_base(fullname + "__compiled", abiflags)


class _CompiledOnlyCache(FunctionCache):
    _impl_class = _CompiledOnlyCacheImpl


class CompiledOnly(CPUDispatcher):
    """A numba dispatcher whose compilations have neither the Python nor the C wrapper: compiled code calls it as
    any other; a call from Python runs :attr:`python_callable`, a twin with the wrappers (numba would jump to a
    wrapper that does not exist)."""

    def enable_caching(self):
        self._cache = _CompiledOnlyCache(self.py_func)

    @property
    def python_callable(self):
        """A function with the wrappers that calls this one (:func:`swashplate.solve._codegen.python_call`; for a
        function that cannot be imported by name, or one not cached, this one compiled again with the wrappers),
        made on first use."""
        twin = self.__dict__.get("_python_twin")
        if twin is None:
            from ..solve._codegen import python_call  # the generated modules' machinery (imported on first use)

            twin = python_call(self) if self._cache_enabled() else None
            if twin is None:  # not importable by name, or uncached: the function compiled again, with the wrappers
                twin = njit(cache=self._cache_enabled(), **self.twin_options)(self.py_func)
            self.__dict__["_python_twin"] = twin
        return twin

    @property
    def twin_options(self) -> dict:
        """The options given to :func:`compiled_only` (``_nrt``, ...): those of ``@njit`` for a version with the
        wrappers."""
        return {k: v for k, v in self.targetoptions.items() if k not in _NO_WRAPPERS and k not in _SET_HERE}

    def _cache_enabled(self) -> bool:
        return isinstance(self._cache, _CompiledOnlyCache)

    def __call__(self, *args, **kwargs):
        return self.python_callable(*args, **kwargs)


def compiled_only(fn=None, *, cache: bool = True, **options):
    """``@njit(cache=cache, **options)`` for a function called by compiled code: compiled without the wrappers
    (module docstring); a call from Python goes to :attr:`CompiledOnly.python_callable`. The plain function under
    ``NUMBA_DISABLE_JIT``."""

    def wrap(f):
        if config.DISABLE_JIT:
            return f
        disp = CompiledOnly(f, targetoptions={**_SET_HERE, **options, **_NO_WRAPPERS})
        if cache:
            disp.enable_caching()
        return disp

    return wrap if fn is None else wrap(fn)


#: ``@kernel``: a compiled-only, disk-cached function without NRT reference counting (module docstring).
kernel = compiled_only(_nrt=False)
#: ``@exported_kernel``: the same with the wrappers (``@njit(cache=True)`` without reference counting), for the
#: functions called by address (the integrators' in-place kernels) or from Python.
exported_kernel = njit(cache=True, _nrt=False)
