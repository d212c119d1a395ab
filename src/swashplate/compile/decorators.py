"""The decorators of the package's compiled functions: numba ``@njit``, disk-cached under a dependency stamp.

* :func:`njit` -- ``numba.njit``; with ``cache=True`` the cache is invalidated by an edit of any package file the
  function's module imports (:func:`~swashplate.compile.cache.dependency_stamp`), not only of its own.
* :func:`compiled_only` -- the same for a function that only compiled code calls: compiled without the wrappers a
  call from Python (numba's ``no_cpython_wrapper``) or through a C pointer (``no_cfunc_wrapper``) needs, which
  are a large part of the compilation of a small function. A call from Python (a test, a notebook, a model's start
  values) goes to :attr:`CompiledOnly.python_callable`, the function compiled again with the wrappers on its first
  call. The compiled-only compilations keep cache files of their own (``<name>__compiled-<line>``), which no build
  with the wrappers reads.
* :data:`kernel` -- ``compiled_only`` without NRT reference counting (numba's ``_nrt=False``): block kernels and
  their helpers never allocate (they read and write slices of the composed system's vectors), so the atomic
  increments and decrements of each array argument's reference count are pure cost. A kernel compiled this way
  cannot create arrays (``np.empty`` fails to compile with a clear error): allocate in the caller.
* :data:`exported_kernel` -- ``@kernel`` with the wrappers, for functions called by address (the integrators'
  in-place kernels) or from Python (the composed models' ``outputs`` and ``evaluate``).

    from swashplate.compile import kernel, compiled_only

    @kernel
    def my_out(t, x, u, p, y): ...

Under ``NUMBA_DISABLE_JIT`` every decorator returns the plain function.
"""

from __future__ import annotations

import inspect

import numba
from numba.core import config
from numba.core.caching import CompileResultCacheImpl, FunctionCache, IndexDataCacheFile
from numba.core.registry import CPUDispatcher

from .cache import dependency_stamp

__all__ = ["njit", "compiled_only", "kernel", "exported_kernel", "CompiledOnly"]

_NO_WRAPPERS = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}
#: what ``numba.njit`` itself sets among the target options
_SET_HERE = {"nopython": True, "boundscheck": None}


class _StampedIndex(IndexDataCacheFile):
    """numba's index file of a function, with the dependency stamp of its file in place of the file's time stamp,
    computed on first use (a load or a save), not when the function is decorated."""

    def __init__(self, cache_path, filename_base, source_file):
        self._source_file, self._stamp = source_file, None
        super().__init__(cache_path=cache_path, filename_base=filename_base, source_stamp=None)

    @property
    def _source_stamp(self):
        if self._stamp is None:
            self._stamp = dependency_stamp(self._source_file)
        return self._stamp

    @_source_stamp.setter
    def _source_stamp(self, value):  # numba's own stamp, set by the base class: not used
        pass


class _StampedCache(FunctionCache):
    """numba's cache of a function, keyed on the dependency stamp."""

    def __init__(self, py_func):
        super().__init__(py_func)
        self._cache_file = _StampedIndex(self._cache_path, self._impl.filename_base, inspect.getfile(py_func))


class _CompiledOnlyCacheImpl(CompileResultCacheImpl):
    """numba's cache of a function, under file names of their own (``<module>.<name>__compiled-<line>...``)."""

    def get_filename_base(self, fullname, abiflags):
        return super().get_filename_base(fullname + "__compiled", abiflags)


class _CompiledOnlyCache(_StampedCache):
    _impl_class = _CompiledOnlyCacheImpl


class _Stamped(CPUDispatcher):
    """A numba dispatcher whose disk cache carries the dependency stamp."""

    def enable_caching(self):
        self._cache = _StampedCache(self.py_func)


class CompiledOnly(CPUDispatcher):
    """A numba dispatcher whose compilations have neither the Python nor the C wrapper: compiled code calls it as any
    other; a call from Python runs :attr:`python_callable` (numba would jump to a wrapper that does not exist)."""

    def enable_caching(self):
        self._cache = _CompiledOnlyCache(self.py_func)

    @property
    def python_callable(self):
        """This function compiled with the wrappers, for calls from Python (made on first use)."""
        twin = self.__dict__.get("_python_twin")
        if twin is None:
            twin = self.__dict__["_python_twin"] = njit(cache=self._cache_enabled(), **self.twin_options)(self.py_func)
        return twin

    @property
    def twin_options(self) -> dict:
        """The options given to :func:`compiled_only` (``_nrt``, ...), as ``njit`` options of a version with the
        wrappers."""
        return {k: v for k, v in self.targetoptions.items() if k not in _NO_WRAPPERS and k not in _SET_HERE}

    def _cache_enabled(self) -> bool:
        return isinstance(self._cache, _CompiledOnlyCache)

    def __call__(self, *args, **kwargs):
        return self.python_callable(*args, **kwargs)


def _decorator(cls, fn, cache: bool, options: dict):
    def wrap(f):
        if config.DISABLE_JIT:
            return f
        disp = cls(f, targetoptions={**_SET_HERE, **options})
        if cache:
            disp.enable_caching()
        return disp

    return wrap if fn is None else wrap(fn)


def njit(fn=None, *, cache: bool = False, **options):
    """``numba.njit(fn, **options)``; with ``cache=True`` cached under the dependency stamp (module docstring).
    ``fn`` may be an explicit signature, compiled at decoration as ``numba.njit(signature)`` does."""
    if not cache:
        return numba.njit(**options) if fn is None else numba.njit(fn, **options)
    if fn is None or inspect.isfunction(fn):
        return _decorator(_Stamped, fn, True, options)

    def compile_now(f):
        disp = _decorator(_Stamped, None, True, options)(f)
        if not config.DISABLE_JIT:
            disp.compile(fn)
            disp.disable_compile()
        return disp

    return compile_now


def compiled_only(fn=None, *, cache: bool = True, **options):
    """``njit(cache=cache, **options)`` for a function called by compiled code: compiled without the wrappers
    (module docstring)."""
    return _decorator(CompiledOnly, fn, cache, {**options, **_NO_WRAPPERS})


#: ``@kernel``: compiled-only, disk-cached, without NRT reference counting (module docstring).
kernel = compiled_only(_nrt=False)
#: ``@exported_kernel``: the same with the wrappers.
exported_kernel = njit(cache=True, _nrt=False)
