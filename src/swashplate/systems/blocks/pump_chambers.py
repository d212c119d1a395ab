"""The pump's rotating group: z piston chambers on a shaft, the valve plate, and their forces on the swash plate.

States: the shaft angle phi (rad) and the chamber pressures p_1 .. p_z (piston i at phi + 2 pi (i-1)/z).
Inputs: swash angle, rate and acceleration (from the plate, or a swash source), shaft speed and acceleration,
the two line pressures. Chamber continuity (Merritt 1967, §2.4), with the bulk modulus of
:func:`~swashplate.physics.fluid.effective_bulk_modulus` and the cavitation clamp of
:func:`~swashplate.physics.fluid.cavitation_factor`::

    (V_i / K(p_i)) dp_i/dt = -dV_i/dt - Q_A,i - Q_B,i - Q_leak,i,         d phi/dt = omega

Outputs: the flows out of the chambers into port A, port B and the case, the displacement flow ``-sum dV_i/dt``,
the compression storage rate ``sum (V_i/K_i) dp_i/dt``; the swash moment's pressure, inertia and slipper-friction
parts and their sum (N*m, positive increases gamma); the shaft torque; the pistons' inertia reflected to the
swash pivot ``J_add = sum m (R cos phi_i / cos^2 gamma)^2`` (the part of the inertia moment proportional to the
swash acceleration is ``-J_add gamma''``: a model with the mechanism leaves the acceleration input at 0 and adds
``J_add`` to the plate's inertia, so the pistons' axial inertia enters with no algebraic loop); and the chamber
pressure rates (``pressure_rate_i``; the rhs copies them: the per-chamber loop runs once per evaluation).

Parameters: the declared ones, then the valve-plate table as the tail (``n_table`` angles in rad, port A areas,
port B areas; empty for the geometric ports).
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from ...physics.fluid import softplus, volume_pressure_rate
from ...physics.jit import kernel
from ...physics.pump import _wrap_centered, port_area_wrapped, port_areas_table
from ..block import Block, Layout, Param, Var, from_section

__all__ = ["chambers_spec", "pump_chambers", "SLIPPER_FORCE_SMOOTHING_N", "PRESSURE_ATOL_PA", "ANGLE_ATOL_RAD",
           "FLUID_PARAMS"]

#: Width (N) of the smoothed N+ = softplus(N, w) in the slipper friction mu N+ (physics.pump.slipper_friction):
#: keeps the friction smooth when a piston's axial force passes through zero; a tensile force gives none.
SLIPPER_FORCE_SMOOTHING_N = 1.0
#: Absolute tolerances: 100 Pa on a pressure (with rtol 1e-6: 35 Pa at 35 MPa), 0.1 urad on the shaft angle.
PRESSURE_ATOL_PA = 1e2
ANGLE_ATOL_RAD = 1e-7

#: The fluid's properties, as the chambers and the circuit's elements read them (params/pump.py FluidParams).
FLUID_PARAMS = from_section("fluid", density="density_kg_m3", bulk_modulus="bulk_modulus_pa", air_fraction="air_fraction",
                            air_reference_pressure="air_reference_pressure_pa", polytropic_index="polytropic_index",
                            cavitation_pressure="cavitation_pressure_pa", orifice_transition="orifice_transition_pa")

HEAD = Layout(
    "pump_chambers",
    states=(Var("shaft_angle", "rad", atol=ANGLE_ATOL_RAD),),
    inputs=(Var("angle", "rad"), Var("rate", "rad/s"), Var("acceleration", "rad/s^2"), Var("speed", "rad/s"),
            Var("shaft_acceleration", "rad/s^2"), Var("line_a", "Pa"), Var("line_b", "Pa")),
    outputs=(Var("port_a_flow", "m^3/s"), Var("port_b_flow", "m^3/s"), Var("leakage_flow", "m^3/s"),
             Var("displacement_flow", "m^3/s"), Var("compression_flow", "m^3/s"),
             Var("moment_pressure", "N*m"), Var("moment_inertia", "N*m"), Var("moment_friction", "N*m"),
             Var("moment", "N*m"), Var("shaft_torque", "N*m"), Var("reflected_inertia", "kg*m^2"),
             Var("shaft_angle", "rad")),
    params=(
        *from_section("pump", z="piston_count"),
        Param("area", "m^2"),
        *from_section("pump", radius="pitch_radius_m"),
        Param("v0", "m^3"),
        *from_section("pump", mass="piston_mass_kg"),
        *from_section("circuit", case_pressure="case_pressure_pa"),
        *from_section("pump", slipper_mu="slipper_friction_coefficient", slipper_viscous="slipper_viscous_n_s_per_m",
                      pivot_offset="pivot_offset_m", shaft_viscous="shaft_viscous_nm_s_per_rad"),
        Param("leakage", "m^3/(s*Pa)"),
        Param("table", "1", lambda pr: 1.0 if pr.valve_plate.kind == "table" else 0.0),
        *from_section("valve_plate", port_angle="port_angle_rad", window_angle="window_angle_rad",
                      window_area="window_area_m2", groove_angle="groove_angle_rad", groove_area="groove_area_m2",
                      timing="timing_offset_rad", port_smoothing="smoothing_rad", cd="discharge_coefficient"),
        *FLUID_PARAMS,
        Param("n_table", "1"),
    ),
)
X, U, Y, P = HEAD.indices()
NX0 = len(HEAD.states)  # chamber i's pressure is state NX0 + i
NY0 = len(HEAD.outputs)  # chamber i's pressure rate is output NY0 + i
NP0 = len(HEAD.params)


@kernel
def chambers_out(t, x, u, p, y):
    """The chamber loop, arranged to be cheap (same equations as the functions of :mod:`swashplate.physics.pump`,
    same numbers to rounding): the swash angle's ``tan``/``cos`` once per call; ``cos φ_i``, ``sin φ_i`` by
    rotating the first piston's pair by ``2π/z``; the port-frame angle advanced by ``2π/z`` and wrapped by one
    subtraction; the orifice equation skipped for a closed port (it passes exactly 0) and its ``(Δp² + Δp_t²)^¼``
    as two square roots; no array is created."""
    z = int(p[P.z])
    area = p[P.area]
    radius = p[P.radius]
    mass = p[P.mass]
    p_case = p[P.case_pressure]
    v0 = p[P.v0]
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
    # per call: the swash angle's functions (K1-K3, M1, T1) and the orifice constant
    tg = math.tan(gamma)
    cg = math.cos(gamma)
    sec2 = 1.0 + tg * tg
    td = gdot * sec2
    tdd = gddot * sec2 + 2.0 * gdot * gdot * sec2 * tg
    arm_r = radius / (cg * cg)
    cq = p[P.cd] * math.sqrt(2.0 / p[P.density])
    dpt2 = p[P.orifice_transition] * p[P.orifice_transition]
    fric_v = p[P.slipper_viscous] * abs(omega) * radius
    mu = p[P.slipper_mu]
    e_pivot = p[P.pivot_offset]
    g_leak = p[P.leakage]
    step = 2.0 * math.pi / z
    c_step = math.cos(step)
    s_step = math.sin(step)
    ci = math.cos(phi)
    si = math.sin(phi)
    psi = _wrap_centered(phi - p[P.timing])  # piston 0 in port A's frame
    qa_t = 0.0
    qb_t = 0.0
    ql_t = 0.0
    qd_t = 0.0
    mp = 0.0
    mi = 0.0
    mf = 0.0
    torque = p[P.shaft_viscous] * omega
    jadd = 0.0
    store = 0.0
    for i in range(z):
        xp = radius * tg * ci
        v = radius * (td * ci - tg * omega * si)
        acc = radius * (tdd * ci - 2.0 * td * omega * si - tg * alpha * si - tg * omega * omega * ci)
        vol = v0 + area * xp
        dvdt = area * v
        if table:
            aa, ab = port_areas_table(phi + step * i, tab_ang, tab_a, tab_b)
        else:
            psi_b = psi - math.pi if psi >= 0.5 * math.pi else psi + math.pi
            aa = port_area_wrapped(psi, p[P.port_angle], p[P.window_angle], p[P.window_area], p[P.groove_angle],
                                   p[P.groove_area], p[P.port_smoothing])
            ab = port_area_wrapped(psi_b, p[P.port_angle], p[P.window_angle], p[P.window_area], p[P.groove_angle],
                                   p[P.groove_area], p[P.port_smoothing])
        pc = x[NX0 + i]
        qa = 0.0
        if aa != 0.0:
            dp = pc - p_a
            qa = cq * aa * dp / math.sqrt(math.sqrt(dp * dp + dpt2))
        qb = 0.0
        if ab != 0.0:
            dp = pc - p_b
            qb = cq * ab * dp / math.sqrt(math.sqrt(dp * dp + dpt2))
        ql = g_leak * (pc - p_case)
        net = -dvdt - qa - qb - ql
        y[NY0 + i], rate = volume_pressure_rate(pc, net, vol, p[P.bulk_modulus], p[P.air_fraction],
                                                p[P.air_reference_pressure], p[P.polytropic_index],
                                                p[P.cavitation_pressure])
        qa_t += qa
        qb_t += qb
        ql_t += ql
        qd_t -= dvdt
        store += rate
        arm = arm_r * ci
        mp += (pc - p_case) * area * arm
        mi += -mass * acc * arm
        jadd += mass * arm * arm
        n_force = (pc - p_case) * area - mass * acc
        fric = mu * softplus(n_force, SLIPPER_FORCE_SMOOTHING_N) + fric_v
        mf -= e_pivot * fric * si * sgn_w
        torque += n_force * (radius * tg * si) + fric * radius * sgn_w
        # next piston: rotate (cos, sin) by 2π/z, advance the wrapped port-frame angle
        ci, si = ci * c_step - si * s_step, si * c_step + ci * s_step
        psi += step
        if psi >= 1.5 * math.pi:
            psi -= 2.0 * math.pi
    y[Y.port_a_flow] = qa_t
    y[Y.port_b_flow] = qb_t
    y[Y.leakage_flow] = ql_t
    y[Y.displacement_flow] = qd_t
    y[Y.compression_flow] = store
    y[Y.moment_pressure] = mp
    y[Y.moment_inertia] = mi
    y[Y.moment_friction] = mf
    y[Y.moment] = mp + mi + mf
    y[Y.shaft_torque] = torque
    y[Y.reflected_inertia] = jadd
    y[Y.shaft_angle] = phi


@kernel
def chambers_rhs(t, x, u, p, y, dx):
    dx[X.shaft_angle] = u[U.speed]
    for i in range(int(p[P.z])):
        dx[NX0 + i] = y[NY0 + i]


@cache
def chambers_spec(z: int):
    """The chamber-set block for ``z`` pistons (one kernel for every z)."""
    layout = Layout(
        HEAD.kind,
        states=HEAD.states + tuple(Var(f"pressure_{i + 1}", "Pa", atol=PRESSURE_ATOL_PA) for i in range(z)),
        inputs=HEAD.inputs,
        outputs=HEAD.outputs + tuple(Var(f"pressure_rate_{i + 1}", "Pa/s") for i in range(z)),
        params=HEAD.params,
    )
    return layout.spec(chambers_out, chambers_rhs, doc=__doc__)


def pump_chambers(params, *, area, v0, leakage, table=None, name: str = "pump", x0=None, **values) -> Block:
    """The chamber set of ``params.pump``; ``area``, ``v0`` and ``leakage`` are derived by the caller
    (:func:`swashplate.systems.pump.pump_model`); ``table``: ``(angles_rad, area_a, area_b)`` of a valve plate."""
    z = int(params.pump.piston_count)
    spec = chambers_spec(z)
    tail = [np.zeros(0)] if table is None else [np.asarray(a, float) for a in table]
    nt = 0 if table is None else len(tail[0])
    head = HEAD.pack(params, area=area, v0=v0, leakage=leakage, n_table=nt, **values)
    return Block(name, spec, np.concatenate([head, *tail]), x0)
