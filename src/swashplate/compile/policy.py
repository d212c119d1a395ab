"""Which kernels a composed model runs on (``SWASHPLATE_KERNELS``): the setting, read here; what each value does is
the systems layer's (:mod:`swashplate.systems.specialise`).

* ``auto`` (the default): a shape's own generated module where numba's disk cache holds it, else the run-time
  composition, while a child compiles the shape's module for the next run;
* ``runtime``: the run-time composition only, no child (the test suite);
* ``generated``: the shape's module, compiled in the process when not cached.
"""

from __future__ import annotations

import os

__all__ = ["KERNELS_ENV", "POLICIES", "MANY_SHAPES_ENV", "kernel_policy", "many_shapes_run"]

KERNELS_ENV = "SWASHPLATE_KERNELS"
POLICIES = ("auto", "runtime", "generated")
#: Set for a run of many model shapes (inherited by its pool workers): under ``auto``, a shape whose module is not
#: compiled runs on the run-time composition even where that must be compiled first.
MANY_SHAPES_ENV = "SWASHPLATE_MANY_SHAPES"


def kernel_policy() -> str:
    """``SWASHPLATE_KERNELS``, lower-cased (empty: ``auto``); a value not in :data:`POLICIES` raises ``ValueError``
    with a one-line message."""
    v = os.environ.get(KERNELS_ENV, "auto").strip().lower() or "auto"
    if v not in POLICIES:
        raise ValueError(f"{KERNELS_ENV}={os.environ[KERNELS_ENV]!r}: use one of {', '.join(POLICIES)}")
    return v


def many_shapes_run() -> bool:
    return bool(os.environ.get(MANY_SHAPES_ENV))
