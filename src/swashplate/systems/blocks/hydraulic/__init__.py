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
(:mod:`swashplate.systems.models.circuit`) read only this registry, which is made from the files of this package
(every module not starting with ``_`` that defines ``ELEMENT``; the run-time composition's library takes their specs
from it too): a new kind is one new file here.

Nodes: :mod:`.volume`, :mod:`.tank`. Elements: :mod:`.laminar_orifice`, :mod:`.orifice`, :mod:`.check_valve`,
:mod:`.relief_valve`, :mod:`.charge_pump`, :mod:`.flushing_valve`, :mod:`.accumulator`.
"""

from __future__ import annotations

import importlib
import pkgutil

from ._element import REQUIRED, Element, Field, circuit_block
from .tank import TANK
from .volume import volume_spec

__all__ = ["ELEMENTS", "ELEMENT_SPECS", "NODE_KINDS", "TANK", "volume_spec", "circuit_block", "Element", "Field",
           "REQUIRED"]



def _discover() -> dict[str, Element]:
    """Every element file of this package: the nodes first, then the elements, each group by kind name (the order
    the error messages list them in)."""
    found = []
    for info in pkgutil.iter_modules(__path__):
        if not info.name.startswith("_"):
            element = getattr(importlib.import_module(f"{__name__}.{info.name}"), "ELEMENT", None)
            if isinstance(element, Element):
                found.append(element)
    return {e.kind: e for e in sorted(found, key=lambda e: (not e.node, e.kind))}


#: Kind -> its element declaration.
ELEMENTS: dict[str, Element] = _discover()
#: The kinds that are nodes (carry a pressure) rather than elements between nodes.
NODE_KINDS = tuple(k for k, e in ELEMENTS.items() if e.node)

#: Element kind -> its block spec (the nodes: ``volume_spec(n)`` and ``TANK``).
ELEMENT_SPECS = {k: e.spec for k, e in ELEMENTS.items() if not e.node}
