"""The pump's circuit as blocks: a validated element list (:mod:`swashplate.systems.models.circuit_network`) -> one
block per node and element (:mod:`swashplate.systems.blocks.hydraulic`) and the named connections that join them
to each other and to the pump's chambers (block ``pump``: ``port_a_flow``/``line_a``, ``port_b_flow``/``line_b``)
and its shaft (an element's ``inputs_from``: a charge pump's speed).

Block names are the element names with the prefix ``circuit_`` (so an element never clashes with a block of the
mechanism); a node's pressure is ``circuit_<node>.pressure``, an element's flow ``circuit_<element>.flow``.
Everything here reads the element declarations (:data:`~swashplate.systems.blocks.hydraulic.ELEMENTS`), never
a kind's name: the block parameters (:meth:`~swashplate.systems.blocks.hydraulic.Element.values`), the start
states a table gives (fields with ``start``), the conductances regularised in the first solves.

:func:`steady_state` finds the node pressures at which every line volume's inflows balance, and the states of the
elements that have some at which their rates vanish, for given pump port flows: the start of a run (a loaded line
starts at its load's steady state, not at the charge pressure; an accumulator at rest at its node's pressure).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..block import Block, block_output, block_rates
from ..blocks.hydraulic import ELEMENTS, NODE_KINDS
from .circuit_network import Network

__all__ = ["CircuitModel", "build_circuit", "PREFIX", "steady_state", "STATE_SCALE"]

PREFIX = "circuit_"
#: An element state's scale when it is brought to rest, per unit of its absolute tolerance (its unknown is the
#: state over the scale, its residual the rate over the scale, per second; a state without a tolerance: scale 1).
STATE_SCALE = 1e4


@dataclass(frozen=True)
class CircuitModel:
    """The circuit's blocks (element order), its connections (compose strings), the nodes on pump.A and pump.B,
    and the :class:`~swashplate.systems.models.circuit_network.Network` it was built from (``preset``: closed, open,
    elements)."""

    network: Network
    blocks: tuple[Block, ...]
    connections: tuple[str, ...]
    node_a: str
    node_b: str
    preset: str

    def block(self, element: str) -> Block:
        return next(b for b in self.blocks if b.name == PREFIX + element)

    def volume_nodes(self) -> tuple[str, ...]:
        """The nodes whose pressure is a state (line volumes)."""
        return tuple(e["name"] for e in self.network.nodes() if self.block(e["name"]).spec.states)

    def stateful_elements(self) -> tuple[str, ...]:
        """The elements between nodes that have states of their own."""
        return tuple(e["name"] for e in self.network.branches() if self.block(e["name"]).spec.states)

    def with_start(self, start: dict[str, float]) -> CircuitModel:
        """The same circuit with start states set: ``{node: Pa}`` for a node's pressure, ``{"element.state":
        value}`` for an element's state."""
        blocks = []
        for b in self.blocks:
            name = b.name[len(PREFIX):]
            if name in start and [s.name for s in b.spec.states] == ["pressure"]:  # a node's pressure
                b = b.with_x0(pressure=start[name])
            values = {s.name: start[f"{name}.{s.name}"] for s in b.spec.states if f"{name}.{s.name}" in start}
            blocks.append(b.with_x0(**values) if values else b)
        return CircuitModel(self.network, tuple(blocks), self.connections, self.node_a, self.node_b, self.preset)

    def pressure_signal(self, node: str) -> str:
        return f"{PREFIX}{node}.pressure"

    def highest_setting_pa(self) -> float:
        """The highest tank pressure or valve setting over its low side (the divergence guard's scale)."""
        vals = [v for e in self.network.elements for v in ELEMENTS[e["kind"]].settings(e)]
        return max(vals + [0.0])

    def aliases(self) -> dict[str, tuple[str, float]]:
        """``<node>_pressure_pa`` and ``<element>_flow_m3_s`` for every node and element, and an element's declared
        traces (``<element>_<suffix>``)."""
        a = {}
        for e in self.network.elements:
            if e["kind"] in NODE_KINDS:
                a[f"{e['name']}_pressure_pa"] = (self.pressure_signal(e["name"]), 1.0)
            else:
                a[f"{e['name']}_flow_m3_s"] = (f"{PREFIX}{e['name']}.flow", 1.0)
            for suffix, output in ELEMENTS[e["kind"]].traces:
                a[f"{e['name']}_{suffix}"] = (f"{PREFIX}{e['name']}.{output}", 1.0)
        return a


def build_circuit(params, net: Network, preset: str = "elements") -> CircuitModel:
    """The blocks and connections of ``net``: every volume at 0 Pa until :meth:`CircuitModel.with_start`, an
    element's states at the start its table gives (else 0)."""
    links = net.links
    n_in = {e["name"]: 0 for e in net.nodes()}
    conns: list[str] = []
    sums = {e["name"]: ELEMENTS[e["kind"]].sums_inflows for e in net.nodes()}
    for (elem, port), node in links:
        q = None
        if sums[node]:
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
        decl = ELEMENTS[e["kind"]]
        for inp, signal in decl.inputs_from:
            conns.append(f"{signal} -> {PREFIX}{e['name']}.{inp}")
        blk = decl.block(PREFIX + e["name"], e, params, n_in.get(e["name"], 0))
        start = decl.start(e)
        blocks.append(blk.with_x0(**start) if start else blk)
    return CircuitModel(net, tuple(blocks), tuple(conns), net.node_of("pump", "A"), net.node_of("pump", "B"), preset)


def _ports(cm: CircuitModel) -> dict[str, list[tuple[str, str]]]:
    ports: dict[str, list[tuple[str, str]]] = {}
    for (elem, port), node in cm.network.links:
        ports.setdefault(elem, []).append((port, node))
    return ports


def _node_flows(cm: CircuitModel, pressure: dict[str, float], pump_flow: dict[str, float], omega: float,
                reg: float = 0.0, states: dict[str, np.ndarray] | None = None):
    """The net inflow of every volume node at the given node pressures (pump port flows ``{"A": q, "B": q}``) and
    element states (``states``: ``{element: x}``, default their blocks' ``x0``); ``reg > 0`` adds a conductance
    ``reg G`` across every element with a regularised conductance ``G`` (a valve), so that no closed valve leaves
    the balance without a gradient."""
    net = {n: 0.0 for n in cm.volume_nodes()}
    for elem, plist in _ports(cm).items():
        if elem == "pump":
            for port, node in plist:
                if node in net:
                    net[node] += pump_flow[port]
            continue
        blk = cm.block(elem)
        u = {f"p_{port}": pressure[node] for port, node in plist}
        u["speed"] = omega
        u = {k: v for k, v in u.items() if k in {i.name for i in blk.spec.inputs}}
        if blk.spec.states:
            y = block_output(blk, 0.0, u, x=blk.x0 if states is None else states[elem])
        else:
            y = block_output(blk, 0.0, u)
        for port, node in plist:
            if node in net:
                net[node] += y[f"into_{port}"]
        e = cm.network.element(elem)
        g = ELEMENTS[e["kind"]].regularised_conductance(e)
        if reg > 0 and g is not None:
            at = dict(plist)
            g = reg * g
            for port, other in (("a", "out" if "out" in at else "b"), ("b", "out" if "out" in at else "a")):
                if at[port] in net:
                    net[at[port]] -= g * (pressure[at[port]] - pressure[at[other]])
    return net


def _settle(blk: Block, u: dict[str, float], x0: np.ndarray, free: list[int]) -> tuple[np.ndarray, float]:
    """An element's states at rest (their rates zero) at fixed port inputs ``u``, from ``x0``; only the states
    ``free`` move, each within its layout's lower bound ``lo``. Unknowns and residuals are scaled by
    :data:`STATE_SCALE` times the state's tolerance (residual: the rate in those units per second). Returns the
    states and the largest scaled rate left."""
    from scipy.optimize import least_squares

    x = np.array(x0, dtype=float)
    if not free:
        return x, 0.0
    sts = blk.spec.states
    scale = np.array([STATE_SCALE * sts[i].atol if sts[i].atol > 0 else 1.0 for i in free])
    lo = np.array([sts[i].lo for i in free]) / scale

    def residual(z):
        xx = x.copy()
        xx[free] = z * scale
        return block_rates(blk, 0.0, u, x=xx)[free] / scale

    z0 = np.maximum(x[free] / scale, lo)
    sol = least_squares(residual, z0, method="trf", x_scale="jac", bounds=(lo, np.inf), xtol=1e-15, ftol=1e-15,
                        gtol=1e-15, max_nfev=200)
    x[free] = sol.x * scale
    return x, float(np.max(np.abs(residual(sol.x))))


def steady_state(cm: CircuitModel, pump_flow: dict[str, float], omega: float, guess: dict[str, float]) -> dict[str, float]:
    """Node pressures (Pa, every node) at which every line volume's inflows sum to zero, and the states of the
    elements that have some (``"element.state"``) at which their rates are zero, for the pump's port inflows
    ``pump_flow`` (``{"A": q_A, "B": q_B}``, m^3/s into the nodes) and shaft speed ``omega``. A node or state whose
    table gives its start (``initial_pressure_pa``, a field with ``start``) keeps it; a balance with no solution
    (no flow path) keeps ``guess`` (an element state missing from it: its block's start).

    The unknowns of the balance are the free node pressures; at every trial of them each element with states is
    first brought to rest at its port pressures (:func:`_settle`: an accumulator holds its stored volume there and
    passes no flow), then its flows enter the nodes' balance like any element's."""
    from scipy.optimize import least_squares

    pressure: dict[str, float] = {}
    free = []
    for e in cm.network.nodes():
        blk = cm.block(e["name"])
        if not blk.spec.states:
            pressure[e["name"]] = block_output(blk, 0.0)["pressure"]
        elif "pressure" in ELEMENTS[e["kind"]].start(e):
            pressure[e["name"]] = ELEMENTS[e["kind"]].start(e)["pressure"]
        else:
            free.append(e["name"])
            pressure[e["name"]] = guess[e["name"]]
    # element states: their guesses, and which of them the tables do not start (free)
    states, free_x = {}, {}
    for n in cm.stateful_elements():
        blk, e = cm.block(n), cm.network.element(n)
        fixed = ELEMENTS[e["kind"]].start(e)
        sts = blk.spec.states
        states[n] = np.array([guess.get(f"{n}.{st.name}", blk.x0[i]) for i, st in enumerate(sts)], dtype=float)
        free_x[n] = [i for i, st in enumerate(sts) if st.name not in fixed]
    ports = _ports(cm)

    def settled(pr: dict[str, float], xs: dict[str, np.ndarray]) -> tuple[dict[str, np.ndarray], float]:
        """Every stateful element at rest at the node pressures ``pr`` (from ``xs``), and the largest rate left."""
        out, worst = {}, 0.0
        for n in states:
            blk = cm.block(n)
            u = {f"p_{port}": pr[node] for port, node in ports[n]}
            u["speed"] = omega
            u = {k: v for k, v in u.items() if k in {i.name for i in blk.spec.inputs}}
            out[n], left = _settle(blk, u, xs[n], free_x[n])
            worst = max(worst, left)
        return out, worst

    def result(pr: dict[str, float], xs: dict[str, np.ndarray]) -> dict[str, float]:
        out = dict(pr)
        for n, x in xs.items():
            out.update({f"{n}.{st.name}": float(x[i]) for i, st in enumerate(cm.block(n).spec.states)})
        return out

    if not free:
        return result(pressure, settled(pressure, states)[0])
    scale_p = 1e6
    scale_q = max(abs(pump_flow["A"]), abs(pump_flow["B"]), 1e-6)
    current = dict(states)  # the last settled element states: each trial starts from them

    def solve(z0, reg):
        def residual(z):
            pr = dict(pressure)
            pr.update({n: float(v) * scale_p for n, v in zip(free, z, strict=True)})
            if not states:
                f = _node_flows(cm, pr, pump_flow, omega, reg)
                return np.array([f[n] / scale_q for n in free])
            xs, _ = settled(pr, current)
            current.update(xs)
            f = _node_flows(cm, pr, pump_flow, omega, reg, xs)
            return np.array([f[n] / scale_q for n in free])

        sol = least_squares(residual, z0, method="trf", xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=400)
        return sol.x, float(np.max(np.abs(residual(sol.x)))) if np.all(np.isfinite(sol.x)) else math.inf

    # a closed valve has no gradient: first with every valve regularised, then less and less (each solve from the
    # last), then the exact laws
    z = np.array([pressure[n] / scale_p for n in free])
    for reg in (1e-2, 1e-4, 1e-6):
        z, _ = solve(z, reg)
    z2, err = solve(z, 0.0)
    pr = dict(pressure)
    pr.update({n: float(v) * scale_p for n, v in zip(free, z2, strict=True)})
    xs, left = settled(pr, current) if states else ({}, 0.0)
    if err < 1e-6 and left < 1e-6:
        return result(pr, xs)
    return result(pressure, states)
