"""The gas-charged accumulator (systems/blocks/hydraulic/accumulator.py) against its closed forms: the stored volume
at rest from the polytropic law, empty below the precharge, the small-signal charge through G with the time constant
C / G (C = V_g / (n p)), its Jacobian; the circuit's steady state solving for its state; a circuit TOML with it that
runs."""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from swashplate.errors import ConfigError
from swashplate.params import default_parameters, load_parameters
from swashplate.physics.fluid import orifice_flow
from swashplate.systems.block import block_output, block_rates
from swashplate.systems.blocks.hydraulic import ELEMENTS
from swashplate.systems.blocks.hydraulic.accumulator import stored_volume
from swashplate.systems.models.circuit import build_circuit, steady_state
from swashplate.systems.models.circuit_network import check_circuit, element_network

PAPER = default_parameters()
P0, V0, N, G = 10e6, 4e-3, 1.4, 1e-9  # 100 bar precharge, 4 L, adiabatic, inlet 1e-9 m^3/(s Pa)
TABLE = {"name": "acc", "kind": "accumulator", "precharge_pressure_pa": P0, "gas_volume_m3": V0,
         "polytropic_index": N, "conductance_m3_s_per_pa": G}


def _acc(**fields):
    return ELEMENTS["accumulator"].block("acc", {**TABLE, **fields}, PAPER)


@pytest.mark.parametrize("n", [1.0, 1.2, 1.4])
def test_at_rest_it_stores_the_polytropic_volume(n):
    """p_gas(V) = p0 (V0 / (V0 - V))^n: at V = V0 (1 - (p0/p)^(1/n)) the gas is at the port pressure, no flow."""
    acc = _acc(polytropic_index=n)
    for p in (12e6, 20e6, 35e6):
        v = V0 * (1.0 - (P0 / p) ** (1.0 / n))
        assert stored_volume(p, P0, V0, n) == pytest.approx(v, rel=1e-15)
        y = block_output(acc, 0.0, {"p_a": p}, x=[v])
        assert y["gas_pressure"] == pytest.approx(p, rel=1e-12)
        assert abs(y["flow"]) < 1e-12 * G * p and y["into_a"] == -y["flow"] and y["liquid_volume"] == v
    # charging and discharging through G: q = G (p - p_gas)
    v = stored_volume(20e6, P0, V0, n)
    assert block_output(acc, 0.0, {"p_a": 21e6}, x=[v])["flow"] == pytest.approx(G * 1e6, rel=1e-9)
    assert block_output(acc, 0.0, {"p_a": 19e6}, x=[v])["flow"] == pytest.approx(-G * 1e6, rel=1e-9)


def test_below_the_precharge_it_is_empty_and_passes_nothing_back():
    """The gas fills V0 at p0; the poppet closes over the last closing_fraction V0 of liquid (C¹ step)."""
    acc = _acc()
    for p in (0.0, 5e6, 9.99e6):
        y = block_output(acc, 0.0, {"p_a": p}, x=[0.0])
        assert y["flow"] == 0.0 and y["gas_pressure"] == P0
        assert block_rates(acc, 0.0, {"p_a": p}, x=[0.0])[0] == 0.0
        assert block_output(acc, 0.0, {"p_a": p}, x=[-1e-9])["flow"] == 0.0  # an overshoot: still empty
    vc = 0.01 * V0
    q_half = block_output(acc, 0.0, {"p_a": 5e6}, x=[0.5 * vc])["flow"]
    p_gas = P0 * (V0 / (V0 - 0.5 * vc)) ** N
    assert q_half == pytest.approx(G * (5e6 - p_gas) * 0.5, rel=1e-12)  # s(1/2) = 1/2
    assert block_output(acc, 0.0, {"p_a": 11e6}, x=[0.0])["flow"] == pytest.approx(G * 1e6)  # charging: open


def test_a_small_pressure_step_charges_it_with_the_time_constant_c_over_g():
    """Linearised at rest at p: C = dV/dp = V_g / (n p), so V(t) = V* + C δp (1 - exp(-t G / C)) after a step δp."""
    from scipy.integrate import solve_ivp

    acc = _acc()
    p, dp = 20e6, 2e2
    v_star = stored_volume(p, P0, V0, N)
    c = (V0 - v_star) / (N * p)
    tau = c / G
    sol = solve_ivp(lambda t, x: block_rates(acc, t, {"p_a": p + dp}, x=x), (0.0, 3 * tau), [v_star],
                    t_eval=[tau, 2 * tau, 3 * tau], rtol=1e-11, atol=1e-16, method="LSODA")
    for t, v in zip(sol.t, sol.y[0], strict=True):
        assert (v - v_star) / (c * dp) == pytest.approx(1.0 - math.exp(-t / tau), rel=1e-4)
    jac = np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((4, 1)), np.zeros((4, 1))
    y = np.zeros(4)
    acc.spec.output_kernel(0.0, np.array([v_star]), np.array([p]), acc.p, y)
    acc.spec.jacobian_kernel(0.0, np.array([v_star]), np.array([p]), acc.p, y, *jac)
    assert jac[0][0, 0] == pytest.approx(-1.0 / tau, rel=1e-12) and jac[1][0, 0] == G


@pytest.mark.parametrize("p, v", [(25e6, 1.5e-3), (15e6, 2.5e-3), (5e6, 1e-5), (5e6, 3e-5), (12e6, 1e-6),
                                  (30e6, 3.9e-3)])
def test_the_jacobian_matches_central_differences(p, v):
    acc = _acc()

    def ev(x, u):
        y = np.zeros(4)
        f = np.zeros(1)
        acc.spec.output_kernel(0.0, np.array([x]), np.array([u]), acc.p, y)
        acc.spec.rhs_kernel(0.0, np.array([x]), np.array([u]), acc.p, y, f)
        return np.concatenate([y, f])

    hx, hu = 1e-7 * V0, 1e-7 * p
    num_x = (ev(v + hx, p) - ev(v - hx, p)) / (2 * hx)
    num_u = (ev(v, p + hu) - ev(v, p - hu)) / (2 * hu)
    jac = np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((4, 1)), np.zeros((4, 1))
    y = ev(v, p)[:4]
    acc.spec.jacobian_kernel(0.0, np.array([v]), np.array([p]), acc.p, y, *jac)
    ana_x = np.concatenate([jac[2][:, 0], jac[0][:, 0]])
    ana_u = np.concatenate([jac[3][:, 0], jac[1][:, 0]])
    for ana, num in ((ana_x, num_x), (ana_u, num_u)):  # rows (flow, into_a, gas_pressure, liquid_volume, rate)
        assert np.all(np.abs(ana - num) <= 1e-5 * np.abs(num) + 1e-30), (ana, num)


#: A small open circuit with an accumulator on the delivering line: tank -> check -> B; A -> orifice (K_v) -> tank.
ELEMENTS_LIST = [
    {"name": "hp", "kind": "volume", "volume_m3": 1e-3},
    {"name": "lp", "kind": "volume", "volume_m3": 1e-3},
    {"name": "tank", "kind": "tank", "pressure_pa": 1e5},
    {"name": "load", "kind": "orifice", "kv_m3_s_per_sqrt_pa": 1.7e-7},
    {"name": "feed", "kind": "check_valve", "gain_m3_s_per_pa": 1e-8},
    dict(TABLE),
]
CONNECTIONS = ["pump.A -> hp", "pump.B -> lp", "load.a -> hp", "load.b -> tank", "feed.a -> tank", "feed.b -> lp",
               "acc.a -> hp"]


def _circuit(elements=ELEMENTS_LIST):
    p = PAPER.replaced(**{"circuit.kind": "elements", "circuit.elements": elements, "circuit.connections": CONNECTIONS})
    check_circuit(p)
    return p, build_circuit(p, element_network(p.circuit))


def _orifice_drop(q, p):
    """The drop at which the load passes ``q``: ``q = K_v sqrt(Δp)``, regularised below fluid.orifice_transition_pa."""
    rho, dpt = p.fluid.density_kg_m3, p.fluid.orifice_transition_pa
    cda = 1.7e-7 / math.sqrt(2 / rho)
    return brentq(lambda d: orifice_flow(d, cda, rho, dpt) - q, 1.0, 1e8, xtol=1e-6)


def test_the_steady_state_solves_for_the_stored_volume():
    """The circuit's start: the node at its load's pressure, the accumulator at rest there (any element with states
    is brought to rest at each trial of the node pressures, from its layout)."""
    p, cm = _circuit()
    assert cm.stateful_elements() == ("acc",) and "hp" in cm.volume_nodes()
    for q, empty in ((7.6e-4, False), (2e-4, True)):  # 20 MPa over the tank; 1.4 MPa: below the precharge
        pr = steady_state(cm, {"A": q, "B": -q}, 157.0, {"hp": 1e6, "lp": 1e5})
        p_hp = 1e5 + _orifice_drop(q, p)
        assert pr["hp"] == pytest.approx(p_hp, rel=1e-6)
        v = pr["acc.liquid_volume"]
        assert v == pytest.approx(stored_volume(p_hp, P0, V0, N), rel=1e-6, abs=1e-9)
        assert (v < 1e-6) == empty
    started = cm.with_start(pr)
    assert started.block("acc").x0[0] == pr["acc.liquid_volume"] and started.block("hp").x0[0] == pr["hp"]
    # a start the table gives is kept
    _, cm2 = _circuit(ELEMENTS_LIST[:-1] + [{**TABLE, "initial_liquid_volume_m3": 1e-3}])
    assert steady_state(cm2, {"A": 7.6e-4, "B": -7.6e-4}, 157.0, {"hp": 1e6, "lp": 1e5})["acc.liquid_volume"] == 1e-3
    assert "acc_liquid_volume_m3" in cm.aliases() and "acc_flow_m3_s" in cm.aliases()


@pytest.mark.parametrize("change, message", [
    ({"precharge_pressure_pa": None}, "circuit.elements[5] (acc): precharge_pressure_pa is missing; an accumulator "
                                      "needs it"),
    ({"polytropic_index": 1.6}, "circuit.elements[5] (acc).polytropic_index = 1.6: out of range; allowed [1, 1.4]"),
    ({"gas_volume_m3": 4.0}, "circuit.elements[5] (acc).gas_volume_m3 = 4.0: implausible"),
    ({"initial_liquid_volume_m3": 5e-3}, "initial_liquid_volume_m3 = 0.005: must be below gas_volume_m3"),
    ({"volume_m3": 1e-3}, "unknown field 'volume_m3' for an accumulator"),
])
def test_bad_accumulator_tables_are_one_line_errors(change, message):
    table = {k: v for k, v in {**TABLE, **change}.items() if v is not None}
    with pytest.raises(ConfigError) as e:
        _circuit(ELEMENTS_LIST[:-1] + [table])
    assert message in str(e.value) and "\n" not in str(e.value)


def _with_accumulator(tmp_path) -> Path:
    """examples/closed_charged.toml with a 4 L, 100 bar accumulator on line A."""
    text = (Path(__file__).resolve().parents[1] / "examples" / "closed_charged.toml").read_text()
    text = text.replace('"flushing.out -> gallery",', '"flushing.out -> gallery", "accumulator.a -> line_a",')
    table = ('[[circuit.elements]]\nname = "accumulator"\nkind = "accumulator"\nprecharge_pressure_pa = 10.0e6\n'
             'gas_volume_m3 = 4.0e-3\nconductance_m3_s_per_pa = 1.0e-9\n\n[valve]\n')
    text = text.replace("\n[valve]\n", "\n" + table, 1)
    path = tmp_path / "accumulator.toml"
    path.write_text(text)
    return path


def test_a_circuit_file_with_an_accumulator_is_valid_and_runs(tmp_path, run_cli):
    from swashplate.experiments.pump import run_pump
    from swashplate.solve import SolverOptions

    path = _with_accumulator(tmp_path)
    code, out, err = run_cli("params", "--config", path)
    assert code == 0, err
    p = load_parameters(path)
    run = run_pump(p, angle_deg=18, duration_s=0.1, settle_revs=1,
                   options=SolverOptions(progress=False, sample_rate_hz=20_000))
    r = run.result
    v, pa = r["accumulator_liquid_volume_m3"], r["line_a_pressure_pa"]
    assert np.all(np.isfinite(v)) and np.all(v > 0)
    # it starts and stays at rest at the line's pressure (tau = C/G ~ 30 ms: it follows the mean, not the ripple)
    v_rest = stored_volume(float(np.mean(pa)), 10e6, 4e-3, 1.4)
    assert float(np.mean(v)) == pytest.approx(v_rest, rel=0.03)
    assert float(np.max(np.abs(r["accumulator_gas_pressure_pa"] - np.mean(pa)))) < 0.05 * float(np.mean(pa))
