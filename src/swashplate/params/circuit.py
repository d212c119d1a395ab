"""The pump's circuit as a list of named elements and connections (``[circuit]``, ``kind = "elements"``).

A circuit is made of **nodes** (``volume``: a line volume with the fluid's bulk modulus; ``tank``: a constant
pressure) and **elements** whose ports join nodes (``laminar_orifice``, ``orifice``, ``check_valve``,
``relief_valve``, ``charge_pump``, ``flushing_valve``); the pump's ports ``pump.A`` and ``pump.B`` join nodes
like any element port. In TOML::

    [circuit]
    kind = "elements"
    connections = ["pump.A -> hp", "pump.B -> lp", "load.a -> hp", "load.b -> tank", "feed.a -> tank", "feed.b -> lp"]
    [[circuit.elements]]
    name = "hp"
    kind = "volume"
    volume_m3 = 1.0e-3
    [[circuit.elements]]
    name = "load"
    kind = "orifice"
    kv_m3_s_per_sqrt_pa = 1.68e-7
    ...

A connection ``"ELEMENT.PORT -> NODE"`` puts a port on a node; flow through an element is positive from its
port ``a`` to its port ``b``. Every port must be on exactly one node and every node must carry a port. The
element laws are in :mod:`swashplate.systems.blocks.circuit_elements`. ``kind = "closed"`` and ``"open"`` are
presets: :func:`preset_elements` gives their element lists (built from the other ``[circuit]`` fields), so the
two kinds of description make the same blocks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ConfigError
from ._schema import _check_number
from .ranges import ELEMENT_RANGES, check_value

__all__ = ["ELEMENT_KINDS", "NODE_KINDS", "Network", "parse_elements", "parse_connections", "network",
           "preset_elements", "element_ports"]

#: Kinds that are nodes (carry a pressure) rather than elements between nodes.
NODE_KINDS = ("volume", "tank")


@dataclass(frozen=True)
class _Field:
    unit: str
    doc: str
    lo: float | None = 0.0
    lo_open: bool = False
    hi: float | None = None
    default: float | bool | None = None  # None: required (unless the kind's rule says otherwise)
    boolean: bool = False


@dataclass(frozen=True)
class _Kind:
    doc: str
    ports: tuple[str, ...]
    fields: dict


_POS = {"lo": 0.0, "lo_open": True}
ELEMENT_KINDS: dict[str, _Kind] = {
    "tank": _Kind("constant-pressure tank (a node)", (), {
        "pressure_pa": _Field("Pa", "tank pressure"),
    }),
    "volume": _Kind("line volume V (a node): (V/K(p)) dp/dt = sum of inflows", (), {
        "volume_m3": _Field("m^3", "volume", **_POS),
        "initial_pressure_pa": _Field("Pa", "start pressure (default: the circuit's steady state)", default=math.nan),
    }),
    "laminar_orifice": _Kind("q = G (p_a - p_b)", ("a", "b"), {
        "conductance_m3_s_per_pa": _Field("m^3/(s*Pa)", "conductance G", **_POS),
    }),
    "orifice": _Kind("turbulent: q = K_v sqrt|p_a - p_b|, K_v = C_d A sqrt(2/rho) (give kv, cd_area or area + C_d)",
                     ("a", "b"), {
        "kv_m3_s_per_sqrt_pa": _Field("m^3/(s*Pa^0.5)", "flow coefficient K_v", **_POS, default=math.nan),
        "cd_area_m2": _Field("m^2", "C_d A", **_POS, default=math.nan),
        "area_m2": _Field("m^2", "area A (with discharge_coefficient)", **_POS, default=math.nan),
        "discharge_coefficient": _Field("-", "C_d (with area_m2)", **_POS, hi=1.0, default=math.nan),
        "transition_pa": _Field("Pa", "square root regularised (laminar) below this drop (default fluid.orifice_transition_pa)",
                                **_POS, default=math.nan),
    }),
    "check_valve": _Kind("q = G r(p_a - p_b - p_crack): zero when closed, opens over circuit.valve_smoothing_pa",
                         ("a", "b"), {
        "gain_m3_s_per_pa": _Field("m^3/(s*Pa)", "pressure-flow gradient G", **_POS),
        "cracking_pa": _Field("Pa", "cracking pressure", default=0.0),
    }),
    "relief_valve": _Kind("q = G r(p_a - p_b - p_set): zero when closed, opens over circuit.valve_smoothing_pa",
                          ("a", "b"), {
        "setting_pa": _Field("Pa", "cracking pressure difference a -> b", **_POS),
        "gain_m3_s_per_pa": _Field("m^3/(s*Pa)", "pressure-flow gradient G", **_POS),
        "bidirectional": _Field("-", "relieves b -> a too (a pair of cross-port reliefs)", default=False, boolean=True),
    }),
    "charge_pump": _Kind("fixed displacement on the shaft: q = D omega / 2 pi from a (inlet) to b", ("a", "b"), {
        "displacement_m3_per_rev": _Field("m^3", "displacement D per revolution", **_POS),
    }),
    "flushing_valve": _Kind("shuttle: the lower of lines a, b to out through G, shifted over shift_pa", ("a", "b", "out"), {
        "conductance_m3_s_per_pa": _Field("m^3/(s*Pa)", "conductance G of the open shuttle", **_POS),
        "shift_pa": _Field("Pa", "line pressure difference at which the shuttle is fully open", **_POS),
    }),
}

#: Names an element may not take (the pump's own block names).
RESERVED = ("pump", "shaft", "swash", "volumes")


def element_ports(kind: str) -> tuple[str, ...]:
    return ELEMENT_KINDS[kind].ports


def _where(k: int, el) -> str:
    name = el.get("name") if isinstance(el, dict) else None
    return f"circuit.elements[{k}]" + (f" ({name})" if isinstance(name, str) else "")


def _number(where: str, key: str, value, f: _Field) -> float | bool:
    if f.boolean:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}.{key} = {value!r}: must be true or false")
        return value
    meta = {"unit": f.unit, "lo": f.lo, "hi": f.hi, "lo_open": f.lo_open, "hi_open": False}
    value = _check_number(f"{where}.{key}", value, meta, want_int=False)
    check_value(key, value, f.unit, label=f"{where}.{key}", table=ELEMENT_RANGES)
    return value


def _element(k: int, el) -> dict:
    where = _where(k, el)
    if not isinstance(el, dict):
        raise ConfigError(f"{where}: must be a table (name = ..., kind = ..., parameters)")
    name, kind = el.get("name"), el.get("kind")
    if not isinstance(name, str) or not name.isidentifier():
        raise ConfigError(f"{where}: name = {name!r}: give each element a name of letters, digits and _")
    if name in RESERVED:
        raise ConfigError(f"{where}: name {name!r} is reserved (the pump's blocks: {', '.join(RESERVED)}); rename it")
    if kind not in ELEMENT_KINDS:
        raise ConfigError(f"{where}: unknown kind {kind!r}; allowed: {', '.join(ELEMENT_KINDS)}")
    spec = ELEMENT_KINDS[kind]
    unknown = [key for key in el if key not in ("name", "kind", *spec.fields)]
    if unknown:
        raise ConfigError(f"{where}: unknown field {unknown[0]!r} for a {kind}; allowed: {', '.join(spec.fields)}")
    out = {"name": name, "kind": kind}
    for key, f in spec.fields.items():
        if key in el:
            out[key] = _number(where, key, el[key], f)
        elif f.default is None:
            raise ConfigError(f"{where}: {key} is missing; a {kind} needs it ({f.doc}, {f.unit})")
    if kind == "orifice":
        given = [g for g in (("kv_m3_s_per_sqrt_pa",), ("cd_area_m2",), ("area_m2", "discharge_coefficient"))
                 if any(key in out for key in g)]
        if len(given) != 1 or not all(key in out for key in given[0]):
            raise ConfigError(f"{where}: an orifice needs exactly one of kv_m3_s_per_sqrt_pa, cd_area_m2, or "
                              "area_m2 with discharge_coefficient")
    return out


def parse_elements(where: str, value) -> tuple[dict, ...]:
    """``circuit.elements``: a list of tables, each validated (kind, fields, units, ranges)."""
    if not isinstance(value, list | tuple):
        raise ConfigError(f"{where} = {value!r}: must be a list of tables ([[circuit.elements]])")
    out = tuple(_element(k, el) for k, el in enumerate(value))
    names = [e["name"] for e in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(f"{where}: element name {dup[0]!r} is used twice; names must be unique")
    return out


def _split(k: int, text) -> tuple[str, str, str]:
    where = f"circuit.connections[{k}]"
    if not isinstance(text, str) or text.count("->") != 1:
        raise ConfigError(f"{where} = {text!r}: write 'ELEMENT.PORT -> NODE' (e.g. 'pump.A -> hp_line')")
    port, node = (s.strip() for s in text.split("->"))
    elem, dot, pname = port.partition(".")
    if not dot or not elem or not pname or not node.isidentifier():
        raise ConfigError(f"{where} = {text!r}: write 'ELEMENT.PORT -> NODE' (e.g. 'pump.A -> hp_line')")
    return elem, pname, node


def parse_connections(where: str, value) -> tuple[str, ...]:
    """``circuit.connections``: strings ``"ELEMENT.PORT -> NODE"`` (checked against the elements by
    :func:`network`)."""
    if not isinstance(value, list | tuple):
        raise ConfigError(f"{where} = {value!r}: must be a list of strings 'ELEMENT.PORT -> NODE'")
    for k, c in enumerate(value):
        _split(k, c)
    return tuple(value)


@dataclass(frozen=True)
class Network:
    """A validated circuit: its elements (TOML shape, in order) and, for every port ``(element, port)`` (the
    pump's as ``("pump", "A")``), the node it is on, in the order of the connections."""

    elements: tuple[dict, ...]
    links: tuple[tuple[tuple[str, str], str], ...]

    def element(self, name: str) -> dict:
        return next(e for e in self.elements if e["name"] == name)

    def node_of(self, elem: str, port: str) -> str:
        return dict(self.links)[(elem, port)]

    def nodes(self) -> tuple[dict, ...]:
        return tuple(e for e in self.elements if e["kind"] in NODE_KINDS)

    def branches(self) -> tuple[dict, ...]:
        return tuple(e for e in self.elements if e["kind"] not in NODE_KINDS)


def network(elements: tuple[dict, ...], connections: tuple[str, ...]) -> Network:
    """Check the connections against the elements and return the :class:`Network` (one-line errors: unknown
    element or port, a node used as a port, a port connected twice, a dangling port, an unused node)."""
    by_name = {e["name"]: e for e in elements}
    links: dict[tuple[str, str], str] = {}
    for k, text in enumerate(connections):
        where = f"circuit.connections[{k}] = {text!r}"
        elem, port, node = _split(k, text)
        if elem == "pump":
            if port not in ("A", "B"):
                raise ConfigError(f"{where}: the pump's ports are pump.A and pump.B")
        elif elem not in by_name:
            raise ConfigError(f"{where}: no element {elem!r} (elements: {', '.join(by_name) or 'none'}; and pump)")
        elif by_name[elem]["kind"] in NODE_KINDS:
            raise ConfigError(f"{where}: {elem} is a {by_name[elem]['kind']} (a node); write the element's port first, "
                              f"e.g. 'orifice.a -> {elem}'")
        elif port not in element_ports(by_name[elem]["kind"]):
            kind = by_name[elem]["kind"]
            raise ConfigError(f"{where}: a {kind} has no port {port!r} (ports: {', '.join(element_ports(kind))})")
        if node not in by_name or by_name[node]["kind"] not in NODE_KINDS:
            nodes = [e["name"] for e in elements if e["kind"] in NODE_KINDS]
            raise ConfigError(f"{where}: {node!r} is not a node; a port joins a volume or a tank "
                              f"(nodes: {', '.join(nodes) or 'none'})")
        if (elem, port) in links:
            raise ConfigError(f"{where}: port {elem}.{port} is already on {links[(elem, port)]}; a port joins one node")
        links[(elem, port)] = node
    wanted = [("pump", "A"), ("pump", "B")] + [(e["name"], p) for e in elements if e["kind"] not in NODE_KINDS
                                               for p in element_ports(e["kind"])]
    for elem, port in wanted:
        if (elem, port) not in links:
            raise ConfigError(f"circuit.connections: port {elem}.{port} is dangling; add '{elem}.{port} -> NODE'")
    used = set(links.values())
    for e in elements:
        if e["kind"] in NODE_KINDS and e["name"] not in used:
            raise ConfigError(f"circuit.elements: {e['kind']} {e['name']!r} is connected to nothing; connect a port "
                              "to it or remove it")
    return Network(tuple(elements), tuple(links.items()))


def preset_elements(ci, *, load_cd_area: float, load_setting: float, density: float,
                    transition: float) -> tuple[tuple[dict, ...], tuple[str, ...]]:
    """The element list and connections of the preset ``ci.kind`` (``"closed"`` or ``"open"``).

    closed: lines A and B (``line_volume_m3`` each), the load between them (an orifice of ``C_d A =
    load_cd_area`` or, ``load_kind = "relief"``, a loading valve of setting ``load_setting`` both ways), the
    cross-port relief (``relief_pressure_pa - charge_pressure_pa`` both ways), make-up check valves from the
    charge supply (a tank at ``charge_pressure_pa``: it feeds the low line and takes nothing back).
    open: suction tank (``charge_pressure_pa``) -> laminar ``suction_conductance`` -> line B; line A ->
    laminar ``line_conductance`` -> node C -> turbulent load ``K_v = load_flow_coefficient`` -> tank at 0 Pa.
    The order of the connections is the order of each node's flow sum (kept from the former single-block
    circuits, so the presets give the same numbers).
    """
    vol = ci.line_volume_m3
    if ci.kind == "open":
        cda = ci.load_flow_coefficient_m3_s_per_sqrt_pa / math.sqrt(2.0 / density)  # K_v = C_d A sqrt(2/rho)
        elements = (
            {"name": "line_a", "kind": "volume", "volume_m3": vol},
            {"name": "line_b", "kind": "volume", "volume_m3": vol},
            {"name": "node_c", "kind": "volume", "volume_m3": vol},
            {"name": "suction_tank", "kind": "tank", "pressure_pa": ci.charge_pressure_pa},
            {"name": "return_tank", "kind": "tank", "pressure_pa": 0.0},
            {"name": "suction", "kind": "laminar_orifice", "conductance_m3_s_per_pa": ci.suction_conductance_m3_s_per_pa},
            {"name": "line", "kind": "laminar_orifice", "conductance_m3_s_per_pa": ci.line_conductance_m3_s_per_pa},
            {"name": "load", "kind": "orifice", "cd_area_m2": cda, "transition_pa": transition},
        )
        connections = ("pump.A -> line_a", "pump.B -> line_b", "suction.a -> suction_tank", "suction.b -> line_b",
                       "line.a -> line_a", "line.b -> node_c", "load.a -> node_c", "load.b -> return_tank")
        return elements, connections
    if ci.load_kind == "orifice":
        load = {"name": "load", "kind": "orifice", "cd_area_m2": load_cd_area, "transition_pa": transition}
    else:
        load = {"name": "load", "kind": "relief_valve", "setting_pa": load_setting,
                "gain_m3_s_per_pa": ci.load_valve_gain_m3_s_per_pa, "bidirectional": True}
    elements = (
        {"name": "line_a", "kind": "volume", "volume_m3": vol},
        {"name": "line_b", "kind": "volume", "volume_m3": vol},
        {"name": "charge", "kind": "tank", "pressure_pa": ci.charge_pressure_pa},
        load,
        {"name": "relief", "kind": "relief_valve", "setting_pa": ci.relief_pressure_pa - ci.charge_pressure_pa,
         "gain_m3_s_per_pa": ci.relief_gain_m3_s_per_pa, "bidirectional": True},
        {"name": "check_a", "kind": "check_valve", "gain_m3_s_per_pa": ci.check_valve_gain_m3_s_per_pa},
        {"name": "check_b", "kind": "check_valve", "gain_m3_s_per_pa": ci.check_valve_gain_m3_s_per_pa},
    )
    connections = ("pump.A -> line_a", "pump.B -> line_b", "load.a -> line_a", "load.b -> line_b",
                   "relief.a -> line_a", "relief.b -> line_b", "check_a.a -> charge", "check_a.b -> line_a",
                   "check_b.a -> charge", "check_b.b -> line_b")
    return elements, connections
