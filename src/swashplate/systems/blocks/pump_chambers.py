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

from ...compile import kernel
from ...physics.fluid import (
    cavitation_factor_slope,
    effective_bulk_modulus_slope,
    sigmoid,
    softplus,
    volume_pressure_rate,
)
from ...physics.pump import (
    _wrap_centered,
    port_area_wrapped_slope,
    port_areas_table,
    port_areas_table_slope,
)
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
def _geometry(p):
    """``(z, A, R, m, p_case, V_0, table?, table angles, port A areas, port B areas)`` from the parameters."""
    nt = int(p[P.n_table])
    return (int(p[P.z]), p[P.area], p[P.radius], p[P.mass], p[P.case_pressure], p[P.v0], p[P.table] == 1.0,
            p[NP0:NP0 + nt], p[NP0 + nt:NP0 + 2 * nt], p[NP0 + 2 * nt:NP0 + 3 * nt])


@kernel
def _inputs(u):
    """``(γ, γ̇, γ̈, ω, ω̇, p_A, p_B)``."""
    return (u[U.angle], u[U.rate], u[U.acceleration], u[U.speed], u[U.shaft_acceleration], u[U.line_a],
            u[U.line_b])


@kernel
def _swash_terms(gamma, gdot, gddot, radius):
    """Per call: ``tan γ``, ``sec²γ``, ``Ṫ``, ``T̈`` (K2, K3) and the moment arm's ``R / cos²γ`` (M1)."""
    tg = math.tan(gamma)
    cg = math.cos(gamma)
    sec2 = 1.0 + tg * tg
    return tg, sec2, gdot * sec2, gddot * sec2 + 2.0 * gdot * gdot * sec2 * tg, radius / (cg * cg)


@kernel
def _loop_start(p, z, phi, omega, radius):
    """Per call: the orifice constant ``C_d sqrt(2/ρ)`` and ``Δp_t²``, the slipper's viscous drag, ``μ``, the pivot
    offset, the leakage conductance; the piston pitch ``2π/z`` and its cos/sin; piston 0's cos/sin and its angle
    in port A's frame."""
    step = 2.0 * math.pi / z
    return (p[P.cd] * math.sqrt(2.0 / p[P.density]), p[P.orifice_transition] * p[P.orifice_transition],
            p[P.slipper_viscous] * abs(omega) * radius, p[P.slipper_mu], p[P.pivot_offset], p[P.leakage], step,
            math.cos(step), math.sin(step), math.cos(phi), math.sin(phi), _wrap_centered(phi - p[P.timing]))


@kernel
def write_totals(y, qa, qb, ql, qd, store, mp, mi, mf, torque, jadd, phi):
    """The chamber set's summed outputs (flows, moment parts and their sum, shaft torque, reflected inertia)."""
    y[Y.port_a_flow] = qa
    y[Y.port_b_flow] = qb
    y[Y.leakage_flow] = ql
    y[Y.displacement_flow] = qd
    y[Y.compression_flow] = store
    y[Y.moment_pressure] = mp
    y[Y.moment_inertia] = mi
    y[Y.moment_friction] = mf
    y[Y.moment] = mp + mi + mf
    y[Y.shaft_torque] = torque
    y[Y.reflected_inertia] = jadd
    y[Y.shaft_angle] = phi


@kernel
def chambers_out(t, x, u, p, y):
    """The chamber loop, arranged to be cheap (same equations as the functions of :mod:`swashplate.physics.pump`,
    same numbers to rounding): the swash angle's ``tan``/``cos`` once per call; ``cos φ_i``, ``sin φ_i`` by
    rotating the first piston's pair by ``2π/z``; the port-frame angle advanced by ``2π/z`` and wrapped by one
    subtraction; the orifice equation skipped for a closed port (it passes exactly 0) and its ``(Δp² + Δp_t²)^¼``
    as two square roots; no array is created."""
    z, area, radius, mass, p_case, v0, table, tab_ang, tab_a, tab_b = _geometry(p)
    phi = x[X.shaft_angle]
    gamma, gdot, gddot, omega, alpha, p_a, p_b = _inputs(u)
    sgn_w = 1.0 if omega >= 0.0 else -1.0
    # per call: the swash angle's functions (K1-K3, M1, T1) and the orifice constant
    tg, sec2, td, tdd, arm_r = _swash_terms(gamma, gdot, gddot, radius)
    cq, dpt2, fric_v, mu, e_pivot, g_leak, step, c_step, s_step, ci, si, psi = _loop_start(p, z, phi, omega, radius)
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
            aa = port_area_wrapped_slope(psi, p[P.port_angle], p[P.window_angle], p[P.window_area],
                                         p[P.groove_angle], p[P.groove_area], p[P.port_smoothing])[0]
            ab = port_area_wrapped_slope(psi_b, p[P.port_angle], p[P.window_angle], p[P.window_area],
                                         p[P.groove_angle], p[P.groove_area], p[P.port_smoothing])[0]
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
    write_totals(y, qa_t, qb_t, ql_t, qd_t, store, mp, mi, mf, torque, jadd, phi)


@kernel
def chambers_rhs(t, x, u, p, y, dx):
    dx[X.shaft_angle] = u[U.speed]
    for i in range(int(p[P.z])):
        dx[NX0 + i] = y[NY0 + i]


@kernel
def chambers_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """Analytic Jacobian of the chamber set, **hand-derived** from :func:`chambers_out` (K1-K3, V1, the orifice,
    the effective bulk modulus and the cavitation clamp, M1, T1 differentiated term by term; tested against finite
    differences in ``tests/test_jacobians.py``). Chamber ``i``'s pressure rate depends on its own pressure, the
    shaft angle and the inputs only, so ``∂f/∂x`` is an arrow: a diagonal plus the shaft-angle column. Fills the
    (zeroed) ``dfdx`` (nx, nx), ``dfdu`` (nx, nu), ``dydx`` (ny, nx), ``dydu`` (ny, nu)."""
    z, area, radius, mass, p_case, v0, table, tab_ang, tab_a, tab_b = _geometry(p)
    phi = x[X.shaft_angle]
    gamma, gdot, gddot, omega, alpha, p_a, p_b = _inputs(u)
    sgn_w = 1.0 if omega >= 0.0 else -1.0
    tg, sec2, td, tdd, arm_r = _swash_terms(gamma, gdot, gddot, radius)
    dsec2 = 2.0 * tg * sec2  # d sec²γ / dγ
    td_g = gdot * dsec2
    tdd_g = gddot * dsec2 + 2.0 * gdot * gdot * (dsec2 * tg + sec2 * sec2)
    tdd_gd = 4.0 * gdot * sec2 * tg
    arm_r_g = 2.0 * arm_r * tg
    cq, dpt2, fric_v, mu, e_pivot, g_leak, step, c_step, s_step, ci, si, psi = _loop_start(p, z, phi, omega, radius)
    fric_v_w = p[P.slipper_viscous] * radius * sgn_w
    XP = X.shaft_angle
    UG, UGD, UGDD, UW, UAL, UA, UB = U.angle, U.rate, U.acceleration, U.speed, U.shaft_acceleration, U.line_a, U.line_b
    for i in range(z):
        c = ci
        s = si
        xp = radius * tg * c
        xp_p = -radius * tg * s
        xp_g = radius * sec2 * c
        v_p = radius * (-td * s - tg * omega * c)
        v_g = radius * (td_g * c - sec2 * omega * s)
        v_gd = radius * sec2 * c
        v_w = -radius * tg * s
        v = radius * (td * c - tg * omega * s)
        acc = radius * (tdd * c - 2.0 * td * omega * s - tg * alpha * s - tg * omega * omega * c)
        acc_p = radius * (-tdd * s - 2.0 * td * omega * c - tg * alpha * c + tg * omega * omega * s)
        acc_g = radius * (tdd_g * c - 2.0 * td_g * omega * s - sec2 * alpha * s - sec2 * omega * omega * c)
        acc_gd = radius * (tdd_gd * c - 2.0 * sec2 * omega * s)
        acc_gdd = radius * sec2 * c
        acc_w = radius * (-2.0 * td * s - 2.0 * tg * omega * c)
        acc_al = -radius * tg * s
        vol = v0 + area * xp
        if table:
            aa, ab, daa, dab = port_areas_table_slope(phi + step * i, tab_ang, tab_a, tab_b)
        else:
            psi_b = psi - math.pi if psi >= 0.5 * math.pi else psi + math.pi
            aa, daa = port_area_wrapped_slope(psi, p[P.port_angle], p[P.window_angle], p[P.window_area],
                                              p[P.groove_angle], p[P.groove_area], p[P.port_smoothing])
            ab, dab = port_area_wrapped_slope(psi_b, p[P.port_angle], p[P.window_angle], p[P.window_area],
                                              p[P.groove_angle], p[P.groove_area], p[P.port_smoothing])
        pc = x[NX0 + i]
        col = NX0 + i
        dp = pc - p_a
        sq = math.sqrt(math.sqrt(dp * dp + dpt2))
        qa = cq * aa * dp / sq
        qa_dp = cq * aa / sq * (1.0 - 0.5 * dp * dp / (dp * dp + dpt2))
        qa_p = cq * dp / sq * daa
        dp = pc - p_b
        sq = math.sqrt(math.sqrt(dp * dp + dpt2))
        qb = cq * ab * dp / sq
        qb_dp = cq * ab / sq * (1.0 - 0.5 * dp * dp / (dp * dp + dpt2))
        qb_p = cq * dp / sq * dab
        ql = g_leak * (pc - p_case)
        net = -area * v - qa - qb - ql
        net_p = -area * v_p - qa_p - qb_p
        net_i = -qa_dp - qb_dp - g_leak
        k, k_i = effective_bulk_modulus_slope(pc, p[P.bulk_modulus], p[P.air_fraction], p[P.air_reference_pressure],
                                              p[P.polytropic_index], p[P.cavitation_pressure])
        cf, cf_i = cavitation_factor_slope(pc, net, p[P.cavitation_pressure])
        rate = net * cf
        kv = k / vol
        # pressure rate r_i = K/V * rate: rows NY0 + i of y and NX0 + i of f
        r_p = kv * net_p * cf - kv / vol * area * xp_p * rate
        r_i = k_i / vol * rate + kv * (net_i * cf + net * cf_i)
        r_g = -kv * area * v_g * cf - kv / vol * area * xp_g * rate
        r_gd = -kv * area * v_gd * cf
        r_w = -kv * area * v_w * cf
        r_pa = kv * qa_dp * cf
        r_pb = kv * qb_dp * cf
        row = NY0 + i
        dydx[row, XP] = r_p
        dydx[row, col] = r_i
        dydu[row, UG] = r_g
        dydu[row, UGD] = r_gd
        dydu[row, UW] = r_w
        dydu[row, UA] = r_pa
        dydu[row, UB] = r_pb
        dfdx[col, XP] = r_p
        dfdx[col, col] = r_i
        dfdu[col, UG] = r_g
        dfdu[col, UGD] = r_gd
        dfdu[col, UW] = r_w
        dfdu[col, UA] = r_pa
        dfdu[col, UB] = r_pb
        # flows
        dydx[Y.port_a_flow, XP] += qa_p
        dydx[Y.port_a_flow, col] = qa_dp
        dydu[Y.port_a_flow, UA] -= qa_dp
        dydx[Y.port_b_flow, XP] += qb_p
        dydx[Y.port_b_flow, col] = qb_dp
        dydu[Y.port_b_flow, UB] -= qb_dp
        dydx[Y.leakage_flow, col] = g_leak
        dydx[Y.displacement_flow, XP] -= area * v_p
        dydu[Y.displacement_flow, UG] -= area * v_g
        dydu[Y.displacement_flow, UGD] -= area * v_gd
        dydu[Y.displacement_flow, UW] -= area * v_w
        dydx[Y.compression_flow, XP] += net_p * cf
        dydx[Y.compression_flow, col] = net_i * cf + net * cf_i
        dydu[Y.compression_flow, UG] -= area * v_g * cf
        dydu[Y.compression_flow, UGD] -= area * v_gd * cf
        dydu[Y.compression_flow, UW] -= area * v_w * cf
        dydu[Y.compression_flow, UA] += qa_dp * cf
        dydu[Y.compression_flow, UB] += qb_dp * cf
        # moments (M1) and shaft torque (T1)
        arm = arm_r * c
        arm_p = -arm_r * s
        arm_g = arm_r_g * c
        dpc = pc - p_case
        dydx[Y.moment_pressure, XP] += dpc * area * arm_p
        dydx[Y.moment_pressure, col] = area * arm
        dydu[Y.moment_pressure, UG] += dpc * area * arm_g
        dydx[Y.moment_inertia, XP] -= mass * (acc_p * arm + acc * arm_p)
        dydu[Y.moment_inertia, UG] -= mass * (acc_g * arm + acc * arm_g)
        dydu[Y.moment_inertia, UGD] -= mass * acc_gd * arm
        dydu[Y.moment_inertia, UGDD] -= mass * acc_gdd * arm
        dydu[Y.moment_inertia, UW] -= mass * acc_w * arm
        dydu[Y.moment_inertia, UAL] -= mass * acc_al * arm
        dydx[Y.reflected_inertia, XP] += 2.0 * mass * arm * arm_p
        dydu[Y.reflected_inertia, UG] += 2.0 * mass * arm * arm_g
        n_force = dpc * area - mass * acc
        fric = mu * softplus(n_force, SLIPPER_FORCE_SMOOTHING_N) + fric_v
        mu_s = mu * sigmoid(n_force, SLIPPER_FORCE_SMOOTHING_N)  # d fric / d N
        f_p = -mass * acc_p * mu_s
        f_i = area * mu_s
        f_g = -mass * acc_g * mu_s
        f_gd = -mass * acc_gd * mu_s
        f_gdd = -mass * acc_gdd * mu_s
        f_w = -mass * acc_w * mu_s + fric_v_w
        f_al = -mass * acc_al * mu_s
        ef = -e_pivot * sgn_w
        dydx[Y.moment_friction, XP] += ef * (f_p * s + fric * c)
        dydx[Y.moment_friction, col] = ef * f_i * s
        dydu[Y.moment_friction, UG] += ef * f_g * s
        dydu[Y.moment_friction, UGD] += ef * f_gd * s
        dydu[Y.moment_friction, UGDD] += ef * f_gdd * s
        dydu[Y.moment_friction, UW] += ef * f_w * s
        dydu[Y.moment_friction, UAL] += ef * f_al * s
        ta = radius * tg * s  # torque arm
        rs = radius * sgn_w
        dydx[Y.shaft_torque, XP] += -mass * acc_p * ta + n_force * radius * tg * c + f_p * rs
        dydx[Y.shaft_torque, col] = area * ta + f_i * rs
        dydu[Y.shaft_torque, UG] += -mass * acc_g * ta + n_force * radius * sec2 * s + f_g * rs
        dydu[Y.shaft_torque, UGD] += -mass * acc_gd * ta + f_gd * rs
        dydu[Y.shaft_torque, UGDD] += -mass * acc_gdd * ta + f_gdd * rs
        dydu[Y.shaft_torque, UW] += -mass * acc_w * ta + f_w * rs
        dydu[Y.shaft_torque, UAL] += -mass * acc_al * ta + f_al * rs
        ci, si = ci * c_step - si * s_step, si * c_step + ci * s_step
        psi += step
        if psi >= 1.5 * math.pi:
            psi -= 2.0 * math.pi
    dydu[Y.shaft_torque, UW] += p[P.shaft_viscous]
    for j in range(dydx.shape[1]):
        dydx[Y.moment, j] = dydx[Y.moment_pressure, j] + dydx[Y.moment_inertia, j] + dydx[Y.moment_friction, j]
    for j in range(dydu.shape[1]):
        dydu[Y.moment, j] = dydu[Y.moment_pressure, j] + dydu[Y.moment_inertia, j] + dydu[Y.moment_friction, j]
    dydx[Y.shaft_angle, XP] = 1.0
    dfdu[X.shaft_angle, UW] = 1.0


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
    return layout.spec(chambers_out, chambers_rhs, doc=__doc__, jacobian=chambers_jacobian)


def pump_chambers(params, *, area, v0, leakage, table=None, name: str = "pump", x0=None, **values) -> Block:
    """The chamber set of ``params.pump``; ``area``, ``v0`` and ``leakage`` are derived by the caller
    (:func:`swashplate.systems.models.pump.pump_model`); ``table``: ``(angles_rad, area_a, area_b)`` of a valve plate."""
    z = int(params.pump.piston_count)
    spec = chambers_spec(z)
    tail = [np.zeros(0)] if table is None else [np.asarray(a, float) for a in table]
    nt = 0 if table is None else len(tail[0])
    head = HEAD.pack(params, area=area, v0=v0, leakage=leakage, n_table=nt, **values)
    return Block(name, spec, np.concatenate([head, *tail]), x0)
