"""Benchmark: microseconds per call of the composed right-hand sides (and Jacobians), the kernels alone.

For the pump alone (9 chambers + lines, 1500 rpm, 35 MPa, 18 deg), the mechanism alone and the mechanism driving
the pump, it calls each compiled kernel many times from another compiled loop (so the kernel is timed, not the
Python dispatcher) and prints, all measured in the same run:

* ``rhs``: ``rhs(t, x, u, p, po) -> dx`` (allocates ``dx`` and the signal buffer per call);
* ``evaluate``: the same in place into caller-owned buffers (what a compiled integrator can call);
* ``previous``: the baseline, the same composition with plain ``@njit`` block kernels (NRT reference counting,
  the chamber loop calling the per-piston physics functions: written out below);
* ``python``: the pure-Python right-hand side (``NUMBA_DISABLE_JIT=1``, in a subprocess);
* ``jac``: the assembled analytic/chain-rule Jacobian and the compiled forward-difference one;
* ``run-time``, ``rt jac``: the same on the run-time composition (``systems/runtime.py``: one interpreter for every
  system, no per-shape compilation); the other columns run the module generated for the shape.

    .venv/bin/python benchmarks/bench_rhs.py [--calls 200000] [--python-calls 300]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import subprocess
import sys
import time
import types
from pathlib import Path

import numpy as np
from numba import njit

from swashplate.physics.fluid import cavitation_factor, effective_bulk_modulus, orifice_flow
from swashplate.physics.pump import (
    moment_arm,
    piston_force,
    piston_kinematics,
    port_areas_geometric,
    port_areas_table,
    slipper_friction,
    torque_arm,
)
from swashplate.systems.blocks.pump_chambers import NP0, NX0, NY0, SLIPPER_FORCE_SMOOTHING_N, P, U, X, write_totals


def build_systems():
    """``{name: System}``: pump alone, mechanism alone, mechanism + pump (the step to 18 deg at 35 MPa)."""
    from swashplate.params import default_parameters
    from swashplate.systems.models.coupled import coupled_system
    from swashplate.systems.models.electromechanical import MechanismInputs, load_moment_signal
    from swashplate.systems.models.mechanism import mechanism_system
    from swashplate.systems.models.pump import SwashInput, pump_composition, pump_model
    from swashplate.systems.signals import Signal

    p = default_parameters()
    model = pump_model(p, swash=SwashInput.constant(math.radians(18)), speed_rad_s=1500 * math.pi / 30,
                       delivery_pressure_pa=35e6)
    inputs = MechanismInputs(command_rad=Signal.constant(math.radians(18)), load_moment_nm=load_moment_signal(p),
                             piezo_force_n=Signal.constant(p.piezo_preload.force_n))
    return {
        "pump alone": pump_composition(model),
        "mechanism alone": mechanism_system(p, command=inputs.command_rad, load=inputs.load_moment_nm,
                                            piezo=inputs.piezo_force_n),
        "mechanism + pump": coupled_system(p, inputs, model),
    }


@njit
def _loop_rhs(f, n, t, x, u, p, po):
    s = 0.0
    for _ in range(n):
        x[0] += 1e-12
        s += f(t, x, u, p, po)[1]
    return s


@njit
def _loop_evaluate(f, n, t, x, u, p, po, w, dx):
    s = 0.0
    for _ in range(n):
        x[0] += 1e-12
        f(t, x, u, p, po, w, dx)
        s += dx[1]
    return s


@njit
def _loop_jac(f, n, t, x, u, p, po):
    s = 0.0
    for _ in range(n):
        x[0] += 1e-12
        s += f(t, x, u, p, po)[1, 1]
    return s


def _best(fn, *args, n: int, repeat: int = 5) -> float:
    fn(*args[:1], 3, *args[1:])  # compile / warm
    best = math.inf
    for _ in range(repeat):
        t0 = time.thread_time()  # CPU time of this thread: other processes on the 2 cores do not count
        fn(*args[:1], n, *args[1:])
        best = min(best, time.thread_time() - t0)
    return best / n * 1e6


def kernel_us(system, n: int) -> dict:
    k = system.kernels
    x, u, p, po = system.x0.copy(), system.u0, system.p, system.po
    w, dx = np.empty(k.NW), np.empty(k.NX)
    out = {"rhs": _best(_loop_rhs, k.rhs, 0.01, x, u, p, po, n=n),
           "evaluate": _best(_loop_evaluate, k.evaluate, 0.01, x, u, p, po, w, dx, n=n)}
    if hasattr(k, "jacobian"):
        out["jac"] = _best(_loop_jac, k.jacobian, 0.01, x, u, p, po, n=max(n // 20, 10))
    out["jac_fd"] = _best(_loop_jac, k.jacobian_fd, 0.01, x, u, p, po, n=max(n // 20, 10))
    return out


# ------------------------------------------------------------------------------------- the baseline kernels
_TAG = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()[:8]


def _chambers_out_previous(t, x, u, p, y):
    """The baseline chamber loop (per-piston physics calls: sin/cos/tan per piston, a wrap per port)."""
    z = int(p[P.z])
    area = p[P.area]
    radius = p[P.radius]
    mass = p[P.mass]
    p_case = p[P.case_pressure]
    table = p[P.table] == 1.0
    nt = int(p[P.n_table])
    tab_ang = p[NP0:NP0 + nt]
    tab_a = p[NP0 + nt:NP0 + 2 * nt]
    tab_b = p[NP0 + 2 * nt:NP0 + 3 * nt]
    phi = x[X.shaft_angle]
    omega = u[U.speed]
    alpha = u[U.shaft_acceleration]
    gamma = u[U.angle]
    gdot = u[U.rate]
    gddot = u[U.acceleration]
    p_a = u[U.line_a]
    p_b = u[U.line_b]
    sgn_w = 1.0 if omega >= 0.0 else -1.0
    qa_t = qb_t = ql_t = qd_t = mp = mi = mf = jadd = store = 0.0
    torque = p[P.shaft_viscous] * omega
    step = 2.0 * math.pi / z
    for i in range(z):
        phii = phi + step * i
        xp, v, acc = piston_kinematics(phii, omega, alpha, gamma, gdot, gddot, radius)
        vol = p[P.v0] + area * xp
        dvdt = area * v
        if table:
            aa, ab = port_areas_table(phii, tab_ang, tab_a, tab_b)
        else:
            aa, ab = port_areas_geometric(phii, p[P.timing], p[P.port_angle], p[P.window_angle], p[P.window_area],
                                          p[P.groove_angle], p[P.groove_area], p[P.port_smoothing])
        pc = x[NX0 + i]
        qa = orifice_flow(pc - p_a, p[P.cd] * aa, p[P.density], p[P.orifice_transition])
        qb = orifice_flow(pc - p_b, p[P.cd] * ab, p[P.density], p[P.orifice_transition])
        ql = p[P.leakage] * (pc - p_case)
        net = -dvdt - qa - qb - ql
        k = effective_bulk_modulus(pc, p[P.bulk_modulus], p[P.air_fraction], p[P.air_reference_pressure],
                                   p[P.polytropic_index], p[P.cavitation_pressure])
        rate = net * cavitation_factor(pc, net, p[P.cavitation_pressure])
        y[NY0 + i] = k / vol * rate
        qa_t += qa
        qb_t += qb
        ql_t += ql
        qd_t -= dvdt
        store += rate
        arm = moment_arm(phii, gamma, radius)
        mp += (pc - p_case) * area * arm
        mi += -mass * acc * arm
        jadd += mass * arm * arm
        n_force = piston_force(pc, p_case, area, mass, acc)
        fric = slipper_friction(n_force, omega, radius, p[P.slipper_mu], p[P.slipper_viscous],
                                SLIPPER_FORCE_SMOOTHING_N)
        mf -= p[P.pivot_offset] * fric * math.sin(phii) * sgn_w
        torque += n_force * torque_arm(phii, gamma, radius) + fric * radius * sgn_w
    write_totals(y, qa_t, qb_t, ql_t, qd_t, store, mp, mi, mf, torque, jadd, phi)


def _previous_kernel(fn, tag: str):
    """``fn``'s Python function under a name of this module, compiled as plain ``@njit`` (NRT reference counting)."""
    if fn is None:
        return None
    me = sys.modules[__name__]
    py = _chambers_out_previous if fn.py_func.__name__ == "chambers_out" else fn.py_func
    name = f"_prev_{tag}_{py.__name__}_{_TAG}"
    if not hasattr(me, name):
        f = types.FunctionType(py.__code__, py.__globals__, name, py.__defaults__, py.__closure__)
        f.__qualname__ = name
        f.__module__ = __name__
        setattr(me, name, njit(f))
    return getattr(me, name)


def previous_system(system):
    """The same composition with every block kernel compiled as the baseline (:func:`_previous_kernel`)."""
    from swashplate.systems.block import Block, BlockSpec
    from swashplate.systems.compose import System

    blocks = []
    for b in system.blocks:
        sp = b.spec
        tag = sp.kind
        spec = BlockSpec(sp.layout, _previous_kernel(sp.output_kernel, tag), _previous_kernel(sp.rhs_kernel, tag),
                         sp.feedthrough, sp.doc)
        blocks.append(Block(b.name, spec, b.p, b.x0))
    return System(blocks, list(system.connections), system.name + "_previous")


# ------------------------------------------------------------------------------------- pure Python
def python_us(name: str, calls: int) -> float:
    systems = build_systems()
    s = systems[name]
    x = s.x0.copy()
    s.f(0.01, x)
    t0 = time.thread_time()
    for _ in range(calls):
        s.f(0.01, x)
    return (time.thread_time() - t0) / calls * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=200000)
    ap.add_argument("--python-calls", type=int, default=300)
    ap.add_argument("--no-previous", action="store_true", help="skip the baseline kernels (slow to compile)")
    ap.add_argument("--child", default=None, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        print(json.dumps({"us": python_us(a.child, a.python_calls)}))
        return
    os.environ.setdefault("SWASHPLATE_KERNELS", "generated")  # 'rhs', 'jac': the module generated for the shape
    from swashplate.systems.runtime import runtime_kernels

    systems = build_systems()
    print(f"{'system':18s} {'n':>3s} {'rhs us':>8s} {'in place':>9s} {'run-time':>9s} {'previous':>9s} "
          f"{'python':>9s} {'prev/rhs':>8s} {'py/rhs':>8s} {'jac us':>8s} {'rt jac':>8s} {'fd jac us':>9s}")
    for name, s in systems.items():
        cur = kernel_us(s, a.calls)
        rt = kernel_us(types.SimpleNamespace(kernels=runtime_kernels(s), x0=s.x0, u0=s.u0, p=s.p, po=s.po), a.calls)
        prev = math.nan if a.no_previous else kernel_us(previous_system(s), a.calls)["rhs"]
        env = dict(os.environ, NUMBA_DISABLE_JIT="1")
        out = subprocess.run([sys.executable, __file__, "--child", name, "--python-calls", str(a.python_calls)],
                             env=env, capture_output=True, text=True, check=True).stdout
        py = json.loads(out.strip().splitlines()[-1])["us"]
        print(f"{name:18s} {s.n_states:3d} {cur['rhs']:8.3f} {cur['evaluate']:9.3f} {rt['rhs']:9.3f} {prev:9.3f} "
              f"{py:9.1f} {prev / cur['rhs']:8.1f} {py / cur['rhs']:8.0f} {cur.get('jac', math.nan):8.2f} "
              f"{rt['jac']:8.2f} {cur['jac_fd']:9.2f}", flush=True)
    print("us per call (thread CPU time), best of 5, from a compiled loop; 'rhs', 'jac': the module generated for the "
          "shape, 'run-time', 'rt jac': the run-time composition (systems/runtime.py); 'previous': the baseline kernels "
          "(plain @njit) measured in this run; 'python': NUMBA_DISABLE_JIT=1")


if __name__ == "__main__":
    main()
