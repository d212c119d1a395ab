"""The pump's circuit as blocks: a validated element list (:mod:`swashplate.params.circuit`) -> one block per
node and element (:mod:`swashplate.systems.blocks.circuit_elements`) and the named connections that join them
to each other and to the pump's chambers (block ``pump``: ``port_a_flow``/``line_a``, ``port_b_flow``/``line_b``)
and its shaft (block ``shaft``: a charge pump's speed).

Block names are the element names with the prefix ``circuit_`` (so an element never clashes with a block of the
mechanism); a node's pressure is ``circuit_<node>.pressure``, an element's flow ``circuit_<element>.flow``.
:func:`steady_state` finds the node pressures at which every line volume's inflows balance for given pump port
flows: the start of a run (a loaded line starts at its load's steady state, not at the charge pressure).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...params.circuit import NODE_KINDS, Network
from ..block import Block, block_output
from ..blocks.circuit_elements import ELEMENT_SPECS, TANK, volume_spec

__all__ = ["CircuitModel", "build_circuit", "PREFIX", "steady_state"]

PREFIX = "circuit_"


@dataclass(frozen=True)
class CircuitModel:
    """The circuit's blocks (element order), its connections (compose strings), the nodes on pump.A and pump.B,
    and the :class:`~swashplate.params.circuit.Network` it was built from (``preset``: closed, open, elements)."""

    network: Network
    blocks: tuple[Block, ...]
    connections: tuple[str, ...]
    node_a: str
    node_b: str
    preset: str

    def block(self, element: str) -> Block:
        return next(b for b in self.blocks if b.name == PREFIX + element)

    def volume_nodes(self) -> tuple[str, ...]:
        return tuple(e["name"] for e in self.network.elements if e["kind"] == "volume")

    def with_pressures(self, pressures: dict[str, float]) -> CircuitModel:
        """The same circuit with the volumes' start pressures set (``{node: Pa}``)."""
        blocks = tuple(b.with_x0(pressure=pressures[b.name[len(PREFIX):]]) if b.name[len(PREFIX):] in pressures
                       else b for b in self.blocks)
        return CircuitModel(self.network, blocks, self.connections, self.node_a, self.node_b, self.preset)

    def pressure_signal(self, node: str) -> str:
        return f"{PREFIX}{node}.pressure"

    def highest_setting_pa(self) -> float:
        """The highest tank pressure or valve setting over its low side (the divergence guard's scale)."""
        vals = [e.get("pressure_pa", 0.0) for e in self.network.nodes()]
        vals += [e["setting_pa"] for e in self.network.branches() if e["kind"] == "relief_valve"]
        return max(vals + [0.0])

    def aliases(self) -> dict[str, tuple[str, float]]:
        """``<node>_pressure_pa`` and ``<element>_flow_m3_s`` for every node and element."""
        a = {}
        for e in self.network.elements:
            if e["kind"] in NODE_KINDS:
                a[f"{e['name']}_pressure_pa"] = (self.pressure_signal(e["name"]), 1.0)
            else:
                a[f"{e['name']}_flow_m3_s"] = (f"{PREFIX}{e['name']}.flow", 1.0)
        return a


def _values(e: dict, params) -> dict:
    """An element's block parameters from its TOML fields (defaults from ``params``)."""
    k = e["kind"]
    if k == "tank":
        return {"pressure": e["pressure_pa"]}
    if k == "volume":
        return {"volume": e["volume_m3"]}
    if k == "laminar_orifice":
        return {"conductance": e["conductance_m3_s_per_pa"]}
    if k == "orifice":
        rho = params.fluid.density_kg_m3
        if "kv_m3_s_per_sqrt_pa" in e:
            cda = e["kv_m3_s_per_sqrt_pa"] / math.sqrt(2.0 / rho)  # K_v = C_d A sqrt(2/rho)
        elif "cd_area_m2" in e:
            cda = e["cd_area_m2"]
        else:
            cda = e["area_m2"] * e["discharge_coefficient"]
        return {"cd_area": cda, "transition": e.get("transition_pa", params.fluid.orifice_transition_pa)}
    if k == "check_valve":
        return {"cracking": e.get("cracking_pa", 0.0), "gain": e["gain_m3_s_per_pa"]}
    if k == "relief_valve":
        return {"cracking": e["setting_pa"], "gain": e["gain_m3_s_per_pa"],
                "bidirectional": 1.0 if e.get("bidirectional", False) else 0.0}
    if k == "charge_pump":
        return {"displacement": e["displacement_m3_per_rev"]}
    if k == "flushing_valve":
        return {"conductance": e["conductance_m3_s_per_pa"], "shift": e["shift_pa"]}
    raise ValueError(f"unknown element kind {k!r}")  # pragma: no cover - params.circuit validates the kinds


def build_circuit(params, net: Network, preset: str = "elements") -> CircuitModel:
    """The blocks and connections of ``net`` (every volume starts at 0 Pa until :meth:`CircuitModel.with_pressures`)."""
    links = net.links
    n_in = {e["name"]: 0 for e in net.nodes()}
    conns: list[str] = []
    kinds = {e["name"]: e["kind"] for e in net.elements}
    for (elem, port), node in links:
        q = None
        if kinds[node] == "volume":
            n_in[node] += 1
            q = f"{PREFIX}{node}.q_{n_in[node]}"
        if elem == "pump":
            ab = port.lower()
            conns.append(f"{PREFIX}{node}.pressure -> pump.line_{ab}")
            if q:
                conns.append(f"pump.port_{ab}_flow -> {q}")
        else:
            conns.append(f"{PREFIX}{node}.pressure -> {PREFIX}{elem}.p_{port}")
            if q:
                conns.append(f"{PREFIX}{elem}.into_{port} -> {q}")
    blocks = []
    for e in net.elements:
        if e["kind"] == "volume":
            spec = volume_spec(n_in[e["name"]])
        elif e["kind"] == "tank":
            spec = TANK
        else:
            spec = ELEMENT_SPECS[e["kind"]]
            if e["kind"] == "charge_pump":
                conns.append(f"shaft.speed -> {PREFIX}{e['name']}.speed")
        blocks.append(Block(PREFIX + e["name"], spec, spec.layout.pack(params, **_values(e, params))))
    return CircuitModel(net, tuple(blocks), tuple(conns), net.node_of("pump", "A"), net.node_of("pump", "B"), preset)


#: Element kinds whose law is flat when closed, and the field of their conductance (regularised in a first solve).
_FLAT = {"check_valve": "gain_m3_s_per_pa", "relief_valve": "gain_m3_s_per_pa", "flushing_valve": "conductance_m3_s_per_pa"}


def _node_flows(cm: CircuitModel, pressure: dict[str, float], pump_flow: dict[str, float], omega: float,
                reg: float = 0.0):
    """The net inflow of every volume node at the given node pressures (pump port flows ``{"A": q, "B": q}``);
    ``reg > 0`` adds a conductance ``reg G`` across every valve (``G`` its gain), so that no closed valve leaves
    the balance without a gradient."""
    net = {n: 0.0 for n in cm.volume_nodes()}
    ports: dict[str, list[tuple[str, str]]] = {}
    for (elem, port), node in cm.network.links:
        ports.setdefault(elem, []).append((port, node))
    for elem, plist in ports.items():
        if elem == "pump":
            for port, node in plist:
                if node in net:
                    net[node] += pump_flow[port]
            continue
        blk = cm.block(elem)
        u = {f"p_{port}": pressure[node] for port, node in plist}
        u["speed"] = omega
        y = block_output(blk, 0.0, {k: v for k, v in u.items() if k in {i.name for i in blk.spec.inputs}})
        for port, node in plist:
            if node in net:
                net[node] += y[f"into_{port}"]
        e = cm.network.element(elem)
        if reg > 0 and e["kind"] in _FLAT:
            at = dict(plist)
            g = reg * e[_FLAT[e["kind"]]]
            for port, other in (("a", "out" if "out" in at else "b"), ("b", "out" if "out" in at else "a")):
                if at[port] in net:
                    net[at[port]] -= g * (pressure[at[port]] - pressure[at[other]])
    return net


def steady_state(cm: CircuitModel, pump_flow: dict[str, float], omega: float, guess: dict[str, float]) -> dict[str, float]:
    """Node pressures (Pa, every node) at which every line volume's inflows sum to zero, for the pump's port
    inflows ``pump_flow`` (``{"A": q_A, "B": q_B}``, m^3/s into the nodes) and shaft speed ``omega``. Volumes with an
    ``initial_pressure_pa`` keep it; a node whose balance has no solution (no flow path) keeps ``guess``."""
    from scipy.optimize import least_squares

    pressure = {e["name"]: e["pressure_pa"] for e in cm.network.nodes() if e["kind"] == "tank"}
    free = []
    for e in cm.network.nodes():
        if e["kind"] == "volume":
            p0 = e.get("initial_pressure_pa", math.nan)
            if math.isfinite(p0):
                pressure[e["name"]] = p0
            else:
                free.append(e["name"])
                pressure[e["name"]] = guess[e["name"]]
    if not free:
        return pressure
    scale_p = 1e6
    scale_q = max(abs(pump_flow["A"]), abs(pump_flow["B"]), 1e-6)

    def solve(z0, reg):
        def residual(z):
            pr = dict(pressure)
            pr.update({n: float(v) * scale_p for n, v in zip(free, z, strict=True)})
            f = _node_flows(cm, pr, pump_flow, omega, reg)
            return np.array([f[n] / scale_q for n in free])

        sol = least_squares(residual, z0, method="trf", xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=400)
        return sol.x, float(np.max(np.abs(residual(sol.x)))) if np.all(np.isfinite(sol.x)) else math.inf

    # a closed valve has no gradient: first with every valve regularised, then less and less (each solve from the
    # last), then the exact laws
    z = np.array([pressure[n] / scale_p for n in free])
    for reg in (1e-2, 1e-4, 1e-6):
        z, _ = solve(z, reg)
    z2, err = solve(z, 0.0)
    if err < 1e-6:
        pressure.update({n: float(v) * scale_p for n, v in zip(free, z2, strict=True)})
    return pressure
