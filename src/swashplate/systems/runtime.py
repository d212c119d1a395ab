"""Run-time composition: one set of compiled kernels for every system built from the package's blocks.

A composed system's kernels (:mod:`~swashplate.systems.compose`) can be generated per model *shape*: one
straight-line module calling each block's kernels on constant slices. numba compiles such a module, and every block
kernel it calls, again for every shape and kernel role (``rhs``, ``sample``, ``jacobian``): by every new circuit
or controller variant, and in a fresh ``make test`` about once per test module (which of the two a system runs on: :mod:`~swashplate.systems.specialise`).

Here the same evaluation is an *interpreter* compiled once per install: the block kinds of the package's library
(:func:`library_specs`) sit behind a switch on a kind number, and the system's structure travels at run time in
the tail of the integer vector ``po`` the kernels already take (:func:`structure_table`):

    po = [parameter offsets (n_blocks + 1)] + [NX, NY, NW] + kind[n] + xo[n+1] + yo[n+1] + io[n+1]
         + feedthrough[n] + order[n] + source[n_block_inputs] + [n_blocks]

``source[j]`` is the signal slot ``w`` feeding block input ``j`` (>= 0), or ``-1 - m`` for the external input
``u[m]``. The absolute tolerances (for the block-local differences of blocks without a Jacobian) follow the blocks'
parameters in ``p``. The kernels' signatures are those of the generated ones, ``rhs(t, x, u, p, po) -> dx`` and so
on, so the shared integrator (:mod:`swashplate.solve._shared`) takes them unchanged.

They make the same calls in the same order as the generated module (outputs in evaluation order, the gathers, the
right-hand sides in block order, the chain rule of :mod:`~swashplate.systems.jacobian`), so the numbers are the
same to the last bit. A system with a block kind outside the library (a user's own block) keeps the generated
per-shape module.

The interpreter's source is generated from the library (one branch per kind) into the cache directory, under a
name that hashes that source, and cached by numba like the generated modules (under the dependency stamp: an edit
of any library block recompiles it).
"""

from __future__ import annotations

import sys
from functools import cache
from pathlib import Path

import numpy as np

__all__ = ["library_specs", "kind_ids", "structure_table", "runtime_kernels", "RuntimeKernels"]


@cache
def library_specs() -> tuple:
    """Every block spec of the package's block library, in a fixed order (the kind numbers follow it; a spec built
    by a factory for one size stands for every size: its kernels do not depend on it)."""
    from .blocks import (
        ball_screw,
        compensation_law,
        current_pi,
        cylinder,
        dahl_nut,
        drive,
        flow_volumes,
        force_loop,
        hydraulic,
        lugre_nut,
        lumped_pump,
        moment_sum,
        piezo_amplifier,
        piezo_stack,
        piston_force,
        position_pid,
        pump_chambers,
        sensors,
        servo_valve,
        shaft_speed,
        sources,
        speed_pi,
        swash_plate,
        swash_plate_backlash,
        swash_source,
        valve_position_loop,
    )

    return (
        drive.MOTOR_DRIVE, ball_screw.BALL_SCREW, lugre_nut.LUGRE_NUT, dahl_nut.DAHL_NUT, swash_plate.SWASH_PLATE,
        moment_sum.MOMENT_SUM, swash_plate_backlash.SWASH_PLATE_BACKLASH, position_pid.POSITION_PID,
        position_pid.SINGLE_PID, speed_pi.SPEED_PI, current_pi.CURRENT_PI, sensors.MOTOR_ENCODER, sources.SIGNAL,
        piezo_amplifier.PIEZO_AMPLIFIER, piezo_stack.PIEZO_STACK, compensation_law.COMPENSATION_LAW,
        force_loop.FORCE_LOOP, pump_chambers.chambers_spec(9), swash_source.SWASH_SOURCE, shaft_speed.SHAFT_SPEED,
        hydraulic.volume_spec(1), hydraulic.TANK, *hydraulic.ELEMENT_SPECS.values(),
        flow_volumes.FLOW_VOLUMES, lumped_pump.LUMPED_PUMP, servo_valve.SERVO_VALVE, cylinder.CYLINDER,
        piston_force.PISTON_FORCE, valve_position_loop.VALVE_POSITION_LOOP,
    )


def _key(spec) -> tuple:
    return (spec.output_kernel, spec.rhs_kernel, spec.jacobian_kernel)


@cache
def _kinds() -> dict:
    kinds: dict = {}
    for s in library_specs():
        kinds.setdefault(_key(s), len(kinds))
    return kinds


def kind_ids(blocks) -> list[int] | None:
    """The library kind number of each block, or None if one of them is not in the library."""
    kinds = _kinds()
    ids = [kinds.get(_key(b.spec)) for b in blocks]
    return None if any(i is None for i in ids) else ids


def structure_table(system, kinds: list[int]) -> np.ndarray:
    """The tail of ``po`` after the parameter offsets (module docstring), ending with the number of blocks."""
    ny = system.n_outputs
    parts = [[system.n_states, ny, ny + system.n_block_inputs], kinds, system._xo, system._yo, system._io,
             [int(b.spec.feedthrough) for b in system.blocks], system._order, system.input_slots,
             [len(system.blocks)]]
    return np.array([v for part in parts for v in part], dtype=np.int64)


class RuntimeKernels:
    """The kernels of one system on the run-time composition: the interpreter's functions (same names and
    signatures as a generated module's) and the system's sizes ``NX``, ``NY``, ``NW``."""

    def __init__(self, module, nx: int, ny: int, nw: int):
        self.module = module
        self.NX, self.NY, self.NW = nx, ny, nw
        for name in ("rhs", "evaluate", "outputs", "sample", "jacobian", "jacobian_into", "jacobian_fd"):
            setattr(self, name, getattr(module, name))


_CACHE: dict = {}


def runtime_kernels(system) -> RuntimeKernels:
    """The run-time composition's kernels for ``system`` (one line on a terminal when they are about to compile)."""
    key = (system.n_states, system.n_outputs, system.n_block_inputs)
    r = _CACHE.get(key)
    if r is None:
        module = interpreter()
        if not _CACHE and sys.stderr.isatty():
            from ..compile import numba_cached

            if not numba_cached(Path(module.__file__), "evaluate"):
                print("compiling the model kernels: the run-time composition of every block kind (once per install, "
                      "~30 s, then loaded from the disk cache for every model)", file=sys.stderr, flush=True)
        r = _CACHE[key] = RuntimeKernels(module, system.n_states, system.n_outputs,
                                         system.n_outputs + system.n_block_inputs)
    return r


# ------------------------------------------------------------------------------------------------- the source
_HEAD = '''"""Generated by swashplate.systems.runtime: the run-time composition of the package's block library; do not edit."""
import numpy as np
from swashplate.compile import njit
from swashplate.compile import exported_kernel
from swashplate.systems.jacobian import accumulate_product, copy_row
{imports}


@njit(inline="always")
def block_outputs(kind, t, x, u, p, y):
{outputs}


@njit(inline="always")
def block_rhs(kind, t, x, u, p, y, dx):
{rhs}


{differences}

@njit(cache=True)
def block_jacobian(kind, t, x, u, p, y, A, B, C, E, atol):
{jacobian}


# ---- the structure table in the tail of po: offsets of its parts
@njit(inline="always")
def _layout(po):
    nb = po[po.shape[0] - 1]
    t0 = nb + 1
    kind = t0 + 3
    xo = kind + nb
    yo = xo + nb + 1
    io = yo + nb + 1
    feed = io + nb + 1
    order = feed + nb
    src = order + nb
    return nb, po[t0], po[t0 + 1], po[t0 + 2], kind, xo, yo, io, feed, order, src


@njit(inline="always")
def _gather(k, u, po, w, ny, io, src):
    for j in range(po[io + k], po[io + k + 1]):
        s = po[src + j]
        w[ny + j] = w[s] if s >= 0 else u[-1 - s]


@njit(inline="always")
def _gather_rows(k, po, D, ny, io, src):
    """The chain rule's gather: each input's row of D = dw/dx is its source output's (external inputs: zero)."""
    for j in range(po[io + k], po[io + k + 1]):
        s = po[src + j]
        if s >= 0:
            copy_row(D, ny + j, s)


@exported_kernel
def outputs(t, x, u, p, po, w):
    nb, nx, ny, nw, kind, xo, yo, io, feed, order, src = _layout(po)
    for m in range(nb):  # blocks without feedthrough first: their output kernels do not read u
        k = po[order + m]
        if po[feed + k]:
            _gather(k, u, po, w, ny, io, src)
        block_outputs(po[kind + k], t, x[po[xo + k]:po[xo + k + 1]], w[ny + po[io + k]:ny + po[io + k + 1]],
                      p[po[k]:po[k + 1]], w[po[yo + k]:po[yo + k + 1]])
    for m in range(nb):  # then the inputs of those blocks, for their rhs
        k = po[order + m]
        if not po[feed + k]:
            _gather(k, u, po, w, ny, io, src)


@exported_kernel
def _derivatives(t, x, u, p, po, w, dx):
    nb, nx, ny, nw, kind, xo, yo, io, feed, order, src = _layout(po)
    for k in range(nb):
        x0, x1 = po[xo + k], po[xo + k + 1]
        if x1 > x0:
            block_rhs(po[kind + k], t, x[x0:x1], w[ny + po[io + k]:ny + po[io + k + 1]], p[po[k]:po[k + 1]],
                      w[po[yo + k]:po[yo + k + 1]], dx[x0:x1])


@exported_kernel
def evaluate(t, x, u, p, po, w, dx):
    outputs(t, x, u, p, po, w)
    _derivatives(t, x, u, p, po, w, dx)


@njit(cache=True)
def rhs(t, x, u, p, po):
    nb, nx, ny, nw, kind, xo, yo, io, feed, order, src = _layout(po)
    buf = np.empty(nx + nw)  # one allocation: dx, then the signal scratch
    dx = buf[:nx]
    w = buf[nx:]
    outputs(t, x, u, p, po, w)
    _derivatives(t, x, u, p, po, w, dx)
    return dx


{jacobian_fd}

@njit(cache=True)
def jacobian_into(t, x, u, p, po, w, have_w, J):
    """J = d rhs / dx by the chain rule through the connections (swashplate.systems.jacobian), in the generated
    module's order; w: the signal scratch, holding the outputs at (t, x) already if have_w."""
    nb, nx, ny, nw, kind, xo, yo, io, feed, order, src = _layout(po)
    a0 = po[nb]
    if not have_w:
        outputs(t, x, u, p, po, w)
    D = np.zeros((nw, nx))
    for i in range(nx):
        for j in range(nx):
            J[i, j] = 0.0
    # A and C are each block's own places in J and D (zero until the block writes them), B and E rows of the
    # zeroed scratch S (B kept for the last pass: the rows of J need the late gathers' rows of D). Views, as in the
    # generated module (the block kernels compiled once for both)
    sb = np.empty(nb + 1, dtype=np.int64)
    sb[0] = 0
    sc = 1
    for k in range(nb):
        sb[k + 1] = sb[k] + po[xo + k + 1] - po[xo + k] + po[yo + k + 1] - po[yo + k]
        sc = max(sc, po[io + k + 1] - po[io + k])
    S = np.zeros((sb[nb], sc))
    for m in range(nb):
        k = po[order + m]
        x0, x1 = po[xo + k], po[xo + k + 1]
        i0, i1 = ny + po[io + k], ny + po[io + k + 1]
        y0, y1 = po[yo + k], po[yo + k + 1]
        nxk, nuk = x1 - x0, i1 - i0
        fk = po[feed + k]
        if nxk == 0 and not fk:
            continue  # a source: its outputs depend on t alone, their rows of D stay zero
        if fk:
            _gather_rows(k, po, D, ny, io, src)
        r = sb[k]
        block_jacobian(po[kind + k], t, x[x0:x1], w[i0:i1], p[po[k]:po[k + 1]], w[y0:y1],
                       J[x0:x1, x0:x1], S[r:r + nxk, 0:nuk], D[y0:y1, x0:x1], S[r + nxk:r + nxk + y1 - y0, 0:nuk],
                       p[a0 + x0:a0 + x1])
        if fk and nuk:
            accumulate_product(D, y0, S[r + nxk:r + nxk + y1 - y0, 0:nuk], D, i0)
    for m in range(nb):
        k = po[order + m]
        if not po[feed + k]:
            _gather_rows(k, po, D, ny, io, src)
    for k in range(nb):
        x0, x1 = po[xo + k], po[xo + k + 1]
        nxk, nuk = x1 - x0, po[io + k + 1] - po[io + k]
        if nxk and nuk:
            accumulate_product(J, x0, S[sb[k]:sb[k] + nxk, 0:nuk], D, ny + po[io + k])

@njit(cache=True)
def jacobian(t, x, u, p, po):
    """d rhs / dx (jacobian_into, in a new array)."""
    nb, nx, ny, nw, kind, xo, yo, io, feed, order, src = _layout(po)
    J = np.empty((nx, nx))
    jacobian_into(t, x, u, p, po, np.empty(nw), False, J)
    return J


{sample}'''


def _source() -> str:
    from .codegen import kernel_imports
    from .jacobian import FD_TEMPLATE, JACOBIAN_FD_SOURCE, SAMPLE_TEMPLATE

    ref, imports = kernel_imports()

    outs, rhss, jacs = [], [], []
    for (fo, fr, fj), kid in _kinds().items():
        kw = "if" if kid == 0 else "elif"
        outs.append(f"    {kw} kind == {kid}:\n        {ref(fo, 'output_kernel')}(t, x, u, p, y)")
        if fr is not None:
            rhss.append(f"    {'if' if not rhss else 'elif'} kind == {kid}:\n        {ref(fr, 'rhs_kernel')}(t, x, u, p, y, dx)")
        call = (f"{ref(fj, 'jacobian_kernel')}(t, x, u, p, y, A, B, C, E)" if fj is not None
                else "block_differences(kind, t, x, u, p, y, A, B, C, E, atol)")
        jacs.append(f"    {kw} kind == {kid}:\n        {call}")
    differences = FD_TEMPLATE.format(
        fn="block_differences", kind="kind, ", name="a block kind without a Jacobian kernel", fo="block_outputs",
        rhs_p="\n        if nx:\n            block_rhs(kind, t, xx, uu, p, yp, fp)",
        rhs_m="\n        if nx:\n            block_rhs(kind, t, xx, uu, p, ym, fm)")
    sample = SAMPLE_TEMPLATE.format(sizes="nb, nx, ny, nw, kind, xo, yo, io, feed, order, src = _layout(po)")
    return _HEAD.format(imports="\n".join(imports), outputs="\n".join(outs),
                        rhs="\n".join(rhss) or "    pass", jacobian="\n".join(jacs), differences=differences.strip(),
                        sample=sample.strip(), jacobian_fd=JACOBIAN_FD_SOURCE.strip())


_MODULE = None


def interpreter():
    """The interpreter module (written and imported on first use in a process; numba compiles each function on
    its first call, or loads it from its disk cache)."""
    global _MODULE
    if _MODULE is not None:
        return _MODULE
    from ..compile import cache_dir, load_generated, text_digest

    src = _source()
    modname = f"_swashplate_runtime_{text_digest(src)}"
    if modname in sys.modules:
        _MODULE = sys.modules[modname]
        return _MODULE
    _MODULE = load_generated(cache_dir("systems") / f"{modname}.py", src)
    return _MODULE
