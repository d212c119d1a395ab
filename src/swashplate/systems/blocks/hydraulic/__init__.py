"""The hydraulic circuit's elements: one file each, and the registry that lists them.

A circuit is a set of **nodes**, whose pressures are known from their states or settings, and **elements** that
pass flow between nodes from those pressures (the C / Q alternation of transmission-line simulators such as
Hopsan). Every element port joins one node; the composition (:mod:`swashplate.systems.compose`) wires a node's
pressure to the ports on it and the ports' flows into the node, so a circuit never has an algebraic loop. An
element may have states of its own (the accumulator's stored volume): the circuit's steady state and start solve
for them from its layout (:mod:`swashplate.systems.models.circuit`).

Each file holds one kind: its TOML fields (:class:`~._element.Field`: name with SI unit suffix, unit, default,
ranges, source), its block (``Layout``, kernels, compiled Jacobian) and the :class:`~._element.Element` joining
them. :data:`ELEMENTS` lists them; the validation of ``[[circuit.elements]]``
(:mod:`swashplate.systems.models.circuit_network`), the mapping onto block parameters and the circuit's wiring
(:mod:`swashplate.systems.models.circuit`) read only this registry. A new kind: one file here and its line below (and its
spec in :func:`swashplate.systems.runtime.library_specs`).

Nodes: :mod:`.volume`, :mod:`.tank`. Elements: :mod:`.laminar_orifice`, :mod:`.orifice`, :mod:`.check_valve`,
:mod:`.relief_valve`, :mod:`.charge_pump`, :mod:`.flushing_valve`, :mod:`.accumulator`.
"""

from __future__ import annotations

from . import (
    accumulator,
    charge_pump,
    check_valve,
    flushing_valve,
    laminar_orifice,
    orifice,
    relief_valve,
    tank,
    volume,
)
from ._element import REQUIRED, Element, Field, circuit_block
from .tank import TANK
from .volume import volume_spec

__all__ = ["ELEMENTS", "ELEMENT_SPECS", "NODE_KINDS", "TANK", "volume_spec", "circuit_block", "Element", "Field",
           "REQUIRED"]

#: Kind -> its element declaration, in the order error messages list them.
ELEMENTS: dict[str, Element] = {m.ELEMENT.kind: m.ELEMENT for m in (
    tank, volume, laminar_orifice, orifice, check_valve, relief_valve, charge_pump, flushing_valve, accumulator)}

#: The kinds that are nodes (carry a pressure) rather than elements between nodes.
NODE_KINDS = tuple(k for k, e in ELEMENTS.items() if e.node)

#: Element kind -> its block spec (the nodes: ``volume_spec(n)`` and ``TANK``).
ELEMENT_SPECS = {k: e.spec for k, e in ELEMENTS.items() if not e.node}
