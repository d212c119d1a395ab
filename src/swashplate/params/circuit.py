"""The TOML shape of ``[circuit] kind = "elements"``: a list of element tables and the connections between them.

::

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

This module checks the shape only (``elements`` a list of tables, each connection ``"ELEMENT.PORT -> NODE"``).
The element kinds are declared by their blocks, one file each (:mod:`swashplate.systems.blocks.hydraulic`), so
their fields, ranges and ports, and the connections against them, are validated in the systems layer
(:func:`swashplate.systems.models.circuit_network.check_circuit`), which the run commands and ``swashplate params``
both call on the file they load.
"""

from __future__ import annotations

from ..errors import ConfigError

__all__ = ["parse_element_tables", "parse_connections", "split_connection", "element_where"]


def element_where(k: int, el) -> str:
    """``"circuit.elements[k] (name)"``: where an element's messages point."""
    name = el.get("name") if isinstance(el, dict) else None
    return f"circuit.elements[{k}]" + (f" ({name})" if isinstance(name, str) else "")


def parse_element_tables(where: str, value) -> tuple[dict, ...]:
    """``circuit.elements``: a list of tables (their fields: :func:`~swashplate.systems.models.circuit_network.check_circuit`)."""
    if not isinstance(value, list | tuple):
        raise ConfigError(f"{where} = {value!r}: must be a list of tables ([[circuit.elements]])")
    for k, el in enumerate(value):
        if not isinstance(el, dict):
            raise ConfigError(f"{element_where(k, el)}: must be a table (name = ..., kind = ..., parameters)")
    return tuple(dict(el) for el in value)


def split_connection(k: int, text) -> tuple[str, str, str]:
    """``(element, port, node)`` of connection ``k``, ``"ELEMENT.PORT -> NODE"``."""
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
    :func:`swashplate.systems.models.circuit_network.network`)."""
    if not isinstance(value, list | tuple):
        raise ConfigError(f"{where} = {value!r}: must be a list of strings 'ELEMENT.PORT -> NODE'")
    for k, c in enumerate(value):
        split_connection(k, c)
    return tuple(value)
