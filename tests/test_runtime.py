"""The run-time composition (systems/runtime.py): one interpreter for every system of the package's blocks gives the
same numbers, bit for bit, as the module generated for the system's shape; a user's own block falls back to a
generated module; every block spec of the package is in the library."""

import dataclasses
import importlib
import math
import pkgutil
import sys
from pathlib import Path

import numpy as np
import pytest

from swashplate.compile import kernel
from swashplate.errors import ConfigError
from swashplate.systems.block import Block, BlockSpec, Layout, Var
from swashplate.systems.compose import compose
from swashplate.systems.runtime import library_specs


def _systems(p):
    from swashplate.params import load_parameters
    from swashplate.systems.blocks.dahl_nut import dahl_nut
    from swashplate.systems.models.compensated import build_compensated
    from swashplate.systems.models.electromechanical import MechanismInputs, load_moment_signal
    from swashplate.systems.models.mechanism import mechanism_system
    from swashplate.systems.models.pump import SwashInput, pump_composition, pump_model
    from swashplate.systems.models.pump_fit import LumpedMoment
    from swashplate.systems.models.valve_controlled import ValveInputs, valve_composition
    from swashplate.systems.signals import Signal

    counted = pump_model(p, swash=SwashInput.constant(math.radians(18)), speed_rad_s=1500 * math.pi / 30,
                         delivery_pressure_pa=35e6, accumulate=True)  # with the volume counters (differenced)
    pump = pump_model(p, swash=SwashInput.constant(math.radians(18)), speed_rad_s=1500 * math.pi / 30,
                      delivery_pressure_pa=35e6)
    inputs = MechanismInputs(command_rad=Signal.steps([0.0, 0.005], [0.0, math.radians(18)]), load_moment_nm=load_moment_signal(p),
                             piezo_force_n=Signal.constant(p.piezo_preload.force_n))
    # the other variants: one PID on the current loop, the motor encoder, the backlash plate, Dahl, the lumped pump
    pv = dataclasses.replace(p, controller=dataclasses.replace(p.controller, architecture="pid_current",
                                                               position_feedback="motor_encoder"),
                             swash_plate=dataclasses.replace(p.swash_plate, backlash_m=2e-6))
    lumped = LumpedMoment(mean_nm=-40.0, orders=(9, 18), cos_nm=(3.0, 1.0), sin_nm=(-2.0, 0.5),
                          reference_pressure_pa=33e6, reference_angle_rad=0.3)
    variant = mechanism_system(pv, command=inputs.command_rad, load=inputs.load_moment_nm, piezo=inputs.piezo_force_n,
                               friction=dahl_nut(pv), lumped=lumped, pump_speed_rad_s=157.0)
    charged = load_parameters(Path(__file__).resolve().parents[1] / "examples" / "closed_charged.toml")
    accumulator = {"name": "accumulator", "kind": "accumulator", "precharge_pressure_pa": 10e6, "gas_volume_m3": 4e-3,
                   "conductance_m3_s_per_pa": 1e-9}
    stored = charged.replaced(**{"circuit.elements": [*charged.circuit.elements, accumulator],
                                 "circuit.connections": [*charged.circuit.connections, "accumulator.a -> line_a"]})
    po = dataclasses.replace(p, circuit=dataclasses.replace(p.circuit, kind="open"))
    return {
        "pump": pump_composition(counted),
        "pump, charged closed circuit": pump_composition(pump_model(charged)),
        "pump, with an accumulator": pump_composition(pump_model(stored)),
        "pump, open circuit": pump_composition(pump_model(po)),
        "mechanism variants": variant,
        "mechanism + pump + piezo": build_compensated(p, inputs, pump).metadata["system"],
        "valve": valve_composition(p, ValveInputs(command_rad=inputs.command_rad, load_moment_nm=inputs.load_moment_nm)),
    }


@pytest.mark.xdist_group("runtime")
def test_runtime_kernels_equal_the_generated_ones_bit_for_bit(paper_params):
    """At a state off the start, for systems that hold every block kind of the library between them."""
    rng = np.random.default_rng(3)
    systems = _systems(paper_params)
    used = {k for s in systems.values() for k in s._kinds}
    assert used == set(range(len({(s.output_kernel, s.rhs_kernel, s.jacobian_kernel) for s in library_specs()})))
    for name, s in systems.items():
        assert s.runtime, name
        rt, gen = s.kernels, s.generated_kernels
        assert rt is not gen
        # off the start: a perturbed state (relative 1e-3 and a few absolute tolerances), at a time after the step
        x = s.x0 * (1.0 + 1e-3 * rng.standard_normal(s.n_states)) + 3.0 * s.atol * rng.standard_normal(s.n_states)
        args = s.args
        t = 0.0123
        np.testing.assert_array_equal(rt.rhs(t, x, *args), gen.rhs(t, x, *args), err_msg=name)
        X = np.stack([x, s.x0], axis=1).copy()
        ts = np.array([t, 0.0])
        np.testing.assert_array_equal(rt.sample(ts, X, *args), gen.sample(ts, X, *args), err_msg=name)
        np.testing.assert_array_equal(rt.jacobian(t, x, *args), gen.jacobian(t, x, *args), err_msg=name)
        np.testing.assert_array_equal(rt.jacobian_fd(t, x, *args), gen.jacobian_fd(t, x, *args), err_msg=name)
        w, dx = np.full(rt.NW, np.nan), np.full(rt.NX, np.nan)
        rt.evaluate(t, x, *args, w, dx)
        np.testing.assert_array_equal(dx, gen.rhs(t, x, *args), err_msg=name)
        assert np.isfinite(w).all(), name  # every signal slot written
        # the in-place Jacobian: on the outputs evaluate left in w (what the integrator does after an accepted
        # step), and computing them itself; J starts dirty, since the integrator reuses its buffer
        want = gen.jacobian(t, x, *args)
        for kernels in (rt, gen):
            for have_w in (True, False):
                J = np.full((s.n_states, s.n_states), np.nan)
                ww = w.copy() if have_w else np.full(rt.NW, np.nan)
                kernels.jacobian_into(t, x, *args, ww, have_w, J)
                np.testing.assert_array_equal(J, want, err_msg=name)


def test_the_block_jacobian_child_compiles_what_the_composed_jacobians_call(paper_params, monkeypatch):
    """A command that compiles a shape's module has a child compile the blocks' Jacobian kernels beside it
    (specialise.block_jacobians_in_background). Its types must be those of the composed Jacobians' calls, or its work
    is silently wasted: numba's own typing of those calls (block_view, a run-time slice of a matrix, a slice of a
    vector) gives the same types."""
    from numba import njit, types

    from swashplate.systems import specialise
    from swashplate.systems.blocks.drive import drive_jacobian
    from swashplate.systems.jacobian import block_view
    from swashplate.systems.models.electromechanical import load_moment_signal
    from swashplate.systems.models.mechanism import mechanism_system
    from swashplate.systems.signals import Signal

    i, v, m = types.int64, types.float64[::1], types.float64[:, ::1]

    @njit
    def matrix_slice(a, r0, r1):  # the run-time composition's J[x0:x1, x0:x1]
        return a[r0:r1, r0:r1]

    @njit
    def vector_slice(a, r0, r1):  # x[a:b], p[po[k]:po[k + 1]], w[...]
        return a[r0:r1]

    def returned(disp, args):
        disp.compile(args)
        return disp.overloads[args].signature.return_type

    view = returned(block_view, (m, i, i, i, i))
    assert returned(matrix_slice, (m, i, i)) == view
    vec = returned(vector_slice, (v, i, i))
    assert specialise.block_jacobian_types() == (types.float64, vec, vec, vec, vec, view, view, view, view)
    specialise.compile_block_jacobians(["swashplate.systems.blocks.drive:drive_jacobian"])
    assert specialise.block_jacobian_types() in drive_jacobian.overloads
    # the child: the shape's analytic block Jacobians by importable name; none under the tests' policy or in a child
    p = paper_params
    s = mechanism_system(p, command=Signal.constant(0.1), load=load_moment_signal(p),
                         piezo=Signal.constant(p.piezo_preload.force_n))
    started = []
    from swashplate.compile import background

    monkeypatch.setattr(background.subprocess, "Popen", lambda args, **kw: started.append((args, kw)) or object())
    monkeypatch.setattr(specialise, "_JACOBIANS_ASKED", set())
    monkeypatch.delenv("SWASHPLATE_NO_BACKGROUND_COMPILE", raising=False)
    assert not specialise.block_jacobians_in_background(s) and not started  # SWASHPLATE_KERNELS=runtime here
    monkeypatch.setenv("SWASHPLATE_KERNELS", "generated")
    assert specialise.block_jacobians_in_background(s)
    (args, kw), = started
    assert "swashplate.systems.blocks.drive:drive_jacobian" in args[-1]
    assert "swashplate.systems.blocks.lugre_nut:lugre_jacobian" in args[-1]
    assert kw["env"]["SWASHPLATE_NO_BACKGROUND_COMPILE"] == "1"
    assert not specialise.block_jacobians_in_background(s) and len(started) == 1  # asked once per process
    monkeypatch.setattr(specialise, "_JACOBIANS_ASKED", set())
    monkeypatch.setenv("SWASHPLATE_NO_BACKGROUND_COMPILE", "1")
    assert not specialise.block_jacobians_in_background(s) and len(started) == 1


def test_the_structure_travels_in_po_and_a_new_shape_compiles_nothing(paper_params):
    """Two pumps of different sizes (9 and 7 pistons) share one set of compiled kernels; their tables differ."""
    import dataclasses

    from swashplate.systems.models.pump import SwashInput, pump_composition, pump_model

    p7 = dataclasses.replace(paper_params, pump=dataclasses.replace(paper_params.pump, piston_count=7))
    a, b = (pump_composition(pump_model(p, swash=SwashInput.constant(0.2), speed_rad_s=150.0,
                                        delivery_pressure_pa=20e6)) for p in (paper_params, p7))
    assert a.kernels.module is b.kernels.module
    assert a.n_states - b.n_states == 2 and not np.array_equal(a.po, b.po)
    nb = len(a.blocks)
    assert a.po[-1] == nb and a.po[nb] == a.p.size - a.n_states  # offsets, table, block count; atol after p
    np.testing.assert_array_equal(a.p[a.po[nb]:], a.atol)


@kernel
def _gain_out(t, x, u, p, y):
    y[0] = p[0] * u[0]


_GAIN = Layout("gain", inputs=(Var("u", "1"),), outputs=(Var("y", "1"),)).spec(_gain_out)


def test_a_block_of_ones_own_falls_back_to_a_module_generated_for_the_shape(paper_params):
    from swashplate.systems.blocks.sources import signal_source
    from swashplate.systems.signals import Signal

    own = compose([signal_source("src", Signal.constant(2.0)), Block("gain", _GAIN, np.array([3.0]))],
                  ["src.value -> gain.u"])
    assert not own.runtime and own.kernels is own.generated_kernels
    assert own.h(0.0, np.zeros(0))[own.output_index("gain.y")] == 6.0
    lib = compose([signal_source("src", Signal.constant(2.0))])
    assert lib.runtime and lib.h(0.0, np.zeros(0))[0] == 2.0


def test_every_block_spec_of_the_package_is_in_the_library():
    import swashplate.systems.blocks as blocks

    keys = {(s.output_kernel, s.rhs_kernel, s.jacobian_kernel) for s in library_specs()}
    found = []
    for mod in pkgutil.walk_packages(blocks.__path__, prefix=f"{blocks.__name__}."):  # hydraulic/ too
        m = importlib.import_module(mod.name)
        for name, v in vars(m).items():
            for spec in (v.values() if isinstance(v, dict) else [v]):
                if isinstance(spec, BlockSpec):
                    found.append((f"{mod.name}.{name}", spec))
    assert len(found) > 20
    missing = [n for n, s in found if (s.output_kernel, s.rhs_kernel, s.jacobian_kernel) not in keys]
    assert not missing, f"add these specs to systems/runtime.library_specs: {missing}"


def test_the_default_policy_compiles_one_shape_first_then_the_library_then_each_shapes_module(monkeypatch, tmp_path):
    """``auto`` on an empty cache: the first shape's own module (compiled here) while the child's queue gets the
    run-time composition; with that compiled, a new shape runs on it while the queue gets the shape's module; with
    that compiled, a new system of the shape loads it. The child's work is done here (``compile_queue``), in turn."""
    from swashplate.systems import specialise
    from swashplate.systems.blocks.sources import signal_source
    from swashplate.systems.runtime import interpreter
    from swashplate.systems.signals import Signal

    monkeypatch.setenv("SWASHPLATE_KERNELS", "auto")
    monkeypatch.setenv("SWASHPLATE_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("SWASHPLATE_NO_BACKGROUND_COMPILE", "1")  # no child: its queue is worked through below
    monkeypatch.setattr("swashplate.systems.runtime._MODULE", None)  # the interpreter of the empty cache, not
    for name in [m for m in sys.modules if m.startswith(("_swashplate_runtime_", "_swashplate_system_"))]:
        monkeypatch.delitem(sys.modules, name)  # the modules this process loaded from another one
    queue = tmp_path / "systems"

    def build(n):
        return compose([signal_source(f"s{k}", Signal.table([0.0, 1.0], [0.0, k + 1.0])) for k in range(n)])

    ts = np.linspace(0.0, 1.0, 7)
    first = build(1)
    assert first.kernels is first.generated_kernels
    # the library, and the first shape's module for the functions its run did not compile
    assert sorted(m.stem for m in queue.glob("*.wanted")) == sorted(
        [Path(interpreter().__file__).stem, first._generated_path().stem])
    specialise.compile_queue(str(queue))
    assert specialise.is_specialised(Path(interpreter().__file__)) and not list(queue.glob("*.wanted"))
    assert specialise.is_specialised(first._generated_path())
    assert build(1).kernels.__name__ == first._generated_path().stem  # its next run: the shape's own module
    second = build(2)
    assert second.kernels.__class__.__name__ == "RuntimeKernels"
    assert [m.stem for m in queue.glob("*.wanted")] == [second._generated_path().stem]
    specialise.compile_queue(str(queue))
    third = build(2)
    assert third.kernels is third.generated_kernels
    np.testing.assert_array_equal(second.sample(ts, np.zeros((0, 7))), third.sample(ts, np.zeros((0, 7))))
    np.testing.assert_array_equal(third.sample(ts, np.zeros((0, 7)))[1], 2.0 * ts)
    monkeypatch.setenv("SWASHPLATE_KERNELS", "fastest")
    with pytest.raises(ConfigError, match="SWASHPLATE_KERNELS='fastest': use one of auto, runtime, generated"):
        _ = build(1).kernels


def test_a_run_of_many_shapes_takes_the_run_time_composition_and_queues_each_shape(monkeypatch, tmp_path):
    """``reproduce`` (``many_shapes``) under ``auto`` on an empty cache: no per-shape compilation in the run; each
    shape's module goes to the child's queue, the run-time composition does not (it is compiled by the run)."""
    from swashplate.systems import specialise
    from swashplate.systems.blocks.sources import signal_source
    from swashplate.systems.signals import Signal

    monkeypatch.setenv("SWASHPLATE_KERNELS", "auto")
    monkeypatch.setenv("SWASHPLATE_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("SWASHPLATE_NO_BACKGROUND_COMPILE", "1")
    monkeypatch.delenv("SWASHPLATE_MANY_SHAPES", raising=False)
    monkeypatch.setattr("swashplate.systems.runtime._MODULE", None)
    for name in [m for m in sys.modules if m.startswith(("_swashplate_runtime_", "_swashplate_system_"))]:
        monkeypatch.delitem(sys.modules, name)
    with specialise.many_shapes():
        assert specialise.many_shapes_run()
        systems = [compose([signal_source(f"s{k}", Signal.constant(1.0)) for k in range(n)]) for n in (1, 2)]
        assert all(s.kernels.__class__.__name__ == "RuntimeKernels" for s in systems)
    assert not specialise.many_shapes_run()
    assert sorted(m.stem for m in (tmp_path / "systems").glob("*.wanted")) == sorted(
        s._generated_path().stem for s in systems)


def test_a_module_that_does_not_compile_leaves_the_queue_and_is_not_queued_again(monkeypatch, tmp_path):
    from swashplate.systems import specialise

    monkeypatch.setenv("SWASHPLATE_NO_BACKGROUND_COMPILE", "1")
    bad = tmp_path / "_swashplate_system_broken.py"
    bad.write_text("this is not python\n")
    specialise.specialise_in_background(bad)
    assert bad.with_suffix(".wanted").exists()
    specialise.compile_queue(str(tmp_path))  # the child's work, here
    assert not bad.with_suffix(".wanted").exists() and bad.with_suffix(".failed").exists()
    specialise.specialise_in_background(bad)
    assert not bad.with_suffix(".wanted").exists()
