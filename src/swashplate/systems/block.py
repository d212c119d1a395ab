"""A block: the frozen description of one physical or control element, and its compiled kernels.

A :class:`Layout` declares, once, the element's **states** (name, SI unit, absolute tolerance), **inputs** (name,
unit, value when left unconnected), **outputs** (name, unit) and **parameters** (name, unit, where the value comes
from in a :class:`~swashplate.params.Parameters` set). From that layout come

* the index constants its kernels use (``X, U, Y, P = LAYOUT.indices()``: namedtuples of ints that numba folds
  into compile-time constants, so ``x[X.current]`` costs what ``x[0]`` costs and no slot is ever counted by hand);
* the packing of a parameter set into the block's vector ``p`` (:meth:`BlockSpec.pack`);
  parameters read straight from one section are declared together by :func:`from_section`, their units taken
  from the section's field metadata (``from_section("swash_plate", lever="lever_m")``);
* the qualified names of its signals once it is placed in a system (``"drive.current"``).

The layout and its kernels make a :class:`BlockSpec` (``LAYOUT.spec(output_kernel, rhs_kernel)``); a factory
function packs a parameter set into a :class:`Block` (a named instance).

The kernels have the python-control form (``nlsys(updfcn, outfcn)``), in place and compiled (numba ``@njit``):

    outputs(t, x, u, p, y)        y = h(t, x, u, p)
    rhs(t, x, u, p, y, dx)        dx = f(t, x, u, p); ``y`` holds this block's outputs at the same (t, x, u),
                                  computed just before, so shared terms need not be computed twice
    jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu)   optional: the four partial-derivative matrices (dense,
                                  zeroed by the caller); blocks without one are differentiated by central differences
                                  (the composed Jacobian: :mod:`swashplate.systems.jacobian`)

A block whose kernels never read ``t`` (or, for a source, whose signal is held between breakpoints) is
*autonomous* (:attr:`Block.autonomous`); a system of autonomous blocks has ``f_t = 0``, which the compiled
integrators then do not difference.

``x``, ``u``, ``y``, ``dx`` are views of the composed system's vectors, ``p`` the block's parameter vector (the
declared parameters first, then an optional variable-length tail: tables, signal samples). ``feedthrough`` says
whether ``outputs`` reads ``u``; the composition orders the output evaluations by it
(:mod:`swashplate.systems.compose`). A block without states has ``rhs=None``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections import namedtuple
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from ..params import SECTIONS

__all__ = ["Var", "Param", "from_section", "Layout", "BlockSpec", "Block", "block_output", "block_rates", "aliases",
           "kernels_read_time"]


@dataclass(frozen=True)
class Var:
    """A named slot: a state (with ``atol``, and ``lo``: the lowest value it can physically take, which a solve for
    a start state keeps to), an input (with ``default``: its value when unconnected) or an output. ``unit`` is SI
    (``"N*m"``, ``"rad/s"``, ``"1"`` for dimensionless)."""

    name: str
    unit: str
    atol: float = 0.0
    default: float = 0.0
    doc: str = ""
    lo: float = -math.inf


@dataclass(frozen=True)
class Param:
    """A parameter slot: ``source`` is a ``"section.field"`` path into the parameter set, or a function of the
    parameter set (derived values: designed gains, catalogue conversions), or None (set by the block's factory)."""

    name: str
    unit: str
    source: str | Callable | None = None
    doc: str = ""


def from_section(section: str, /, **fields: str) -> tuple[Param, ...]:
    """Parameters read from one section of the parameter set, ``name="field"`` each, in that order:
    ``from_section("swash_plate", lever="lever_m")`` is ``(Param("lever", "m", "swash_plate.lever_m"),)``.
    The unit is the field's own (its :func:`~swashplate.params._schema.spec` metadata; ``"-"`` becomes ``"1"``),
    so it is written once, in the section; an unknown section or field fails at import."""
    if section not in SECTIONS:
        raise ValueError(f"from_section: no parameter section {section!r}")
    units = {f.name: f.metadata.get("unit", "") for f in dataclasses.fields(SECTIONS[section])}
    out = []
    for name, fld in fields.items():
        if fld not in units:
            raise ValueError(f"from_section: section {section!r} has no field {fld!r} (for parameter {name!r})")
        out.append(Param(name, "1" if units[fld] in ("-", "") else units[fld], f"{section}.{fld}"))
    return tuple(out)


def _index(kind: str, names: tuple[str, ...]):
    if not names:
        return ()
    return namedtuple(kind, names)(*range(len(names)))


@dataclass(frozen=True)
class Layout:
    """The named slots of one kind of block: states, inputs, outputs, parameters (declared once)."""

    kind: str
    states: tuple[Var, ...] = ()
    inputs: tuple[Var, ...] = ()
    outputs: tuple[Var, ...] = ()
    params: tuple[Param, ...] = ()

    def __post_init__(self) -> None:
        for what in ("states", "inputs", "outputs", "params"):
            names = [v.name for v in getattr(self, what)]
            if len(set(names)) != len(names):
                raise ValueError(f"block {self.kind}: duplicate {what} names")

    @functools.cached_property
    def slot_index(self) -> dict[str, dict[str, int]]:
        """``{"states" | "inputs" | "outputs" | "params": {name: index}}`` (the systems' name look-ups)."""
        return {what: {v.name: i for i, v in enumerate(getattr(self, what))}
                for what in ("states", "inputs", "outputs", "params")}

    def indices(self):
        """``(X, U, Y, P)``: namedtuples of the state, input, output and parameter indices."""
        return tuple(
            _index(f"{self.kind}_{k}", tuple(v.name for v in getattr(self, what)))
            for k, what in (("X", "states"), ("U", "inputs"), ("Y", "outputs"), ("P", "params"))
        )

    def pack(self, params=None, **values) -> np.ndarray:
        """The declared parameters as a vector: ``values[name]`` if given, else from ``source``."""
        p = np.zeros(len(self.params))
        unknown = set(values) - {q.name for q in self.params}
        if unknown:
            raise ValueError(f"block {self.kind}: unknown parameters {sorted(unknown)}")
        for k, q in enumerate(self.params):
            if q.name in values:
                v = values[q.name]
            elif callable(q.source):
                v = q.source(params)
            elif isinstance(q.source, str):
                section, name = q.source.split(".", 1)
                v = getattr(getattr(params, section), name)
            else:
                raise ValueError(f"block {self.kind}: parameter {q.name!r} has no source and no value")
            p[k] = float(v)
        return p

    def spec(self, output_kernel: Callable, rhs_kernel: Callable | None = None, *, feedthrough: bool = True,
             doc: str = "", jacobian: Callable | None = None,
             autonomous: bool | Callable[[np.ndarray], bool] | None = None) -> BlockSpec:
        return BlockSpec(self, output_kernel, rhs_kernel, feedthrough, doc, jacobian, autonomous)


@dataclass(frozen=True)
class BlockSpec:
    """A layout with its compiled kernels (see the module docstring)."""

    layout: Layout
    output_kernel: Callable
    rhs_kernel: Callable | None = None
    feedthrough: bool = True
    doc: str = ""
    #: optional ``jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu)`` filling the zeroed dense ∂f/∂x, ∂f/∂u, ∂h/∂x,
    #: ∂h/∂u (:mod:`swashplate.systems.jacobian`); without it the composition differentiates the block locally
    jacobian_kernel: Callable | None = None
    #: whether the kernels' results stay the same as ``t`` changes between the system's breakpoints: None (the
    #: default) decides from the kernels' source (:func:`kernels_read_time`); a callable of the block's parameter
    #: vector decides per instance (a signal source: a held table is constant between its breakpoints, a sine is not)
    autonomous: bool | Callable[[np.ndarray], bool] | None = None

    def __post_init__(self) -> None:
        if bool(self.layout.states) != (self.rhs_kernel is not None):
            raise ValueError(f"block {self.layout.kind}: a block has an rhs kernel exactly when it has states")

    kind = property(lambda self: self.layout.kind)
    states = property(lambda self: self.layout.states)
    inputs = property(lambda self: self.layout.inputs)
    outputs = property(lambda self: self.layout.outputs)
    params = property(lambda self: self.layout.params)

    def pack(self, params=None, **values) -> np.ndarray:
        return self.layout.pack(params, **values)


@dataclass(frozen=True)
class Block:
    """One block placed in a system: its name, kind, parameter vector and initial state."""

    name: str
    spec: BlockSpec
    p: np.ndarray
    x0: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ConfigError(f"block name {self.name!r}: must be an identifier (letters, digits, _)")
        p = np.ascontiguousarray(self.p, dtype=float)
        if p.size < len(self.spec.params):
            raise ValueError(f"block {self.name}: parameter vector shorter than its {len(self.spec.params)} params")
        object.__setattr__(self, "p", p)
        x0 = np.zeros(len(self.spec.states)) if self.x0 is None else np.asarray(self.x0, dtype=float)
        if x0.shape != (len(self.spec.states),):
            raise ValueError(f"block {self.name}: x0 has shape {x0.shape}, expected ({len(self.spec.states)},)")
        object.__setattr__(self, "x0", x0)

    @property
    def autonomous(self) -> bool:
        """Whether this block's kernels give the same results at every ``t`` between the system's breakpoints
        (:attr:`BlockSpec.autonomous`)."""
        a = self.spec.autonomous
        if a is None:
            return not kernels_read_time(self.spec)
        return bool(a(self.p)) if callable(a) else bool(a)

    def param(self, name: str) -> float:
        return float(self.p[[q.name for q in self.spec.params].index(name)])

    def with_params(self, **values) -> Block:
        """The same block with some declared parameters replaced (by name)."""
        p = self.p.copy()
        names = [q.name for q in self.spec.params]
        for k, v in values.items():
            if k not in names:
                raise ValueError(f"block {self.name}: no parameter {k!r} (has {', '.join(names)})")
            p[names.index(k)] = float(v)
        return Block(self.name, self.spec, p, self.x0)

    def with_x0(self, **values) -> Block:
        x0 = self.x0.copy()
        names = [s.name for s in self.spec.states]
        for k, v in values.items():
            x0[names.index(k)] = float(v)
        return Block(self.name, self.spec, self.p, x0)


def kernels_read_time(spec: BlockSpec) -> bool:
    """Whether any kernel of ``spec`` reads its first argument ``t`` (passing it on to a function counts as
    reading it), from the kernels' Python source; True when a source cannot be read (the safe answer)."""
    return any(_reads_first_argument(fn) for fn in (spec.output_kernel, spec.rhs_kernel, spec.jacobian_kernel)
               if fn is not None)


@functools.cache
def _reads_first_argument(fn) -> bool:
    import ast
    import inspect
    import textwrap

    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(getattr(fn, "py_func", fn))))
    except (OSError, TypeError, SyntaxError):
        return True
    defs = [n for n in tree.body if isinstance(n, ast.FunctionDef)]
    if len(defs) != 1 or not defs[0].args.args:
        return True
    name = defs[0].args.args[0].arg
    return any(isinstance(n, ast.Name) and n.id == name for stmt in defs[0].body for n in ast.walk(stmt))


def block_output(block: Block, t: float, inputs: dict[str, float] | None = None, x=None) -> dict[str, float]:
    """One block's outputs at (t, x, u) by name, outside any system (inputs default to their declared defaults)."""
    sp = block.spec
    u = np.array([(inputs or {}).get(v.name, v.default) for v in sp.inputs], dtype=float)
    y = np.zeros(len(sp.outputs))
    xx = block.x0 if x is None else np.asarray(x, dtype=float)
    sp.output_kernel(float(t), xx, u, block.p, y)
    return {v.name: float(y[k]) for k, v in enumerate(sp.outputs)}


def block_rates(block: Block, t: float, inputs: dict[str, float] | None = None, x=None) -> np.ndarray:
    """One block's state derivatives at (t, x, u), outside any system (inputs default to their declared defaults;
    ``x`` to the block's ``x0``)."""
    sp = block.spec
    u = np.array([(inputs or {}).get(v.name, v.default) for v in sp.inputs], dtype=float)
    y = np.zeros(len(sp.outputs))
    xx = block.x0 if x is None else np.asarray(x, dtype=float)
    dx = np.zeros(len(sp.states))
    sp.output_kernel(float(t), xx, u, block.p, y)
    if sp.rhs_kernel is not None:
        sp.rhs_kernel(float(t), xx, u, block.p, y, dx)
    return dx


def aliases(**outputs: str) -> dict[str, tuple[str, float]]:
    """Trace names for block outputs taken as they are (scale 1): ``aliases(motor_current_a="drive.current")``
    is ``{"motor_current_a": ("drive.current", 1.0)}``, the ``name -> (output, scale)`` form systems publish."""
    return {name: (output, 1.0) for name, output in outputs.items()}
