"""Analytic block Jacobians against central finite differences, and the composed chain-rule Jacobian against the
composition's own forward differences."""

import dataclasses
import math

import numpy as np
import pytest

from swashplate.params.tables import read_valve_plate_table
from swashplate.systems.blocks.pump_chambers import Y as CY
from swashplate.systems.models.pump import pump_composition, pump_model


def _block_fd(block, x, u):
    """Central differences of a block's outputs and derivatives over its states, then its inputs."""
    sp = block.spec
    nx, ny = len(sp.states), len(sp.outputs)

    def ev(xx, uu):
        y, f = np.zeros(ny), np.zeros(nx)
        sp.output_kernel(0.0, xx, uu, block.p, y)
        if sp.rhs_kernel is not None:
            sp.rhs_kernel(0.0, xx, uu, block.p, y, f)
        return y, f

    cols_y, cols_f = [], []
    for j in range(nx + len(u)):
        v = x if j < nx else u
        i = j if j < nx else j - nx
        h = 1e-7 * abs(v[i]) + 1e-9
        vp, vm = v.copy(), v.copy()
        vp[i] += h
        vm[i] -= h
        yp, fp = ev(vp, u) if j < nx else ev(x, vp)
        ym, fm = ev(vm, u) if j < nx else ev(x, vm)
        cols_y.append((yp - ym) / (2 * h))
        cols_f.append((fp - fm) / (2 * h))
    return np.array(cols_y).T, np.array(cols_f).T, ev(x, u)[0]


def _analytic(block, x, u, y):
    sp = block.spec
    nx, nu, ny = len(sp.states), len(sp.inputs), len(sp.outputs)
    a, b, c, e = np.zeros((nx, nx)), np.zeros((nx, nu)), np.zeros((ny, nx)), np.zeros((ny, nu))
    sp.jacobian_kernel(0.0, x, u, block.p, y, a, b, c, e)
    return np.hstack([c, e]), np.hstack([a, b])


def _row_error(analytic, numeric, scale):
    """Largest |analytic - numeric| entry of each row, in units of the row's largest sensitivity (entries scaled by
    the variable's magnitude, so rows mixing rad and Pa columns compare like with like)."""
    a, n = analytic * scale, numeric * scale
    return np.max(np.abs(a - n), axis=1) / (np.max(np.abs(n), axis=1) + 1e-300)


def _chambers(paper_params, kind):
    model = pump_model(paper_params, speed_rad_s=1500 * math.pi / 30, delivery_pressure_pa=35e6)
    b = model.chambers.with_params(pivot_offset=0.003, slipper_mu=0.05)
    if kind == "table":
        from swashplate.systems.blocks.pump_chambers import pump_chambers

        tab = read_valve_plate_table("examples/hopsan_inline/valve_plate.csv")
        p = dataclasses.replace(paper_params, valve_plate=dataclasses.replace(paper_params.valve_plate, kind="table"))
        b = pump_chambers(p, area=model.piston_area_m2, v0=b.param("v0"), leakage=2e-13, table=tab)
    return b


@pytest.mark.parametrize("kind", ["geometric", "table"])
def test_chamber_jacobian_matches_finite_differences(paper_params, kind):
    b = _chambers(paper_params, kind)
    rng = np.random.default_rng(3)
    nx = len(b.spec.states)
    checked = 0
    for _ in range(12):
        x = np.concatenate([[rng.uniform(0, 7)], rng.uniform(1e6, 3.5e7, nx - 1)])
        u = np.array([rng.uniform(-0.3, 0.3), rng.uniform(-3, 3), rng.uniform(-300, 300), rng.uniform(-200, 200),
                      rng.uniform(-50, 50), 3.2e7, 2.1e6])
        ny_fd, nf_fd, y0 = _block_fd(b, x, u)
        ay, af = _analytic(b, x, u, y0)
        scale = np.concatenate([np.abs(x), np.abs(u)]) + 1.0
        err_y = _row_error(ay, ny_fd, scale)
        err_f = _row_error(af, nf_fd, scale)
        # the displacement flow -sum dV_i/dt is identically zero for z >= 3 (sum cos = sum sin = 0): its finite
        # differences are rounding noise, its analytic derivatives that noise's size
        err_y[CY.displacement_flow] = 0.0
        assert np.max(np.abs(ay[CY.displacement_flow])) < 1e-15
        assert err_y.max() < 1e-5, (int(err_y.argmax()), err_y.max())
        assert err_f.max() < 1e-5, (int(err_f.argmax()), err_f.max())
        checked += 1
    assert checked == 12


def test_chamber_jacobian_is_an_arrow(paper_params):
    """Chamber i's pressure rate depends on its own pressure and the shaft angle only (among the states)."""
    b = _chambers(paper_params, "geometric")
    nx = len(b.spec.states)
    x = np.concatenate([[0.3], np.linspace(2e6, 3.4e7, nx - 1)])
    u = np.array([0.3, 0.0, 0.0, 157.0, 0.0, 3.2e7, 2e6])
    y = np.zeros(len(b.spec.outputs))
    b.spec.output_kernel(0.0, x, u, b.p, y)
    _, af = _analytic(b, x, u, y)
    a = af[:, :nx]
    off = a[1:, 1:] - np.diag(np.diag(a[1:, 1:]))
    assert np.all(off == 0.0)
    assert np.all(np.diag(a[1:, 1:]) != 0.0)
    assert np.all(a[1:, 0] != 0.0)  # every chamber sees the shaft angle (kinematics, ports)


_ELEMENTS = {
    "laminar_orifice": {"conductance": 2e-11},
    "orifice": {"cd_area": 3e-6, "transition": 2e4},
    "check_valve": {"cracking": 0.0, "gain": 1e-9},
    "relief_valve": {"cracking": 3e6, "gain": 1e-9, "bidirectional": 1.0},
    "charge_pump": {"displacement": 1e-5},
    "flushing_valve": {"conductance": 1e-11, "shift": 1e6},
}


@pytest.mark.parametrize("kind", sorted(_ELEMENTS))
def test_circuit_element_jacobians_match_finite_differences(paper_params, kind):
    from swashplate.systems.blocks.hydraulic import ELEMENT_SPECS, circuit_block

    b = circuit_block("e", ELEMENT_SPECS[kind], paper_params, **_ELEMENTS[kind])
    rng = np.random.default_rng(5)
    for _ in range(20):  # pressures off the valves' corners with probability 1
        u = np.concatenate([rng.uniform(1e5, 4e7, 2), rng.uniform(1e5, 4e7, len(b.spec.inputs) - 2)])
        if kind == "charge_pump":
            u[2] = rng.uniform(-300, 300)
        ny_fd, _, y0 = _block_fd(b, np.zeros(0), u)
        ay, _ = _analytic(b, np.zeros(0), u, y0)
        assert _row_error(ay, ny_fd, np.abs(u) + 1.0).max() < 1e-5


def test_line_volume_jacobian_matches_finite_differences(paper_params):
    from swashplate.systems.blocks.hydraulic import circuit_block, volume_spec

    b = circuit_block("v", volume_spec(3), paper_params, volume=1e-3)
    for pressure, q in ((3.2e7, (1e-3, -4e-4, -5e-4)), (2e3, (-1e-4, 2e-5, 0.0)), (2e6, (1e-5, 1e-5, 1e-5))):
        x = np.array([pressure])
        u = np.array(q)
        ny_fd, nf_fd, y0 = _block_fd(b, x, u)
        ay, af = _analytic(b, x, u, y0)
        scale = np.concatenate([np.abs(x), np.abs(u)]) + 1e-6
        assert _row_error(af, nf_fd, scale).max() < 1e-5
        assert _row_error(ay, ny_fd, scale).max() < 1e-9


def test_composed_jacobian_matches_forward_differences_and_the_sparsity(paper_params):
    """The pump with its volume counters: chambers and circuit elements analytic, the counters by the block-local
    central differences."""
    model = pump_model(paper_params, swash=math.radians(18), speed_rad_s=1500 * math.pi / 30,
                       delivery_pressure_pa=35e6, accumulate=True)
    s = pump_composition(model)
    k = s.kernels
    x = s.x0.copy()
    x[s.state_index("pump.pressure_3")] *= 0.97
    x[s.state_index("circuit_line_b.pressure")] += 5e3  # off the check valve's corner at the charge pressure
    jac = k.jacobian(0.0, x, s.u0, s.p, s.po)
    fd = k.jacobian_fd(0.0, x, s.u0, s.p, s.po)
    scale = np.abs(x) + 1e3 * s.atol
    err = _row_error(jac, fd, scale)
    err[s.state_index("volumes.displaced")] = 0.0  # the displacement flow: identically zero, its FD is noise
    assert err.max() < 1e-3, {n: e for n, e in zip(s.state_names, err, strict=True) if e > 1e-4}
    assert not np.any((jac != 0.0) & ~s.jacobian_sparsity())
    # the counters' rows come from the fallback: d(displaced volume)/dt = displacement flow, a function of the shaft
    # angle only (and that sum is identically zero), the port counters follow the chambers' pressures
    assert np.any(jac[s.state_index("volumes.port_a"), :] != 0.0)


def _mechanism_blocks(paper_params):
    from swashplate.systems.blocks.ball_screw import ball_screw
    from swashplate.systems.blocks.current_pi import current_pi
    from swashplate.systems.blocks.dahl_nut import dahl_nut
    from swashplate.systems.blocks.drive import motor_drive
    from swashplate.systems.blocks.lugre_nut import lugre_nut
    from swashplate.systems.blocks.moment_sum import moment_sum
    from swashplate.systems.blocks.position_pid import position_pid, single_pid
    from swashplate.systems.blocks.speed_pi import speed_pi
    from swashplate.systems.blocks.swash_plate import swash_plate
    from swashplate.systems.models.compensated import piezo_blocks

    p = paper_params
    stop = p.swash_plate.stop_angle_rad
    lever = p.swash_plate.lever_m
    beyond = lever * math.tan(stop + 0.01)  # nut position with the plate 0.01 rad into its stop
    on, off = piezo_blocks(p, True), piezo_blocks(p, False)  # [stack, force loop, law, amplifier]
    # (block, [(x, u), ...]): points off every corner (clamps, stops, sign changes), some in the smooth bands
    return {
        "drive": (motor_drive(p), [([5.0, 100.0, 1e-4, 90.0], [24.0, 2e3, 3e3]),
                                   ([-2.0, 0.2, -3e-5, 0.1], [-10.0, -500.0, 1e3])]),
        "screw": (ball_screw(p), [([5e-6], [50.0, 0.01, 0.02, 500.0]), ([-2e-5], [-30.0, -0.02, -0.1, 2e3]),
                                  ([3e-6], [10.0, 0.0, 0.0, -100.0]), ([4e-4], [10.0, 0.005, 0.0, 10.0])]),
        "plate": (swash_plate(p), [([0.02, 0.05], [1e3, 50.0, 20.0, 1e-4]), ([-0.01, -1e-4], [-300.0, 5.0, -8.0, 0.0]),
                                   ([beyond, 0.03], [500.0, 0.0, 0.0, 2e-4]), ([-beyond, 0.2], [0.0, 0.0, 10.0, 0.0]),
                                   ([0.02, 3.0], [0.0, 0.0, 0.0, 5e-2])]),  # the v^2 (Coriolis) terms dominant
        "lugre": (lugre_nut(p), [([1e-6], [1e-3]), ([-2e-6], [-2e-3]), ([3e-7], [1e-5])]),
        "lugre_off": (lugre_nut(p, enabled=False), [([1e-6], [1e-3])]),
        "dahl": (dahl_nut(p), [([1e-6], [1e-3]), ([-2e-6], [-4e-4])]),
        "position": (position_pid(p), [([1.0, 0.1], [0.3, 0.29]), ([50.0, -0.2], [-0.3, 0.3])]),
        "single_pid": (single_pid(p, "pid_current"), [([0.5, 0.1], [0.3, 0.2999])]),
        "speed": (speed_pi(p), [([2.0], [100.0, 99.5]), ([1e3], [300.0, -300.0])]),
        "current": (current_pi(p), [([3.0], [5.0, 4.9, 100.0]), ([1e3], [50.0, -50.0, 10.0])]),
        "moments": (moment_sum(), [([], [3.0, -20.0, 5.0, 50.0])]),
        # the piezo stack and its compensation (systems/models/compensated.py: piezo_blocks), on and off
        "stack": (on[0], [([50.0, 100.0], [1e3]), ([20.0, -40.0], [-5e3]), ([1.0, 30.0], [10.0])]),
        "force_loop": (on[1], [([20.0, 1.0], [300.0, 290.0, 40.0]), ([100.0, 50.0], [700.0, 100.0, 110.0]),
                               ([5.0, -0.5], [50.0, 60.0, 7.0])]),
        "force_loop_off": (off[1], [([20.0, 1.0], [300.0, 290.0, 40.0])]),
        "law": (on[2], [([2e3], [1.5e3, 0.1, 0.09]), ([500.0], [-800.0, 0.1, 0.0]), ([2e3], [2e3, 0.3, 0.0])]),
        "law_off": (off[2], [([2e3], [1.5e3, 0.1, 0.09])]),
        "amplifier": (on[3], [([], [52.0, 50.0]), ([], [100.0, 20.0]), ([], [-10.0, 5.0])]),
    }


@pytest.mark.parametrize("name", ["drive", "screw", "plate", "lugre", "lugre_off", "dahl", "position", "single_pid",
                                  "speed", "current", "moments", "stack", "force_loop", "force_loop_off", "law",
                                  "law_off", "amplifier"])
def test_mechanism_block_jacobians_match_finite_differences(paper_params, name):
    """Every block on the mechanism's and the piezo compensation's path gives a hand-derived Jacobian: each entry
    against central differences with steps relative to each variable (1e-5 of it; 1e-4 on the screw, whose series
    law is solved by Newton iteration: smaller steps difference its convergence noise). Points include the clamped
    controllers and amplifier, the plate in its stop, the piezo force below zero, the law's clamped request, the
    disabled loops and the drive in its friction's smooth band."""
    block, points = _mechanism_blocks(paper_params)[name]
    assert block.spec.jacobian_kernel is not None
    nonzero = 0
    for x, u in points:
        x, u = np.array(x, dtype=float), np.array(u, dtype=float)
        v0 = np.concatenate([x, u])
        nx, ny = len(x), len(block.spec.outputs)
        h = (1e-4 if name == "screw" else 1e-5) * np.maximum(np.abs(v0), 1e-9)

        def ev(v, nx=nx, ny=ny):
            y, f = np.zeros(ny), np.zeros(nx)
            block.spec.output_kernel(0.0, v[:nx], v[nx:], block.p, y)
            if nx:
                block.spec.rhs_kernel(0.0, v[:nx], v[nx:], block.p, y, f)
            return np.concatenate([y, f])

        num = np.empty((ny + nx, len(v0)))
        for j in range(len(v0)):
            vp, vm = v0.copy(), v0.copy()
            vp[j] += h[j]
            vm[j] -= h[j]
            num[:, j] = (ev(vp) - ev(vm)) / (2 * h[j])
        y0 = ev(v0)[:ny]
        ay, af = _analytic(block, x, u, y0)
        ana = np.vstack([ay, af])
        err = _row_error(ana, num, np.abs(v0) + 1e-9)
        assert err.max() < 1e-5, (name, x, u, int(err.argmax()), err.max())
        nonzero += np.count_nonzero(ana)
    assert nonzero > 0  # (a clamped point's Jacobian is zero, rightly: not every point's)
