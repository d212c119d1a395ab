"""The declaration of a circuit element: its TOML fields beside its block, and what follows from them.

Every element file of this package declares, once, the fields a ``[[circuit.elements]]`` table of its kind takes
(:class:`Field`: TOML name with its SI unit suffix, unit, one-line doc, source, default or required, hard range,
usual and plausible range, the block parameter or start state it sets) and wraps them with its block spec in an
:class:`Element`. From that declaration come, with no list written a second time:

* the block's parameters (:func:`block_params`: one :class:`~swashplate.systems.block.Param` per field that sets
  one, for the element's ``Layout``);
* the validation of a table (:meth:`Element.validate`: unknown or missing field, type, hard range, the usual and
  plausible ranges of :func:`~swashplate.params.ranges.check_value`, each a one-line
  :class:`~swashplate.errors.ConfigError` naming the element, the field and the fix);
* the mapping of a table onto the block's parameter vector (:meth:`Element.values`, :meth:`Element.block`) and its
  start states (a field with ``start``);
* what the circuit code needs to know without naming kinds (:mod:`swashplate.systems.models.circuit`): the ports, the
  inputs fed from other blocks (a charge pump's shaft speed), the conductance regularised in the steady-state
  solve, the pressure settings of the divergence guard, extra trace names.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ....errors import ConfigError
from ....params._schema import _check_number
from ....params.ranges import check_value
from ...block import Block, BlockSpec, Param

__all__ = ["REQUIRED", "Field", "Element", "block_params", "circuit_block", "a_kind"]


def a_kind(kind: str) -> str:
    """``"a check_valve"``, ``"an orifice"``: a kind with its article, for messages."""
    return f"{'an' if kind[0] in 'aeiou' else 'a'} {kind}"


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


#: The default of a field the table must give.
REQUIRED = _Required()


@dataclass(frozen=True)
class Field:
    """One field of an element's TOML table.

    ``default``: a number or boolean; a ``"section.field"`` path into the parameter set (read when the block is
    packed); ``None`` (optional, no value: an alternative of a derived parameter, or a start state left to the
    steady state); :data:`REQUIRED`. ``lo``/``hi`` (``lo_open``/``hi_open``) are the hard limits the schema refuses
    outside; ``ranges = (plausible_lo, usual_lo, usual_hi, plausible_hi)`` those of
    :mod:`swashplate.params.ranges` (outside the plausible one an error naming the likely unit slip, outside the
    usual one a warning). ``param``: the block parameter the value sets; ``start``: the block state it starts
    (the steady state keeps it). ``regularise``: the field is the element's conductance, put across it in the first
    steady-state solves (a closed valve has no gradient there); ``setting``: a pressure setting, one of those that
    scale the divergence guard.
    """

    name: str
    unit: str
    doc: str
    source: str = ""
    default: object = REQUIRED
    lo: float | None = 0.0
    lo_open: bool = False
    hi: float | None = None
    hi_open: bool = False
    ranges: tuple[float, float, float, float] | None = None
    boolean: bool = False
    param: str | None = None
    start: str | None = None
    regularise: bool = False
    setting: bool = False

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def check(self, where: str, value) -> float | bool:
        """The value of this field in a table at ``where`` (``"circuit.elements[2] (load)"``), validated."""
        label = f"{where}.{self.name}"
        if self.boolean:
            if not isinstance(value, bool):
                raise ConfigError(f"{label} = {value!r}: must be true or false")
            return value
        meta = {"unit": self.unit, "lo": self.lo, "hi": self.hi, "lo_open": self.lo_open, "hi_open": self.hi_open}
        value = _check_number(label, value, meta, want_int=False)
        if self.ranges is not None:
            check_value(self.name, value, self.unit, label=label, table={self.name: self.ranges})
        return value


def block_params(fields: tuple[Field, ...]) -> tuple[Param, ...]:
    """The block parameters the fields set (``Field.param``), in field order, for the element's ``Layout``."""
    return tuple(Param(f.param, "1" if f.boolean or f.unit in ("-", "") else f.unit, doc=f.doc)
                 for f in fields if f.param is not None)


def _default(f: Field, params):
    if isinstance(f.default, str):
        section, name = f.default.split(".", 1)
        return getattr(getattr(params, section), name)
    return f.default


@dataclass(frozen=True)
class Element:
    """A circuit element kind: its block and its TOML fields (module docstring).

    ``spec``: the block spec, or for a node that sums inflows a function of their number (``volume_spec(n)``).
    ``ports``: the element's ports (``()`` for a node). ``derive(table, params) -> {param: value}``: the block
    parameters that are not one field's value (an orifice's ``C_d A`` from one of three descriptions);
    ``rule(where, table)``: a check across fields (one-line :class:`ConfigError`). ``inputs_from``: block inputs
    fed from a signal of the pump's blocks (``("speed", "shaft.speed")``). ``traces``: ``(suffix, output)`` pairs
    published as ``<element>_<suffix>`` besides the flow (or, for a node, the pressure)."""

    kind: str
    doc: str
    fields: tuple[Field, ...]
    spec: BlockSpec | Callable[[int], BlockSpec]
    ports: tuple[str, ...] = ()
    node: bool = False
    derive: Callable[[dict, object], dict] | None = None
    rule: Callable[[str, dict], None] | None = None
    inputs_from: tuple[tuple[str, str], ...] = ()
    traces: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        names = [f.name for f in self.fields]
        if len(set(names)) != len(names) or {"name", "kind"} & set(names):
            raise ValueError(f"element {self.kind}: duplicate or reserved field names")
        if self.node == bool(self.ports):
            raise ValueError(f"element {self.kind}: a node has no ports, an element has some")

    @property
    def field_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fields)

    @property
    def sums_inflows(self) -> bool:
        """A node whose pressure is a state fed by the flows of the ports on it (a line volume)."""
        return callable(self.spec) and not isinstance(self.spec, BlockSpec)

    def block_spec(self, n_inflows: int = 0) -> BlockSpec:
        return self.spec(n_inflows) if self.sums_inflows else self.spec

    def validate(self, where: str, table: dict) -> dict:
        """The table's fields (``name``, ``kind`` and those given), checked: unknown, missing, type, ranges,
        the element's own rule. ``where``: ``"circuit.elements[k] (name)"``."""
        unknown = [key for key in table if key not in ("name", "kind", *self.field_names)]
        if unknown:
            raise ConfigError(f"{where}: unknown field {unknown[0]!r} for {a_kind(self.kind)}; allowed: "
                              f"{', '.join(self.field_names)}")
        out = {"name": table["name"], "kind": self.kind}
        for f in self.fields:
            if f.name in table:
                out[f.name] = f.check(where, table[f.name])
            elif f.required:
                raise ConfigError(f"{where}: {f.name} is missing; {a_kind(self.kind)} needs it ({f.doc}, {f.unit})")
        if self.rule is not None:
            self.rule(where, out)
        return out

    def values(self, table: dict, params) -> dict:
        """The block parameters of a (validated) table: each field's value or default, then ``derive``."""
        out = {}
        for f in self.fields:
            if f.param is None:
                continue
            v = table[f.name] if f.name in table else _default(f, params)
            out[f.param] = (1.0 if v else 0.0) if f.boolean else v
        if self.derive is not None:
            out.update(self.derive(table, params))
        return out

    def start(self, table: dict) -> dict[str, float]:
        """The start states the table sets (``{state: value}``, fields with ``start``)."""
        return {f.start: float(table[f.name]) for f in self.fields if f.start is not None and f.name in table}

    def regularised_conductance(self, table: dict) -> float | None:
        f = next((f for f in self.fields if f.regularise), None)
        return None if f is None else table[f.name]

    def settings(self, table: dict) -> list[float]:
        """The pressure settings of the table (fields with ``setting``; a default one counts as 0)."""
        return [table.get(f.name, 0.0) for f in self.fields if f.setting]

    def block(self, name: str, table: dict, params, n_inflows: int = 0) -> Block:
        """The element's block ``name`` with the table's parameters (start states at their default until the
        circuit's start sets them)."""
        spec = self.block_spec(n_inflows)
        return Block(name, spec, spec.layout.pack(params, **self.values(table, params)))


def circuit_block(name: str, spec: BlockSpec, params, x0=None, **values) -> Block:
    """A circuit block named ``name`` of ``spec`` with its parameters given by block name (and ``params``)."""
    return Block(name, spec, spec.layout.pack(params, **values), x0)
