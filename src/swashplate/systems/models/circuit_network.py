"""The circuit's validation: ``[[circuit.elements]]`` against the element declarations, and the connections.

The element kinds, their fields and ports are declared by their block files
(:mod:`swashplate.systems.blocks.hydraulic`); :func:`parse_elements` checks a list of element tables against that
registry and :func:`network` the connections against the elements (one-line
:class:`~swashplate.errors.ConfigError` naming the element, the field or port, and the fix).
:func:`check_circuit` is the one validation of a parameter set's circuit: the run commands and ``swashplate
params --config`` call it on the file they load (:func:`swashplate.cli.app.load_checked`) and
:func:`swashplate.systems.models.pump.pump_model` builds from it, so they accept and refuse the same files.

``kind = "closed"`` and ``"open"`` are presets: :func:`preset_elements` gives their element lists (built from the
other ``[circuit]`` fields), so the two kinds of description make the same blocks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...errors import ConfigError
from ...params.circuit import element_where, split_connection
from ..blocks.hydraulic import ELEMENTS, NODE_KINDS
from ..blocks.hydraulic._element import a_kind

__all__ = ["Network", "RESERVED", "parse_elements", "network", "element_network", "check_circuit",
           "preset_elements", "element_ports"]

#: Names an element may not take (the pump's own block names).
RESERVED = ("pump", "shaft", "swash", "volumes")


def element_ports(kind: str) -> tuple[str, ...]:
    return ELEMENTS[kind].ports


def _element(k: int, el) -> dict:
    where = element_where(k, el)
    if not isinstance(el, dict):
        raise ConfigError(f"{where}: must be a table (name = ..., kind = ..., parameters)")
    name, kind = el.get("name"), el.get("kind")
    if not isinstance(name, str) or not name.isidentifier():
        raise ConfigError(f"{where}: name = {name!r}: give each element a name of letters, digits and _")
    if name in RESERVED:
        raise ConfigError(f"{where}: name {name!r} is reserved (the pump's blocks: {', '.join(RESERVED)}); rename it")
    if kind not in ELEMENTS:
        raise ConfigError(f"{where}: unknown kind {kind!r}; allowed: {', '.join(ELEMENTS)}")
    return ELEMENTS[kind].validate(where, el)


def parse_elements(where: str, value) -> tuple[dict, ...]:
    """``circuit.elements``: a list of tables, each validated against its kind's declaration (fields, units,
    ranges, rules); names unique."""
    if not isinstance(value, list | tuple):
        raise ConfigError(f"{where} = {value!r}: must be a list of tables ([[circuit.elements]])")
    out = tuple(_element(k, el) for k, el in enumerate(value))
    names = [e["name"] for e in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(f"{where}: element name {dup[0]!r} is used twice; names must be unique")
    return out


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
        elem, port, node = split_connection(k, text)
        if elem == "pump":
            if port not in ("A", "B"):
                raise ConfigError(f"{where}: the pump's ports are pump.A and pump.B")
        elif elem not in by_name:
            raise ConfigError(f"{where}: no element {elem!r} (elements: {', '.join(by_name) or 'none'}; and pump)")
        elif by_name[elem]["kind"] in NODE_KINDS:
            raise ConfigError(f"{where}: {elem} is {a_kind(by_name[elem]['kind'])} (a node); write the element's port first, "
                              f"e.g. 'orifice.a -> {elem}'")
        elif port not in element_ports(by_name[elem]["kind"]):
            kind = by_name[elem]["kind"]
            raise ConfigError(f"{where}: {a_kind(kind)} has no port {port!r} (ports: {', '.join(element_ports(kind))})")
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


def element_network(ci) -> Network:
    """The :class:`Network` of a ``[circuit]`` section of ``kind = "elements"``: its element tables validated
    (:func:`parse_elements`) and its connections checked (:func:`network`)."""
    return network(parse_elements("circuit.elements", ci.elements), ci.connections)


def check_circuit(params) -> None:
    """The circuit checks of a parameter set that need the element declarations (the section's own fields are
    checked by :mod:`swashplate.params`): a ``kind = "elements"`` list and its connections. One-line
    :class:`ConfigError`; the presets are built from checked fields and pass."""
    if params.circuit.kind == "elements":
        element_network(params.circuit)


def preset_elements(ci, *, load_cd_area: float, load_setting: float, density: float,
                    transition: float) -> tuple[tuple[dict, ...], tuple[str, ...]]:
    """The element list and connections of the preset ``ci.kind`` (``"closed"`` or ``"open"``).

    closed: lines A and B (``line_volume_m3`` each), the load between them (an orifice of ``C_d A =
    load_cd_area`` or, ``load_kind = "relief"``, a loading valve of setting ``load_setting`` both ways), the
    cross-port relief (``relief_pressure_pa - charge_pressure_pa`` both ways), make-up check valves from the
    charge supply (a tank at ``charge_pressure_pa``: it feeds the low line and takes nothing back).
    open: suction tank (``charge_pressure_pa``) -> laminar ``suction_conductance`` -> line B; line A ->
    laminar ``line_conductance`` -> node C -> turbulent load ``K_v = load_flow_coefficient`` -> tank at 0 Pa.
    The order of the connections is the order of each node's flow sum.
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
