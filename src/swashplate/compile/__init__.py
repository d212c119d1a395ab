"""The compile layer: everything about compiling and caching, nothing about physics.

It imports only numba, numpy and the standard library; the physics, the systems and the solver call it, and it
calls none of them.

* :mod:`.decorators` -- ``njit``, ``kernel``, ``compiled_only``, ``exported_kernel``: numba, disk-cached under a
  dependency stamp;
* :mod:`.cache` -- the cache directory (``$SWASHPLATE_CACHE_DIR``), the dependency stamp, generated modules'
  writing and loading, the check that numba's cache holds a function, file locks;
* :mod:`.background` -- the one launcher of background compilations, and the work done while waiting for one;
* :mod:`.policy` -- ``SWASHPLATE_KERNELS``, which kernels a composed model runs on.
"""

from .background import NO_BACKGROUND_ENV, WHILE_WAITING, run_while_waiting, start_child
from .cache import (
    CACHE_ENV,
    cache_dir,
    compile_lock,
    dependency_stamp,
    load_generated,
    lock_held,
    numba_cached,
    text_digest,
    write_source,
)
from .decorators import CompiledOnly, compiled_only, exported_kernel, kernel, njit
from .policy import KERNELS_ENV, MANY_SHAPES_ENV, POLICIES, kernel_policy, many_shapes_run

__all__ = ["CACHE_ENV", "KERNELS_ENV", "MANY_SHAPES_ENV", "NO_BACKGROUND_ENV", "POLICIES", "WHILE_WAITING", "CompiledOnly",
           "cache_dir", "compile_lock", "compiled_only", "dependency_stamp", "exported_kernel",
           "kernel", "kernel_policy", "load_generated", "lock_held", "many_shapes_run", "njit", "numba_cached",
           "run_while_waiting", "start_child", "text_digest", "write_source"]
