"""Composition: blocks plus connections by name -> one system with one generated, compiled kernel.

    system = compose([command, position, speed, current, drive, chain, nut, plate],
                     [("position.speed_cmd", "speed.speed_cmd"), ("plate.angle", "position.angle"), ...])
    system.connection_table()        # who feeds whom, as text
    system.opened(["plate.angle -> position.angle"])   # the same system with a connection cut (loop breaking)

What comes out of the composition (never counted by hand): the state vector (the blocks' states in block order,
named ``"block.state"``), its units and absolute tolerances, the external inputs (every block input left
unconnected, named ``"block.input"``, with its declared default), every block output (``"block.output"``), the
parameter vector (the blocks' vectors end to end, with their offsets ``po`` passed at run time, so a new parameter
set or table length never recompiles), the structural sparsity of the Jacobian, and the kernels

    rhs(t, x, u, p, po) -> dx             the composed right-hand side (what the solver layer integrates)
    evaluate(t, x, u, p, po, w, dx)       in place: all outputs and inputs into ``w``, derivatives into ``dx``
    jacobian(t, x, u, p, po) -> J         d rhs/dx, chain rule over the blocks (:mod:`~swashplate.systems.jacobian`)
    jacobian_into(t, x, u, p, po, w, have_w, J)   the same in place; ``have_w``: ``w`` holds the outputs at (t, x)
    sample(ts, X, u, p, po) -> Y          every output at sampled states, shape (n_outputs, n_t)

Kernel source is generated from the composition (one straight-line function calling each block's compiled
kernels on slices), written to ``$SWASHPLATE_CACHE_DIR/systems`` (default ``~/.cache/swashplate/systems``) under
a name that hashes that source, and cached by numba under the dependency stamp of the module
(:mod:`swashplate.compile.cache`): the same composition in a new process loads instead of compiling, and an edit of a
block it uses recompiles it. Evaluation order: blocks without feedthrough give their outputs first
(from their states alone), then the feedthrough blocks in dependency order; a loop of feedthrough blocks is an
algebraic loop and is refused.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from ..compile import cache_dir, text_digest
from ..errors import ConfigError
from .block import Block
from .ode_system import to_ode_system  # noqa: F401  (re-exported: compose -> OdeSystem in one import)

__all__ = ["compose", "System", "parse_connections", "to_ode_system"]

def parse_connections(connections) -> list[tuple[str, str]]:
    """``[(source output, destination input)]`` from pairs, ``"a.y -> b.u"`` strings or a mapping
    ``{source: destination or [destinations]}``."""
    out: list[tuple[str, str]] = []
    if isinstance(connections, Mapping):
        for src, dst in connections.items():
            for d in [dst] if isinstance(dst, str) else dst:
                out.append((src, d))
        return out
    for c in connections:
        if isinstance(c, str):
            if "->" not in c:
                raise ConfigError(f"connection {c!r}: write 'block.output -> block.input'")
            a, b = (s.strip() for s in c.split("->", 1))
            out.append((a, b))
        else:
            a, b = c
            out.append((str(a), str(b)))
    return out


@dataclass(frozen=True)
class _Slot:
    block: int
    index: int




#: ``(name, ((block, id(spec)), ...), connections) -> (specs, structure)`` of the shapes this process composed: a
#: system of a known shape takes the structure (offsets, connections, output order) and the values derived from the
#: shape alone (:class:`_shape_property`) from here instead of deriving them again (a study, a sweep, every mechanism
#: run builds its shape anew; the oldest dropped beyond ``_SHAPES_MAX``; the entry holds the specs, so their ids
#: stay theirs)
_SHAPES: dict = {}
_SHAPES_MAX = 256
#: the attributes ``System.__init__`` derives from the shape
_STRUCTURE = ("_by_name", "_xo", "_yo", "_io", "n_states", "n_outputs", "n_block_inputs", "_source",
              "external_inputs", "_order", "_shape")


class _shape_property:
    """A value that follows from the system's shape alone (block names and specs, connections), computed once per
    shape for every system of that shape (kept in the shape's shared ``_shape`` dict); treat it as read-only."""

    def __init__(self, fn):
        self.fn = fn
        self.__doc__ = fn.__doc__

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, obj, cls=None):
        if obj is None:
            return self
        d = obj._shape
        try:
            return d[self.name]
        except KeyError:
            v = d[self.name] = self.fn(obj)
            return v


class System:
    """Blocks plus connections (see the module docstring). Build with :func:`compose`."""

    def __init__(self, blocks: list[Block], connections: list[tuple[str, str]], name: str = "system"):
        self.name = name
        self.blocks = tuple(blocks)
        self.connections = tuple(connections)
        key = (name, tuple((b.name, id(b.spec)) for b in self.blocks), tuple(tuple(c) for c in self.connections))
        hit = _SHAPES.get(key)
        if hit is not None:
            self.__dict__.update(hit[1])
            return
        self._shape = {}
        self._derive_structure(blocks, connections, name)
        _SHAPES[key] = (tuple(b.spec for b in self.blocks), {a: self.__dict__[a] for a in _STRUCTURE})
        while len(_SHAPES) > _SHAPES_MAX:
            _SHAPES.pop(next(iter(_SHAPES)))

    def _derive_structure(self, blocks, connections, name) -> None:
        names = [b.name for b in blocks]
        if len(set(names)) != len(names):
            raise ConfigError(f"system {name}: duplicate block names {sorted({n for n in names if names.count(n) > 1})}")
        self._by_name = {b.name: k for k, b in enumerate(blocks)}
        # --- offsets
        xo, yo, io = [0], [0], [0]
        for b in blocks:
            xo.append(xo[-1] + len(b.spec.states))
            yo.append(yo[-1] + len(b.spec.outputs))
            io.append(io[-1] + len(b.spec.inputs))
        self._xo, self._yo, self._io = xo, yo, io
        self.n_states, self.n_outputs, self.n_block_inputs = xo[-1], yo[-1], io[-1]
        # --- connections: destination input -> source output
        self._source: dict[tuple[int, int], tuple[int, int]] = {}
        for src, dst in connections:
            s = self._find(src, "outputs")
            d = self._find(dst, "inputs")
            if d in self._source:
                raise ConfigError(f"system {name}: input {dst} connected twice")
            self._source[d] = s
        self.external_inputs = tuple(
            (k, j) for k, b in enumerate(blocks) for j in range(len(b.spec.inputs)) if (k, j) not in self._source
        )
        self._order = self._output_order()

    # ---------------------------------------------------------------------------------------------- naming
    def _find(self, qname: str, what: str) -> tuple[int, int]:
        blk, _, var = qname.partition(".")
        if blk not in self._by_name:
            raise ConfigError(f"{qname}: no block {blk!r} in system {self.name} (blocks: {', '.join(self._by_name)})")
        k = self._by_name[blk]
        index = self.blocks[k].spec.layout.slot_index[what]
        if var not in index:
            raise ConfigError(f"{qname}: block {blk} ({self.blocks[k].spec.kind}) has no {what[:-1]} {var!r} "
                              f"({what}: {', '.join(index) or 'none'})")
        return k, index[var]

    def block(self, name: str) -> Block:
        return self.blocks[self._by_name[name]]

    @_shape_property
    def state_names(self) -> tuple[str, ...]:
        return tuple(f"{b.name}.{v.name}" for b in self.blocks for v in b.spec.states)

    @_shape_property
    def state_units(self) -> tuple[str, ...]:
        return tuple(v.unit for b in self.blocks for v in b.spec.states)

    @_shape_property
    def atol(self) -> np.ndarray:
        a = np.array([v.atol for b in self.blocks for v in b.spec.states], dtype=float)
        a.flags.writeable = False  # shared by every system of the shape
        return a

    @_shape_property
    def output_names(self) -> tuple[str, ...]:
        return tuple(f"{b.name}.{v.name}" for b in self.blocks for v in b.spec.outputs)

    @_shape_property
    def output_units(self) -> dict[str, str]:
        return {f"{b.name}.{v.name}": v.unit for b in self.blocks for v in b.spec.outputs}

    @_shape_property
    def input_names(self) -> tuple[str, ...]:
        return tuple(f"{self.blocks[k].name}.{self.blocks[k].spec.inputs[j].name}" for k, j in self.external_inputs)

    @property
    def u0(self) -> np.ndarray:
        """The external inputs' declared defaults."""
        return np.array([self.blocks[k].spec.inputs[j].default for k, j in self.external_inputs], dtype=float)

    @property
    def x0(self) -> np.ndarray:
        return np.concatenate([b.x0 for b in self.blocks]) if self.blocks else np.zeros(0)

    @property
    def p(self) -> np.ndarray:
        """The blocks' parameter vectors end to end, then the states' absolute tolerances (read by the run-time
        composition's block-local differences, :mod:`~swashplate.systems.runtime`)."""
        return np.concatenate([b.p for b in self.blocks] + [self.atol])

    @property
    def po(self) -> np.ndarray:
        """The offsets of the blocks' parameter vectors in ``p`` (``n_blocks + 1``), then the structure table of
        the run-time composition (:func:`~swashplate.systems.runtime.structure_table`)."""
        sizes = tuple(b.p.size for b in self.blocks)
        po = self._shape.get(("po", sizes))
        if po is None:
            po = self._shape[("po", sizes)] = np.concatenate([np.cumsum((0,) + sizes), self._structure]).astype(np.int64)
        return po.copy()  # the caller's own (the kernels take it writeable)

    @_shape_property
    def input_slots(self) -> tuple[int, ...]:
        """Where each block input (blocks in order, their inputs in order) takes its value: the signal slot ``w[s]``
        of the output feeding it (``s >= 0``), or the external input ``u[-1 - s]`` (the generated modules' gathers
        and the run-time composition's table)."""
        ext = {slot: m for m, slot in enumerate(self.external_inputs)}
        out = []
        for k, b in enumerate(self.blocks):
            for j in range(len(b.spec.inputs)):
                s = self._source.get((k, j))
                out.append(-1 - ext[(k, j)] if s is None else self._yo[s[0]] + s[1])
        return tuple(out)

    @_shape_property
    def _kinds(self) -> list[int] | None:
        from .runtime import kind_ids

        return kind_ids(self.blocks)

    @_shape_property
    def _structure(self) -> np.ndarray:
        from .runtime import structure_table

        return structure_table(self, self._kinds or [-1] * len(self.blocks))

    @property
    def runtime(self) -> bool:
        """Whether every block kind of the system is in the package's library (it can run on the run-time
        composition, :mod:`~swashplate.systems.runtime`)."""
        return self._kinds is not None

    @property
    def args(self) -> tuple:
        """The kernels' arguments after ``(t, x)``: ``(u, p, po)`` with the inputs at their defaults."""
        return (self.u0, self.p, self.po)

    @property
    def autonomous(self) -> bool:
        """Whether the composed right-hand side is the same at every ``t`` between the breakpoints: every block is
        (:attr:`~swashplate.systems.block.Block.autonomous`), so ``f_t = 0``."""
        fixed, per_instance = self._autonomy
        return fixed and all(self.blocks[k].autonomous for k in per_instance)

    @_shape_property
    def _autonomy(self) -> tuple[bool, tuple[int, ...]]:
        """``(every block whose autonomy its spec fixes is autonomous, the blocks that decide from their parameters)``."""
        per_instance = tuple(k for k, b in enumerate(self.blocks) if callable(b.spec.autonomous))
        fixed = all(b.autonomous for k, b in enumerate(self.blocks) if k not in per_instance)
        return fixed, per_instance

    def state_index(self, qname: str) -> int:
        k, j = self._find(qname, "states")
        return self._xo[k] + j

    def output_index(self, qname: str) -> int:
        k, j = self._find(qname, "outputs")
        return self._yo[k] + j

    def input_index(self, qname: str) -> int:
        """Index of an external (unconnected) input in ``u``."""
        slot = self._find(qname, "inputs")
        if slot in self._source:
            raise ConfigError(f"{qname}: connected inside the system; open its connection to drive it from outside")
        return self.external_inputs.index(slot)

    def connection_table(self) -> str:
        """Who feeds whom, one line per block input (unconnected inputs say ``<external>``)."""
        rows = []
        for k, b in enumerate(self.blocks):
            for j, v in enumerate(b.spec.inputs):
                src = self._source.get((k, j))
                s = "<external>" if src is None else f"{self.blocks[src[0]].name}.{self.blocks[src[0]].spec.outputs[src[1]].name}"
                rows.append(f"{s:>34} -> {b.name}.{v.name} [{v.unit}]")
        return "\n".join(rows)

    # ---------------------------------------------------------------------------------------------- variants
    def opened(self, cut: Iterable[str]) -> System:
        """The same blocks with the named connections removed (``"a.y -> b.u"`` or just the input ``"b.u"``): the
        cut inputs become external inputs (loop breaking for margins, or driving an input from outside)."""
        cut = list(cut)
        drop = set()
        for c in cut:
            dst = c.split("->", 1)[1].strip() if "->" in c else c.strip()
            slot = self._find(dst, "inputs")
            if slot not in self._source:
                raise ConfigError(f"{c}: not a connection of system {self.name}")
            if "->" in c:
                src = self._find(c.split("->", 1)[0].strip(), "outputs")
                if self._source[slot] != src:
                    raise ConfigError(f"{c}: {dst} is fed by another output")
            drop.add(slot)
        keep = [(s, d) for s, d in self.connections if self._find(d, "inputs") not in drop]
        return System(list(self.blocks), keep, self.name)

    def replaced(self, block: Block) -> System:
        """The system with the block of the same name swapped for ``block`` (another friction law, controller)."""
        if block.name not in self._by_name:
            raise ConfigError(f"block {block.name}: not in system {self.name}")
        blocks = list(self.blocks)
        blocks[self._by_name[block.name]] = block
        return System(blocks, list(self.connections), self.name)

    def with_params(self, values: Mapping[str, float]) -> System:
        """The system with some parameters replaced by name, ``{"block.param": value}`` (no recompilation)."""
        blocks = list(self.blocks)
        for q, v in values.items():
            blk, _, par = q.partition(".")
            if blk not in self._by_name:
                raise ConfigError(f"{q}: no block {blk!r} in system {self.name}")
            k = self._by_name[blk]
            blocks[k] = blocks[k].with_params(**{par: v})
        return self._same_shape(blocks)

    def with_x0(self, values: Mapping[str, float]) -> System:
        blocks = list(self.blocks)
        for q, v in values.items():
            blk, _, st = q.partition(".")
            k = self._by_name[blk]
            blocks[k] = blocks[k].with_x0(**{st: v})
        return self._same_shape(blocks)

    def _same_shape(self, blocks: list[Block]) -> System:
        """This system with ``blocks`` in place of its own: the same names and specs, other parameter vectors or
        initial states. Everything that follows from the shape alone (offsets, connections, output order, names,
        units, tolerances, the kernels) is this system's, not derived again; ``x0``, ``p``, ``po`` and ``autonomous`` are read from the new blocks."""
        if any(a.name != b.name or a.spec is not b.spec for a, b in zip(self.blocks, blocks, strict=True)):
            raise ValueError(f"system {self.name}: _same_shape needs the same block names and specs")
        new = object.__new__(System)
        new.__dict__.update(self.__dict__)
        new.blocks = tuple(blocks)
        return new

    # ---------------------------------------------------------------------------------------------- structure
    def _output_order(self) -> list[int]:
        order: list[int] = [k for k, b in enumerate(self.blocks) if not b.spec.feedthrough]
        state = {k: 2 for k in order}  # 0 new, 1 visiting, 2 done

        def visit(k, path):
            if state.get(k) == 2:
                return
            if state.get(k) == 1:
                loop = " -> ".join(self.blocks[i].name for i in path[path.index(k):] + [k])
                raise ConfigError(f"system {self.name}: algebraic loop through feedthrough blocks {loop}")
            state[k] = 1
            for j in range(len(self.blocks[k].spec.inputs)):
                src = self._source.get((k, j))
                if src is not None:
                    visit(src[0], path + [k])
            state[k] = 2
            order.append(k)

        for k in range(len(self.blocks)):
            visit(k, [])
        return order

    def _reach(self) -> Callable[[int], set[int]]:
        """``states_of(k)``: the states block ``k``'s outputs depend on (its own; through its inputs, transitively,
        if it is a feedthrough block)."""
        reach: dict[int, set[int]] = {}

        def states_of(k) -> set[int]:
            if k in reach:
                return reach[k]
            s = set(range(self._xo[k], self._xo[k + 1]))
            if self.blocks[k].spec.feedthrough:
                for j in range(len(self.blocks[k].spec.inputs)):
                    src = self._source.get((k, j))
                    if src is not None:
                        s |= states_of(src[0])
            reach[k] = s
            return s

        return states_of

    def input_columns(self) -> list[list[int]]:
        """For each block, the sorted states its connected inputs depend on: the columns where the rows of
        ``dw/dx`` of its inputs can be nonzero (the generated Jacobian works on those alone)."""
        states_of = self._reach()
        out = []
        for k, b in enumerate(self.blocks):
            cols: set[int] = set()
            for j in range(len(b.spec.inputs)):
                src = self._source.get((k, j))
                if src is not None:
                    cols |= states_of(src[0])
            out.append(sorted(cols))
        return out

    def jacobian_sparsity(self) -> np.ndarray:
        """Structural pattern of ``∂f/∂x`` (bool, n x n): a block's derivatives depend on its own states and on
        the states reaching its inputs (through feedthrough blocks' inputs, transitively)."""
        pat = np.zeros((self.n_states, self.n_states), dtype=bool)
        for k, (b, cols) in enumerate(zip(self.blocks, self.input_columns(), strict=True)):
            if b.spec.states:
                pat[self._xo[k]:self._xo[k + 1], sorted(set(cols) | set(range(self._xo[k], self._xo[k + 1])))] = True
        return pat

    @cached_property
    def kernels(self):
        """The kernels (attributes ``rhs``, ``evaluate``, ``outputs``, ``sample``, ``jacobian``, ``jacobian_into``,
        ``jacobian_fd``, ``NX``, ``NY``, ``NW``): the run-time composition's or the module generated for this shape, as
        ``SWASHPLATE_KERNELS`` says (:func:`~swashplate.systems.codegen.select_kernels`; the same numbers either
        way)."""
        from .codegen import select_kernels

        return select_kernels(self)

    @_shape_property
    def _generated_source(self) -> tuple[str, str]:
        """``(digest, source)`` of the shape's generated module: it follows from the block names, their specs and the
        connections, so a process that builds the same shape again (a study, a sweep) writes and hashes it once."""
        from .codegen import shape_source

        src = shape_source(self)
        return text_digest(src), src

    @cached_property
    def _generated(self) -> tuple[Path, str]:
        digest, src = self._generated_source
        return cache_dir("systems") / f"_swashplate_system_{digest}.py", src

    def _generated_path(self) -> Path:
        return self._generated[0]

    @cached_property
    def generated_kernels(self):
        """The module generated for this system's shape (compiled in this process on first use where numba's disk
        cache does not hold it)."""
        from .codegen import load_shape_module

        return load_shape_module(self)

    # ---------------------------------------------------------------------------------------------- evaluation
    def _u(self, u) -> np.ndarray:
        if u is None:
            return self.u0
        if isinstance(u, Mapping):
            v = self.u0.copy()
            for q, val in u.items():
                v[self.input_index(q)] = float(val)
            return v
        return np.ascontiguousarray(u, dtype=float)

    def f(self, t: float, x, u=None) -> np.ndarray:
        """dx/dt at (t, x) with external inputs ``u`` (vector, ``{"block.input": value}`` or None: defaults)."""
        return self.kernels.rhs(float(t), np.ascontiguousarray(x, dtype=float), self._u(u), self.p, self.po)

    def h(self, t: float, x, u=None) -> np.ndarray:
        """Every output at (t, x, u), in :attr:`output_names` order."""
        return self.sample(np.array([float(t)]), np.asarray(x, dtype=float).reshape(-1, 1), u)[:, 0]

    def sample(self, ts, xs, u=None) -> np.ndarray:
        return self.kernels.sample(np.ascontiguousarray(ts, dtype=float), np.ascontiguousarray(xs, dtype=float),
                                   self._u(u), self.p, self.po)


def compose(blocks: list[Block], connections=(), name: str = "system") -> System:
    """A :class:`System` from blocks and connections (pairs, ``"a.y -> b.u"`` strings or a mapping)."""
    return System(list(blocks), parse_connections(connections), name)
