"""The block layer: layouts, composition, named linearisation, and a friction law swapped in one line."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from swashplate.analysis.linearize import LINEARIZATION_OFF, linearize
from swashplate.errors import ConfigError
from swashplate.solve import SolverOptions, simulate
from swashplate.systems.block import Block, Layout, Param, Var, from_section
from swashplate.systems.blocks.dahl_nut import dahl_nut
from swashplate.systems.compose import compose, to_ode_system
from swashplate.systems.models.mechanism import MECHANISM_SIGNALS, equilibrium_state, mechanism_system
from swashplate.systems.signals import Signal

GOLDEN = json.loads((Path(__file__).parent / "data" / "golden.json").read_text())


def _mechanism(params, target_deg=18.0, friction=True):
    return mechanism_system(params, command=Signal.constant(math.radians(target_deg)),
                            load=Signal.constant(0.0), piezo=Signal.constant(params.piezo_preload.force_n),
                            friction=friction)


def test_layout_indices_and_packing_come_from_the_declaration(paper_params):
    lay = Layout("demo", states=(Var("a", "m", atol=1e-9), Var("b", "m/s", atol=1e-6)),
                 inputs=(Var("f", "N", default=2.0),), outputs=(Var("y", "m"),),
                 params=(Param("mass", "kg", "double_nut.nut_mass_kg"), Param("k", "N/m")))
    X, U, Y, P = lay.indices()
    assert (X.a, X.b, U.f, Y.y, P.mass, P.k) == (0, 1, 0, 0, 0, 1)
    p = lay.pack(paper_params, k=3.0)
    assert p.tolist() == [paper_params.double_nut.nut_mass_kg, 3.0]
    with pytest.raises(ValueError, match="no source"):
        lay.pack(paper_params)


def test_from_section_takes_the_unit_from_the_field_and_refuses_typos(paper_params):
    lay = Layout("demo", params=(*from_section("swash_plate", lever="lever_m", kinematics_code="kinematics"),
                                 Param("k", "N/m"), *from_section("double_nut", mass="nut_mass_kg")))
    assert [(q.name, q.unit, q.source) for q in lay.params] == [
        ("lever", "m", "swash_plate.lever_m"), ("kinematics_code", "1", "swash_plate.kinematics"), ("k", "N/m", None),
        ("mass", "kg", "double_nut.nut_mass_kg")]
    assert lay.pack(paper_params, k=2.0, kinematics_code=0.0).tolist() == [
        paper_params.swash_plate.lever_m, 0.0, 2.0, paper_params.double_nut.nut_mass_kg]
    with pytest.raises(ValueError, match="no field 'lever'"):
        from_section("swash_plate", lever="lever")
    with pytest.raises(ValueError, match="no parameter section 'swashplate'"):
        from_section("swashplate", lever="lever_m")


def test_every_block_parameter_read_from_a_section_has_that_fields_unit():
    """Also the ones still written as Param(name, unit, "section.field"): a unit typed by hand must agree."""
    import dataclasses
    import importlib
    import pkgutil

    import swashplate.systems.blocks as blocks
    from swashplate.params import SECTIONS

    seen = 0
    for m in pkgutil.iter_modules(blocks.__path__):
        for lay in vars(importlib.import_module(f"{blocks.__name__}.{m.name}")).values():
            for q in lay.params if isinstance(lay, Layout) else ():
                if isinstance(q.source, str):
                    section, fld = q.source.split(".")
                    unit = {f.name: f.metadata["unit"] for f in dataclasses.fields(SECTIONS[section])}[fld]
                    assert q.unit == ("1" if unit == "-" else unit), (lay.kind, q.name)
                    seen += 1
    assert seen > 80


def test_composition_names_states_inputs_and_tolerances(paper_params):
    s = _mechanism(paper_params)
    assert s.state_names[:4] == ("drive.current", "drive.motor_speed", "drive.coupling_twist", "drive.screw_speed")
    assert s.atol[s.state_index("screw.chain_deflection")] == 1e-10
    # the only inputs left open: the pump's inertia on the plate and the moment sum's pump/lumped inputs
    assert set(s.input_names) == {"plate.extra_inertia", "moments.pump", "moments.lumped"}
    rows = [r.strip() for r in s.connection_table().splitlines()]
    assert "plate.angle -> position.angle [rad]" in rows
    assert "<external> -> plate.extra_inertia [kg*m^2]" in rows


def test_bad_connections_are_refused_with_the_names(paper_params):
    s = _mechanism(paper_params)
    with pytest.raises(ConfigError, match="no output 'angel'"):
        compose(list(s.blocks), ["plate.angel -> position.angle"])
    with pytest.raises(ConfigError, match="no block 'plat'"):
        compose(list(s.blocks), ["plat.angle -> position.angle"])
    with pytest.raises(ConfigError, match="connected twice"):
        compose(list(s.blocks), ["plate.angle -> position.angle", "command.value -> position.angle"])


def test_an_algebraic_loop_of_feedthrough_blocks_is_refused(paper_params):
    s = _mechanism(paper_params)
    blocks = [s.block("position"), s.block("speed")]
    with pytest.raises(ConfigError, match="algebraic loop"):
        compose(blocks, ["position.speed_cmd -> speed.speed_cmd", "speed.current_cmd -> position.angle"])


def test_structural_sparsity_covers_the_numerical_jacobian(paper_params):
    s = _mechanism(paper_params)
    s = s.with_x0(equilibrium_state(s, math.radians(5.0), -200.0, 0.0))
    x0 = s.x0
    steps = s.atol * 100
    jac = np.empty((s.n_states, s.n_states))
    for j in range(s.n_states):
        xp, xm = x0.copy(), x0.copy()
        xp[j] += steps[j]
        xm[j] -= steps[j]
        jac[:, j] = (s.f(0.01, xp) - s.f(0.01, xm)) / (2 * steps[j])
    pattern = s.jacobian_sparsity()
    assert not np.any((jac != 0) & ~pattern), "a derivative depends on a state the structure says it cannot"
    assert pattern.sum() < pattern.size  # and the structure is not trivially full


def test_parameters_by_name_do_not_recompile(paper_params):
    s = _mechanism(paper_params)
    k = s.kernels
    s2 = s.with_params({"plate.lever": 0.12})
    assert s2.kernels is k
    assert s2.block("plate").param("lever") == 0.12 and s.block("plate").param("lever") != 0.12


def test_a_second_friction_law_is_one_line(paper_params):
    """Dahl instead of LuGre: only the friction block and the composition API are imported (no other file)."""
    lugre = _mechanism(paper_params)
    dahl = lugre.replaced(dahl_nut(paper_params))  # <- the one line
    assert dahl.block("nut").spec.kind == "dahl_nut"
    runs = {}
    for label, s in (("lugre", lugre), ("dahl", dahl)):
        s = s.with_x0(equilibrium_state(s, 0.0, 0.0, paper_params.piezo_preload.force_n))
        res = simulate(to_ode_system(s, aliases=MECHANISM_SIGNALS), 0.15, SolverOptions(progress=False))
        runs[label] = res
    for label, res in runs.items():
        assert res["swash_angle_deg"][-1] == pytest.approx(18.0, abs=0.05), label
    # Dahl's invariant: |sigma0 z| <= F_c for a bristle starting at rest (the force never exceeds Coulomb + viscous)
    fr = paper_params.friction
    z = runs["dahl"]["nut.bristle"]
    # (to the solver's accuracy on the bristle: atol 1e-11 m is 1e-4 N of sigma0 z)
    assert np.max(np.abs(fr.bristle_stiffness_n_per_m * z)) <= fr.coulomb_n + 1e-3
    assert np.max(np.abs(fr.bristle_stiffness_n_per_m * z)) > 0.99 * fr.coulomb_n  # and it did slide
    # and it is really another law: no Stribeck peak, so the nut force differs from LuGre's during the move
    assert not np.allclose(runs["dahl"]["nut.force"], runs["lugre"]["nut.force"], rtol=1e-3, atol=1e-3)


def test_loop_transfer_by_opening_the_measurement_gives_todays_margins(paper_params):
    """L(s) from the controller's measurement input to the plate angle, loop opened at the sensor by name."""
    import control

    from swashplate.systems.models.electromechanical import MechanismInputs, build_electromechanical, load_moment_signal

    ode = build_electromechanical(
        paper_params,
        MechanismInputs(Signal.constant(math.radians(9.0)), load_moment_signal(paper_params),
                        Signal.constant(paper_params.piezo_preload.force_n)),
        initial_angle_rad=math.radians(9.0), friction=False)
    system = ode.metadata["system"].with_params(LINEARIZATION_OFF)
    g = linearize(system, ode.y0, inputs=["position.angle"], outputs=["plate.angle"],
                  open=["plate.angle -> position.angle"])
    assert g.input_labels == ["position:angle"] and g.output_labels == ["plate:angle"]
    gm, pm, _sm, wpc, wgc, _ = control.stability_margins(-g)
    want = GOLDEN["bode_margins"]
    assert pm == pytest.approx(want["electromechanical.phase_margin_deg"], rel=1e-3)
    assert wgc / (2 * math.pi) == pytest.approx(want["electromechanical.crossover_hz"], rel=1e-3)
    assert 20 * math.log10(gm) == pytest.approx(want["electromechanical.gain_margin_db"], rel=1e-3)


def test_block_rejects_bad_names_and_shapes():
    lay = Layout("demo", states=(Var("a", "m", atol=1e-9),))
    from swashplate.systems.blocks.sources import SIGNAL

    with pytest.raises(ConfigError, match="identifier"):
        Block("my block", SIGNAL, np.zeros(6))
    with pytest.raises(ValueError, match="rhs kernel"):
        lay.spec(SIGNAL.output_kernel)


def test_table_segment_is_the_last_table_time_at_or_before_t():
    from swashplate.systems.signals import table_segment

    tt = np.array([0.0, 0.1, 0.1, 0.25, 0.4, 0.4, 0.4, 1.0])  # repeated times: steps in a recorded trace
    for t in [-1.0, 0.0, 0.05, 0.1, 0.2, 0.25, 0.3, 0.4, 0.7, 1.0, 2.0, *np.linspace(0.001, 0.999, 37)]:
        want = -1 if t <= tt[0] else (len(tt) - 1 if t >= tt[-1] else np.searchsorted(tt, t, side="right") - 1)
        assert table_segment(tt, t) == want, t


def test_autonomy_is_read_from_the_kernels_and_the_sources_hold(paper_params):
    """A block is autonomous when its kernels never read t (from their source) or, for a source, when its signal
    is held between breakpoints; a system is when every block is (then the integrators take f_t = 0)."""
    from swashplate.systems.block import kernels_read_time
    from swashplate.systems.blocks.lumped_pump import LUMPED_PUMP
    from swashplate.systems.blocks.sources import SIGNAL, signal_source
    from swashplate.systems.runtime import library_specs

    step = _mechanism(paper_params)
    assert step.autonomous and to_ode_system(step).autonomous
    assert kernels_read_time(SIGNAL) and kernels_read_time(LUMPED_PUMP)  # eval_signal(..., t); cos(k w t)
    assert not LUMPED_PUMP.autonomous and not Block("m", LUMPED_PUMP, np.zeros(40)).autonomous
    assert signal_source("s", Signal.steps([0.0, 0.1], [0.0, 1.0])).autonomous
    assert not signal_source("s", Signal.sine(0.0, 1.0, 10.0)).autonomous
    assert not signal_source("s", Signal.table([0.0, 1.0], [0.0, 1.0])).autonomous
    sine = mechanism_system(paper_params, command=Signal.sine(0.1, 0.01, 5.0), load=Signal.constant(0.0),
                            piezo=Signal.constant(paper_params.piezo_preload.force_n))
    assert not sine.autonomous and not to_ode_system(sine).autonomous
    # every library kernel that reads t is one of these (a new one must say how it depends on t)
    readers = {s.kind for s in library_specs() if kernels_read_time(s)}
    assert readers == {"signal", "swash_source", "shaft_speed", "lumped_pump"}


def test_a_shape_built_again_reuses_its_generated_source(paper_params, monkeypatch):
    """The second system of a shape takes its source and hash from the process's memo (the same file), a changed
    shape (Dahl friction for LuGre) gets its own."""
    from swashplate.systems import codegen

    first = _mechanism(paper_params)
    path = first._generated_path()
    calls = []
    monkeypatch.setattr(codegen, "shape_source", lambda system: calls.append(system) or "")
    again = _mechanism(paper_params, target_deg=5.0)
    assert again._generated_path() == path and not calls
    other = _mechanism(paper_params).replaced(dahl_nut(paper_params))
    other._generated_path()
    assert calls == [other]


def test_a_shape_built_again_shares_its_structure_and_keeps_its_own_values(paper_params, monkeypatch):
    """A system of a shape composed before takes the structure and the shape's derived values from the first (no
    connection resolved again) but its own parameters and initial states; another shape derives its own; with_x0
    shares too; the shared tolerances cannot be written (they would change every system of the shape)."""
    from swashplate.systems import compose as C

    first = _mechanism(paper_params)
    names, atol = first.state_names, first.atol
    calls = []
    derive = C.System._derive_structure
    monkeypatch.setattr(C.System, "_derive_structure", lambda self, *a: calls.append(self) or derive(self, *a))
    again = _mechanism(paper_params, target_deg=5.0)
    assert not calls and again._shape is first._shape and again.state_names is names and again.atol is atol
    assert not np.array_equal(again.p, first.p)  # its own command signal: 5 deg against 18
    moved = again.with_x0({"plate.nut_position": 1e-3})
    assert moved._shape is first._shape and not calls
    assert moved.x0[moved.state_index("plate.nut_position")] == 1e-3 != first.x0[first.state_index("plate.nut_position")]
    with pytest.raises(ValueError, match="read-only"):
        again.atol[0] = 1.0
    compose(list(first.blocks)[:-1], [])  # another shape (the moment sum left out)
    assert len(calls) == 1
