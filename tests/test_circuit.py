"""The circuit as named elements: validation (one-line errors), the element laws against their closed forms,
presets = their element lists, and the block wiring."""

import math

import numpy as np
import pytest

from swashplate.errors import ConfigError
from swashplate.params import default_parameters
from swashplate.physics.fluid import smooth_step
from swashplate.systems.block import block_output
from swashplate.systems.blocks.hydraulic import ELEMENT_SPECS, circuit_block, volume_spec
from swashplate.systems.compose import compose
from swashplate.systems.models.circuit import build_circuit, steady_state
from swashplate.systems.models.circuit_network import check_circuit, element_network, preset_elements

PAPER = default_parameters()

#: A small open circuit: tank -> check -> B; A -> orifice (K_v) -> tank.
OPEN = {
    "elements": [
        {"name": "hp", "kind": "volume", "volume_m3": 1e-3},
        {"name": "lp", "kind": "volume", "volume_m3": 1e-3},
        {"name": "tank", "kind": "tank", "pressure_pa": 1e5},
        {"name": "load", "kind": "orifice", "kv_m3_s_per_sqrt_pa": 1.7e-7},
        {"name": "feed", "kind": "check_valve", "gain_m3_s_per_pa": 1e-8},
    ],
    "connections": ["pump.A -> hp", "pump.B -> lp", "load.a -> hp", "load.b -> tank", "feed.a -> tank", "feed.b -> lp"],
}


def with_circuit(elements, connections):
    """The paper's parameters with this circuit, checked as a run and ``swashplate params`` check it."""
    p = PAPER.replaced(**{"circuit.kind": "elements", "circuit.elements": elements,
                          "circuit.connections": connections})
    check_circuit(p)
    return p


def test_an_element_list_is_accepted_and_keeps_its_order():
    p = with_circuit(OPEN["elements"], OPEN["connections"])
    net = element_network(p.circuit)
    assert [e["name"] for e in net.elements] == ["hp", "lp", "tank", "load", "feed"]
    assert net.node_of("pump", "A") == "hp" and net.node_of("feed", "b") == "lp"


def _edit(k=None, drop=None, conn=None, **fields):
    els = [dict(e) for e in OPEN["elements"]]
    if k is not None:
        els[k].update(fields)
        for key in drop or ():
            els[k].pop(key)
    return els, list(OPEN["connections"] if conn is None else conn)


@pytest.mark.parametrize("change, message", [
    (_edit(3, kind="orfice"), "circuit.elements[3] (load): unknown kind 'orfice'; allowed: tank, volume"),
    (_edit(0, volume_m3=-1e-3), "circuit.elements[0] (hp).volume_m3 = -0.001: out of range; allowed > 0 m^3"),
    (_edit(0, volume_m3=1.0), "circuit.elements[0] (hp).volume_m3 = 1.0: implausible"),
    (_edit(4, drop=["gain_m3_s_per_pa"]), "circuit.elements[4] (feed): gain_m3_s_per_pa is missing"),
    (_edit(4, gain=1e-8), "circuit.elements[4] (feed): unknown field 'gain' for a check_valve"),
    (_edit(3, cd_area_m2=1e-6), "an orifice needs exactly one of kv_m3_s_per_sqrt_pa, cd_area_m2"),
    (_edit(1, name="hp"), "element name 'hp' is used twice"),
    (_edit(1, name="pump"), "name 'pump' is reserved"),
    (_edit(conn=OPEN["connections"][:-1]), "port feed.b is dangling; add 'feed.b -> NODE'"),
    (_edit(conn=OPEN["connections"] + ["feed.b -> hp"]), "port feed.b is already on lp"),
    (_edit(conn=OPEN["connections"] + ["valve.a -> hp"]), "no element 'valve'"),
    (_edit(conn=OPEN["connections"] + ["hp.a -> lp"]), "hp is a volume (a node); write the element's port first"),
    (_edit(conn=["load.c -> hp"] + OPEN["connections"]), "an orifice has no port 'c' (ports: a, b)"),
    (_edit(conn=["pump.A -> load"] + OPEN["connections"][1:]), "'load' is not a node"),
    (_edit(conn=["pump.A hp"] + OPEN["connections"][1:]), "write 'ELEMENT.PORT -> NODE'"),
])
def test_bad_circuits_are_one_line_errors_naming_the_field(change, message):
    with pytest.raises(ConfigError) as e:
        with_circuit(*change)
    assert message in str(e.value) and "\n" not in str(e.value)


def test_unused_node_and_preset_with_elements_are_refused():
    els, conns = _edit()
    els.append({"name": "spare", "kind": "volume", "volume_m3": 1e-4})
    with pytest.raises(ConfigError, match="volume 'spare' is connected to nothing"):
        with_circuit(els, conns)
    with pytest.raises(ConfigError, match='circuit.kind = "closed" \\(a preset\\); set kind = "elements"'):
        PAPER.replaced(**{"circuit.elements": OPEN["elements"], "circuit.connections": OPEN["connections"]})


def _out(kind, **inputs):
    spec = ELEMENT_SPECS[kind]
    values = inputs.pop("values")
    return block_output(circuit_block("x", spec, PAPER, **values), 0.0, inputs)


def test_a_closed_check_valve_passes_exactly_zero_flow():
    """Closed (zero or reverse Δp) -> exactly 0, in the block as in the law; open: G (Δp - w/2)."""
    v = {"cracking": 0.0, "gain": 1e-8}
    w = PAPER.circuit.valve_smoothing_pa
    for dp in (0.0, -1.0, -1e5, -30e6):
        y = _out("check_valve", p_a=2e6 + dp, p_b=2e6, values=v)
        assert y["flow"] == 0.0 and y["into_a"] == 0.0 and y["into_b"] == 0.0
    y = _out("check_valve", p_a=2.1e6, p_b=2e6, values=v)
    assert y["flow"] == pytest.approx(1e-8 * (1e5 - w / 2), rel=1e-12) and y["into_a"] == -y["flow"]
    r = {"cracking": 5e6, "gain": 1e-8, "bidirectional": 1.0}
    assert _out("relief_valve", p_a=5e6, p_b=0.0, values=r)["flow"] == 0.0
    assert _out("relief_valve", p_a=0.0, p_b=6e6, values=r)["flow"] == pytest.approx(-1e-8 * (1e6 - w / 2))
    r["bidirectional"] = 0.0
    assert _out("relief_valve", p_a=0.0, p_b=6e6, values=r)["flow"] == 0.0


def test_orifice_laminar_charge_pump_and_flushing_laws():
    rho, kv, dpt = PAPER.fluid.density_kg_m3, 1.7e-7, 100.0
    cda = kv / math.sqrt(2 / rho)
    for dp in (1e5, 4e6, -2e6):  # q = K_v sign(dp) sqrt|dp| for |dp| >> the stated width dp_t
        q = _out("orifice", p_a=dp, p_b=0.0, values={"cd_area": cda, "transition": dpt})["flow"]
        assert q == pytest.approx(math.copysign(kv * math.sqrt(abs(dp)), dp), rel=(dpt / dp) ** 2)
    q0 = _out("orifice", p_a=1.0, p_b=0.0, values={"cd_area": cda, "transition": dpt})["flow"]
    assert q0 == pytest.approx(kv / math.sqrt(dpt), rel=1e-4)  # laminar (finite slope) below dp_t
    assert _out("laminar_orifice", p_a=3e6, p_b=1e6, values={"conductance": 2e-11})["flow"] == pytest.approx(4e-5)
    y = _out("charge_pump", p_a=0.0, p_b=2e6, speed=157.08, values={"displacement": 22e-6})
    assert y["flow"] == pytest.approx(22e-6 * 157.08 / (2 * math.pi), rel=1e-12)
    f = {"conductance": 5e-9, "shift": 5e5}
    assert _out("flushing_valve", p_a=2e6, p_b=2e6, p_out=1.9e6, values=f)["flow"] == 0.0  # centred: closed
    y = _out("flushing_valve", p_a=35e6, p_b=2.1e6, p_out=2e6, values=f)  # B is the low line: B -> out
    assert y["into_b"] == pytest.approx(-5e-9 * 1e5) and y["into_a"] == 0.0 and y["into_out"] == -y["into_b"]
    assert smooth_step(0.5, 1.0) == 0.5 and smooth_step(0.0, 1.0) == 0.0 and smooth_step(1.0, 1.0) == 1.0


def test_a_line_volume_integrates_its_inflows_with_the_bulk_modulus():
    p = PAPER.replaced(**{"fluid.air_fraction": 0.0})
    vol = circuit_block("v", volume_spec(3), p, x0=[10e6], volume=1e-3)
    sys_ = compose([vol])
    dx = sys_.f(0.0, [10e6], {"v.q_1": 1e-4, "v.q_2": -3e-5, "v.q_3": 0.0})
    assert dx[0] == pytest.approx(p.fluid.bulk_modulus_pa / 1e-3 * 7e-5, rel=1e-9)


@pytest.mark.parametrize("kind", ["closed", "open"])
def test_presets_are_their_element_lists(kind):
    """kind = "closed"/"open" and the same circuit written as kind = "elements" make identical blocks."""
    from swashplate.params import load_parameters
    from swashplate.systems.models.pump import pump_model

    base = PAPER if kind == "closed" else load_parameters("examples/hopsan_inline.toml")
    m = pump_model(base)
    els, conns = preset_elements(base.circuit, load_cd_area=m.metadata["load_orifice_cd_area_m2"],
                                 load_setting=m.circuit.block("load").param("cracking") if kind == "closed" else 0.0,
                                 density=base.fluid.density_kg_m3, transition=base.fluid.orifice_transition_pa)
    as_list = base.replaced(**{"circuit.kind": "elements", "circuit.elements": list(els),
                               "circuit.connections": list(conns)})
    m2 = pump_model(as_list)
    assert [b.name for b in m.circuit.blocks] == [b.name for b in m2.circuit.blocks]
    for b1, b2 in zip(m.circuit.blocks, m2.circuit.blocks, strict=True):
        assert b1.spec is b2.spec and np.array_equal(b1.p, b2.p), b1.name
    assert m.circuit.connections == m2.circuit.connections


def test_steady_state_of_an_orifice_load_is_its_closed_form():
    p = with_circuit(OPEN["elements"], OPEN["connections"])
    cm = build_circuit(p, element_network(p.circuit))
    q = 7.6e-4  # 45.6 L/min: 20 MPa over the tank
    pr = steady_state(cm, {"A": q, "B": -q}, 157.0, {"hp": 20e6, "lp": 1e5})
    assert pr["hp"] == pytest.approx(1e5 + (q / 1.7e-7) ** 2, rel=1e-6)  # q = K_v sqrt(p_hp - p_tank)
    w = p.circuit.valve_smoothing_pa
    assert pr["lp"] == pytest.approx(1e5 - q / 1e-8 - w / 2, rel=1e-6)  # the check valve feeds q


def test_cli_refuses_a_bad_element_list_with_one_error_line(tmp_path, capsys):
    from pathlib import Path

    from swashplate.cli import main

    text = (Path(__file__).resolve().parents[1] / "examples" / "closed_charged.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('"flushing.out -> gallery",', ""))
    assert main(["params", "--config", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: circuit.connections: port flushing.out is dangling; add 'flushing.out -> NODE'"]
    good = tmp_path / "good.toml"
    good.write_text(text)
    assert main(["params", "--config", str(good)]) == 0


@pytest.mark.parametrize("angle_deg", [0.0, 0.5, 18.0, -18.0])
def test_charged_circuit_starts_at_its_steady_state_at_any_angle(angle_deg):
    """The start solves through closed valves (no gradient there): a loading valve holds the delivering line at its
    setting over the low line at any delivery, even 0.5 deg; at 0 deg nothing loads a line."""
    from pathlib import Path

    from swashplate.params import load_parameters
    from swashplate.systems.models.pump import pump_model, start_states

    p = load_parameters(Path(__file__).resolve().parents[1] / "examples" / "closed_charged.toml")
    _, cm = start_states(pump_model(p), math.radians(angle_deg))
    pa, pb, gallery = (cm.block(n).x0[0] for n in ("line_a", "line_b", "gallery"))
    load = next(e for e in p.circuit.elements if e["name"] == "load")["setting_pa"]
    assert 2.0e6 < gallery < 2.1e6  # charge relief setting + override
    high, low = (pa, pb) if angle_deg > 0 else (pb, pa)
    assert abs(low - gallery) < 0.05e6
    if angle_deg == 0.0:
        assert abs(pa - pb) < 1.0
    else:
        assert load < high - low < load + 0.5e6


def test_every_element_file_is_in_the_registry_and_declares_each_parameter_once():
    """One file per kind in systems/blocks/hydraulic/ (its ELEMENT in ELEMENTS); every block parameter that is not
    read from a parameter section comes from one field or the kind's derive (none is left without a source)."""
    import importlib
    import pkgutil

    from swashplate.systems.blocks import hydraulic

    files = [m.name for m in pkgutil.iter_modules(hydraulic.__path__) if not m.name.startswith("_")]
    assert sorted(files) == sorted(hydraulic.ELEMENTS)
    for name in files:
        decl = importlib.import_module(f"{hydraulic.__name__}.{name}").ELEMENT
        assert hydraulic.ELEMENTS[decl.kind] is decl
        spec = decl.block_spec(1)
        from_fields = [f.param for f in decl.fields if f.param is not None]
        assert len(set(from_fields)) == len(from_fields), name
        for q in spec.params:
            assert q.source is not None or q.name in from_fields or decl.derive is not None, (name, q.name)
        table = {"name": "x", "kind": decl.kind, **{f.name: 1.0 for f in decl.fields if f.required}}
        alternative = next((f.name for f in decl.fields if f.default is None and f.param is None and f.start is None),
                           None)  # an orifice's first description
        if alternative:
            table[alternative] = 1.0
        assert set(decl.values(table, PAPER)) >= {q.name for q in spec.params if q.source is None}, name

