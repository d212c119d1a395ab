"""Linearisation of a composed system by name: numerical Jacobians -> a python-control ``StateSpace``.

    dx/dt = f(t, x, u) ~ A dx + B du,   y = h(t, x, u) ~ C dx + D du,
    A = df/dx, B = df/du, C = dh/dx, D = dh/du   at the operating point (x0, u0)

by central differences with a per-state step scaled by the state's absolute tolerance (a nanometre state gets a
nanometre-scale step). Inputs and outputs are named (``"speed.speed_cmd"``, ``"plate.angle"``); an input that is
connected inside the system is driven from outside by opening its connection (at the value its source has at
the operating point), and ``open=[...]`` cuts further connections: a loop transfer for margins is the response
of a connection's source to its opened destination (``L = -y/u`` for negative feedback), with no parameter slot
edited. In the returned ``StateSpace`` the names read ``"plate:angle"`` (python-control reserves the dot).
States that never move (zero rows of A and B, e.g. the integrator of a loop configured without integral
action) are removed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["numerical_jacobian", "linearize", "lti_name", "operating_inputs", "linearize_mechanism", "linearize_valve_controlled",
           "LINEARIZATION_OFF"]

#: Coulomb terms left out of a linearisation at rest, by name: at zero speed their smoothed sign has a slope of
#: (magnitude / smoothing width) - a stiction artefact that would read as a huge viscous damper - while in any
#: motion the model makes (sine tests included) they are bounded forces. Viscous parts stay.
LINEARIZATION_OFF = {
    "plate.coulomb_moment": 0.0,
    "drive.coulomb_torque": 0.0,
    "drive.preload_drag": 0.0,
    "nut.enabled": 0.0,
}


def numerical_jacobian(f, x0: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """Central-difference Jacobian of f: R^n -> R^m at x0 with per-component steps."""
    x0 = np.asarray(x0, dtype=float)
    f0 = np.asarray(f(x0))
    jac = np.empty((f0.size, x0.size))
    for k in range(x0.size):
        h = steps[k]
        xp = x0.copy()
        xm = x0.copy()
        xp[k] += h
        xm[k] -= h
        jac[:, k] = (np.asarray(f(xp)) - np.asarray(f(xm))) / (2.0 * h)
    return jac


def operating_inputs(system, x0, t: float = 0.0, u0=None) -> dict[str, float]:
    """The value every block input has at (t, x0): what an opened connection is held at."""
    w = np.empty(system.n_outputs + system.n_block_inputs)
    dx = np.empty(system.n_states)
    system.kernels.evaluate(float(t), np.ascontiguousarray(x0, dtype=float), system._u(u0), system.p, system.po, w, dx)
    out = {}
    for k, b in enumerate(system.blocks):
        for j, v in enumerate(b.spec.inputs):
            out[f"{b.name}.{v.name}"] = float(w[system.n_outputs + system._io[k] + j])
    return out


def linearize(system, x0=None, u0=None, *, inputs: Sequence[str], outputs: Sequence[str], open: Sequence[str] = (),
              t: float = 0.0, step_scale: float = 100.0, input_step: float = 1.745e-5, remove_constant: bool = True):
    """``control.StateSpace`` of ``system`` at (t, x0, u0) from the named ``inputs`` (block inputs) to the named
    ``outputs`` (block outputs or states), with the connections in ``open`` cut (see the module docstring).
    ``input_step``: the central-difference step on every input, in its own unit."""
    import control

    x0 = system.x0 if x0 is None else np.asarray(x0, dtype=float)
    held = operating_inputs(system, x0, t, u0)
    connected = {d for _s, d in system.connections}
    cut = list(open) + [q for q in inputs if q in connected and not any(q == c.split("->")[-1].strip() for c in open)]
    sub = system.opened(cut) if cut else system
    u_base = np.array([held[q] for q in sub.input_names], dtype=float)
    i_in = [sub.input_index(q) for q in inputs]
    steps = sub.atol * step_scale

    def f_x(x):
        return sub.f(t, x, u_base)

    def f_u(du):
        uu = u_base.copy()
        uu[i_in] += du
        return sub.f(t, x0, uu)

    state_names = set(sub.state_names)
    i_out = [("x", sub.state_index(q)) if q in state_names else ("y", sub.output_index(q)) for q in outputs]

    def h(x, uu):
        y = sub.h(t, x, uu)
        return np.array([x[i] if kind == "x" else y[i] for kind, i in i_out])

    def h_u(du):
        uu = u_base.copy()
        uu[i_in] += du
        return h(x0, uu)

    n_in = len(inputs)
    du = np.full(n_in, input_step)
    a = numerical_jacobian(f_x, x0, steps)
    b = numerical_jacobian(f_u, np.zeros(n_in), du)
    c = numerical_jacobian(lambda x: h(x, u_base), x0, steps)
    d = numerical_jacobian(h_u, np.zeros(n_in), du)
    keep = np.ones(sub.n_states, dtype=bool)
    if remove_constant:
        keep = ~((np.abs(a).max(axis=1) == 0.0) & (np.abs(b).max(axis=1) == 0.0))
    names = [n for n, k in zip(sub.state_names, keep, strict=True) if k]
    return control.ss(a[np.ix_(keep, keep)], b[keep], c[:, keep], d, states=[lti_name(q) for q in names],
                      inputs=[lti_name(q) for q in inputs], outputs=[lti_name(q) for q in outputs],
                      name=lti_name(system.name))


def lti_name(qname: str) -> str:
    """python-control reserves '.' in signal names (subsystem paths): ``"plate.angle"`` -> ``"plate:angle"``."""
    return qname.replace(".", ":")


def linearize_mechanism(params, angle_rad: float = 0.0, friction: bool = True, step_scale: float = 100.0):
    """LTI model of the electromechanical mechanism at rest at ``angle_rad``: input the angle command (rad),
    output the swash angle (rad). Returns ``(sys, x0)``."""
    from ..systems.models.electromechanical import MechanismInputs, build_electromechanical, load_moment_signal
    from ..systems.signals import Signal

    ode = build_electromechanical(
        params,
        MechanismInputs(Signal.constant(angle_rad), load_moment_signal(params),
                        Signal.constant(params.piezo_preload.force_n)),
        initial_angle_rad=angle_rad, friction=friction,
    )
    system = ode.metadata["system"]
    lin = linearize(system, ode.y0, inputs=["position.angle_cmd"], outputs=["plate.angle"], step_scale=step_scale)
    return lin, np.asarray(ode.y0, dtype=float)


def linearize_valve_controlled(
    params, angle_rad: float = 0.0, step_scale: float = 100.0, *, open_loop: bool = False, coulomb: bool = False
):
    """LTI model of the valve-controlled mechanism at rest near ``angle_rad`` (numerical Jacobian).

    ``coulomb=False`` (default) leaves the cradle's Coulomb friction out of the Jacobian: at rest its smoothed
    sgn has the slope M_c / w (here 1000 N*m*s/rad, a stiction artefact), while in any motion the model makes
    (the sine tests included) the plate slides and the friction is a bounded moment +-M_c. The viscous parts stay.

    ``open_loop=False``: input the angle command (rad), output the swash angle (rad): the closed loop T(s).
    ``open_loop=True``: the loop broken at the controller output: input the spool command u (the position loop
    removed), output the swash angle: the plant G(s) seen by the controller, so that L(s) = C(s) G(s) with
    C(s) = K_p (1 + 1/(T_i s)). Returns ``(sys, x0)``; states that never move are removed.

    The spool-position column is a secant across the valve's null (see the code): under load the spool rests at a
    small bias opening x_v0 (it makes up the leakage), and a zero-lap valve's flow gain differs by direction.
    """
    import control

    from ..systems.block import block_output
    from ..systems.models.electromechanical import load_moment_signal
    from ..systems.models.valve_controlled import ValveInputs, valve_composition, valve_gains
    from ..systems.signals import Signal

    inputs = ValveInputs(Signal.constant(angle_rad), load_moment_signal(params))
    system = valve_composition(params, inputs, initial_angle_rad=angle_rad, closed_loop=not open_loop)
    x0 = system.x0
    if not coulomb:
        system = system.with_params({"plate.coulomb_moment": 0.0})
    if open_loop:
        # the spool command the position loop gives at the operating point (P: K_p e; PI: the integrator's x_v0)
        g = valve_gains(params)
        plate = system.block("plate")
        ix = [system.state_index(f"plate.{v.name}") for v in plate.spec.states]  # the plate's states, in its order
        gamma0 = block_output(plate, 0.0, x=x0[ix])["angle"]
        integral0 = x0[system.state_index("valve.spool_position")] if g.ti_s > 0 else 0.0
        u0 = g.kp_per_rad * (angle_rad - gamma0) + integral0
        drive = "valve.spool_cmd"
        sub = system
        b_step = 1e-5
    else:
        u0 = angle_rad
        drive = "position.angle_cmd"
        sub = system.opened(["command.value -> position.angle_cmd"])
        b_step = math.radians(1e-3)
    i_in = sub.input_index(drive)
    u_base = sub.u0.copy()
    u_base[i_in] = u0
    k_out = sub.output_index("plate.angle")
    steps = sub.atol * step_scale
    # the critical-centre kink: the spool column is a secant across the null, +-10 |x_v0| about the leakage
    # make-up bias x_v0, so that it gives the mean flow gain of the two edges, K_v (sqrt(p_S - p_A) +
    # sqrt(p_A - p_T)) / 2, that any motion larger than the bias sees (the one-sided slope at x_v0 alone
    # would give the extending edge's gain only: 0.35 dB off the sine test at 6 Hz)
    j = sub.state_index("valve.spool_position")
    steps[j] = max(steps[j], 10.0 * abs(x0[j]))

    def f_x(x):
        return sub.f(0.0, x, u_base)

    def f_u(du):
        u = u_base.copy()
        u[i_in] = u0 + du[0]
        return sub.f(0.0, x0, u)

    def h_x(x):
        return sub.h(0.0, x, u_base)[k_out]

    a = numerical_jacobian(f_x, x0, steps)
    b = numerical_jacobian(f_u, np.zeros(1), np.array([b_step]))
    c = numerical_jacobian(h_x, x0, steps)
    keep = ~((np.abs(a).max(axis=1) == 0.0) & (np.abs(b).max(axis=1) == 0.0))
    a, b, c = a[np.ix_(keep, keep)], b[keep], c[:, keep]
    return control.ss(a, b, c, np.zeros((1, 1))), x0[keep]
