"""The axial piston pump and its closed circuit assembled into one :class:`~swashplate.solve.OdeSystem`.

Arrangement (over-centre): a **closed circuit with two main lines A and B**. The valve plate's port A faces the
pistons on ``0 < φ_i < π`` (see :mod:`swashplate.physics.pump`), so at a positive swash angle A is the delivery
line and B the suction line; at a negative angle the roles swap and the flow reverses, passing smoothly through
zero with the angle. Between the lines sits the load (an orifice sized for the working pressure, or a loading
relief valve), two cross-port relief valves (A→B, B→A), and two make-up check valves from the charge supply at
``charge_pressure_pa`` (set it to 0.1 MPa for suction at tank). Leakage goes to the case.

State layout (SI)::

    y[0]            shaft angle φ                           rad   atol 1e-7
    y[1 .. z]       chamber pressures p_1 .. p_z             Pa    atol 1e2  (piston i at φ + 2π(i-1)/z)
    y[z+1]          line A pressure p_A                     Pa    atol 1e2
    y[z+2]          line B pressure p_B                     Pa    atol 1e2
    y[z+3 .. z+6]   (accumulate=True only) ∫ piston displacement flow, ∫ port A flow, ∫ port B flow,
                    ∫ leakage, m³, atol 1e-12

Chamber continuity (Merritt 1967, §2.4), with the bulk modulus of :func:`~swashplate.physics.fluid.effective_bulk_modulus`
and the cavitation clamp of :func:`~swashplate.physics.fluid.cavitation_factor`::

    (V_i / K(p_i)) dp_i/dt = -dV_i/dt - Q_A,i - Q_B,i - Q_leak,i
    (V_L / K(p_A)) dp_A/dt = Σ Q_A,i - Q_load - Q_relief,AB + Q_check,A           (and the mirror for B)

Coupling API (for the electromechanical system, one RHS): :func:`pump_chambers` gives the chamber
derivatives, port flows, the swash moment and shaft torque for given pump states, shaft angle/speed and swash
angle/rate; :func:`pump_lines` the line derivatives. Pass ``gddot = 0`` and add the returned reflected piston
inertia ``J_add`` to the swash plate's inertia: the pistons' axial inertia then enters the swash plate equation
implicitly, with no algebraic loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numba import njit

from ..errors import ConfigError, DataError
from ..physics.fluid import (
    cavitation_factor,
    effective_bulk_modulus,
    laminar_annulus_conductance,
    orifice_flow,
    slipper_conductance,
    smooth_valve_flow,
    softplus,
)
from ..physics.pump import (
    geometric_displacement,
    moment_arm,
    piston_area,
    piston_force,
    piston_kinematics,
    port_areas_geometric,
    port_areas_table,
    torque_arm,
)
from .ode_system import OdeSystem

__all__ = [
    "SwashInput",
    "PumpModel",
    "pump_model",
    "pump_system",
    "pump_chambers",
    "pump_lines",
    "pump_rhs",
    "pump_signals",
    "LumpedMoment",
    "lumped_moment_from_result",
]

# ---- packed parameter vector: indices (module constants, compile-time for numba) ----
Z, AREA, RADIUS, V0, MASS, P_CASE, MU_SLIP, C_SLIP, E_PIVOT, C_SHAFT, G_LEAK = range(11)
VP_KIND, PORT_ANGLE, WINDOW_ANGLE, WINDOW_AREA, GROOVE_ANGLE, GROOVE_AREA, TIMING, EPS, CD = range(11, 20)
RHO, K_L, AIR, P_AIR_REF, N_POLY, P_CAV, DP_T = range(20, 27)
V_LINE, P_CHARGE, G_CHECK, LOAD_KIND, LOAD_CDA, P_SET, G_LOAD, P_RELIEF, G_RELIEF, W_VALVE = range(27, 37)
SPEED_KIND, OMEGA, SWASH_KIND, G0, G1, T0, T1, ACCUM = range(37, 45)
N_PARAMS = 45

_STATE_ATOL_PA = 1e2
_STATE_ATOL_RAD = 1e-7
_STATE_ATOL_M3 = 1e-12

# ---- inputs ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SwashInput:
    """Swash angle as a function of time: ``constant``, ``ramp`` (cosine blend, continuous rate), ``sine`` or
    ``table`` (linear interpolation of ``(time_s, angle_rad)``; the rate is piecewise constant)."""

    kind: str = "constant"
    angle_rad: float = 0.0
    end_angle_rad: float = 0.0
    start_s: float = 0.0
    end_s: float = 0.0
    amplitude_rad: float = 0.0
    frequency_hz: float = 0.0
    table_time_s: tuple[float, ...] = ()
    table_angle_rad: tuple[float, ...] = ()

    @staticmethod
    def constant(angle_rad: float) -> SwashInput:
        return SwashInput("constant", angle_rad=angle_rad)

    @staticmethod
    def ramp(from_rad: float, to_rad: float, start_s: float, end_s: float) -> SwashInput:
        if not end_s > start_s:
            raise ConfigError(f"swash ramp end_s = {end_s}: must be after start_s = {start_s}")
        return SwashInput("ramp", angle_rad=from_rad, end_angle_rad=to_rad, start_s=start_s, end_s=end_s)

    @staticmethod
    def sine(mean_rad: float, amplitude_rad: float, frequency_hz: float) -> SwashInput:
        return SwashInput("sine", angle_rad=mean_rad, amplitude_rad=amplitude_rad, frequency_hz=frequency_hz)

    @staticmethod
    def table(time_s, angle_rad) -> SwashInput:
        t = tuple(float(v) for v in time_s)
        g = tuple(float(v) for v in angle_rad)
        if len(t) < 2 or len(t) != len(g) or any(b <= a for a, b in zip(t[:-1], t[1:], strict=True)):
            raise ConfigError("swash table: need >= 2 rows of strictly increasing time_s with one angle each")
        return SwashInput("table", table_time_s=t, table_angle_rad=g)

    def max_abs_angle(self) -> float:
        if self.kind == "constant":
            return abs(self.angle_rad)
        if self.kind == "ramp":
            return max(abs(self.angle_rad), abs(self.end_angle_rad))
        if self.kind == "sine":
            return abs(self.angle_rad) + abs(self.amplitude_rad)
        return max(abs(g) for g in self.table_angle_rad)

    def breakpoints(self) -> tuple[float, ...]:
        if self.kind == "ramp":
            return (self.start_s, self.end_s)
        if self.kind == "table":
            return self.table_time_s
        return ()


@njit(cache=True)
def _interp(t: float, tt: np.ndarray, vv: np.ndarray) -> tuple[float, float]:
    """Linear interpolation value and slope, held constant outside the table."""
    n = tt.shape[0]
    if t <= tt[0]:
        return vv[0], 0.0
    if t >= tt[n - 1]:
        return vv[n - 1], 0.0
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if tt[mid] <= t:
            lo = mid
        else:
            hi = mid
    s = (vv[hi] - vv[lo]) / (tt[hi] - tt[lo])
    return vv[lo] + s * (t - tt[lo]), s


@njit(cache=True)
def swash_input(t: float, P: np.ndarray, st: np.ndarray, sv: np.ndarray) -> tuple[float, float, float]:
    """Swash angle, rate and acceleration ``(γ, γ̇, γ̈)`` at time ``t`` from the packed input description."""
    kind = int(P[SWASH_KIND])
    if kind == 0:
        return P[G0], 0.0, 0.0
    if kind == 1:
        t0 = P[T0]
        t1 = P[T1]
        dg = P[G1] - P[G0]
        if t <= t0:
            return P[G0], 0.0, 0.0
        if t >= t1:
            return P[G1], 0.0, 0.0
        d = t1 - t0
        s = (t - t0) / d
        g = P[G0] + dg * 0.5 * (1.0 - math.cos(math.pi * s))
        gd = dg * 0.5 * math.pi / d * math.sin(math.pi * s)
        gdd = dg * 0.5 * (math.pi / d) ** 2 * math.cos(math.pi * s)
        return g, gd, gdd
    if kind == 2:
        w = 2.0 * math.pi * P[T0]
        return P[G0] + P[G1] * math.sin(w * t), P[G1] * w * math.cos(w * t), -P[G1] * w * w * math.sin(w * t)
    g, gd = _interp(t, st, sv)
    return g, gd, 0.0


@njit(cache=True)
def speed_input(t: float, P: np.ndarray, wt: np.ndarray, wv: np.ndarray) -> tuple[float, float]:
    """Shaft speed and acceleration ``(ω, ω̇)``: constant, or a table interpolated linearly."""
    if int(P[SPEED_KIND]) == 0:
        return P[OMEGA], 0.0
    return _interp(t, wt, wv)


# ---- kernels --------------------------------------------------------------------------------------------


@njit(cache=True)
def pump_chambers(
    phi: float,
    omega: float,
    alpha: float,
    gamma: float,
    gdot: float,
    gddot: float,
    pch: np.ndarray,
    p_a: float,
    p_b: float,
    P: np.ndarray,
    tab_ang: np.ndarray,
    tab_a: np.ndarray,
    tab_b: np.ndarray,
    dpch: np.ndarray,
):
    """Chamber pressure derivatives (written into ``dpch``) and the pump's totals.

    Returns ``(Q_A, Q_B, Q_leak, Q_disp, M_pressure, M_inertia, M_friction, T_shaft, J_add, Q_store)``:
    flows out of the chambers into port A, port B and the case, the pistons' displacement flow
    ``-Σ dV_i/dt``, the swash moment's pressure, inertia and slipper-friction parts (N·m, positive increases
    γ), the shaft torque (N·m), the pistons' inertia reflected to the swash pivot
    ``J_add = Σ m (R cos φ_i / cos²γ)²`` (kg·m²; the part of ``M_inertia`` proportional to ``γ̈`` is
    ``-J_add γ̈``), and the compression storage rate ``Σ (V_i/K_i) dp_i/dt`` (m³/s).
    """
    z = int(P[Z])
    area = P[AREA]
    radius = P[RADIUS]
    mass = P[MASS]
    p_case = P[P_CASE]
    table = int(P[VP_KIND]) == 1
    sgn_w = 1.0 if omega >= 0.0 else -1.0
    qa_t = 0.0
    qb_t = 0.0
    ql_t = 0.0
    qd_t = 0.0
    mp = 0.0
    mi = 0.0
    mf = 0.0
    torque = P[C_SHAFT] * omega
    jadd = 0.0
    store = 0.0
    step = 2.0 * math.pi / z
    for i in range(z):
        phii = phi + step * i
        x, v, acc = piston_kinematics(phii, omega, alpha, gamma, gdot, gddot, radius)
        vol = P[V0] + area * x
        dvdt = area * v
        if table:
            aa, ab = port_areas_table(phii, tab_ang, tab_a, tab_b)
        else:
            aa, ab = port_areas_geometric(
                phii, P[TIMING], P[PORT_ANGLE], P[WINDOW_ANGLE], P[WINDOW_AREA], P[GROOVE_ANGLE], P[GROOVE_AREA], P[EPS]
            )
        p = pch[i]
        qa = orifice_flow(p - p_a, P[CD] * aa, P[RHO], P[DP_T])
        qb = orifice_flow(p - p_b, P[CD] * ab, P[RHO], P[DP_T])
        ql = P[G_LEAK] * (p - p_case)
        net = -dvdt - qa - qb - ql
        k = effective_bulk_modulus(p, P[K_L], P[AIR], P[P_AIR_REF], P[N_POLY], P[P_CAV])
        rate = net * cavitation_factor(p, net, P[P_CAV])
        dpch[i] = k / vol * rate
        qa_t += qa
        qb_t += qb
        ql_t += ql
        qd_t -= dvdt
        store += rate
        arm = moment_arm(phii, gamma, radius)
        fp = (p - p_case) * area
        fi = -mass * acc
        mp += fp * arm
        mi += fi * arm
        jadd += mass * arm * arm
        n_force = piston_force(p, p_case, area, mass, acc)
        fric = P[MU_SLIP] * math.sqrt(n_force * n_force + 1.0) + P[C_SLIP] * abs(omega) * radius
        mf -= P[E_PIVOT] * fric * math.sin(phii) * sgn_w
        torque += n_force * torque_arm(phii, gamma, radius) + fric * radius * sgn_w
    return qa_t, qb_t, ql_t, qd_t, mp, mi, mf, torque, jadd, store


@njit(cache=True)
def pump_lines(p_a: float, p_b: float, q_a: float, q_b: float, P: np.ndarray):
    """Line pressure derivatives and valve flows of the closed circuit.

    Returns ``(dp_A/dt, dp_B/dt, Q_load, Q_relief, Q_check_A, Q_check_B)``; ``Q_load`` and ``Q_relief`` are
    positive from A to B, the check-valve flows positive into the line.
    """
    w = P[W_VALVE]
    dp = p_a - p_b
    if int(P[LOAD_KIND]) == 0:
        q_load = orifice_flow(dp, P[LOAD_CDA], P[RHO], P[DP_T])
    else:
        q_load = P[G_LOAD] * (softplus(dp - P[P_SET], w) - softplus(-dp - P[P_SET], w))
    q_rel = smooth_valve_flow(dp, P[P_RELIEF], P[G_RELIEF], w) - smooth_valve_flow(-dp, P[P_RELIEF], P[G_RELIEF], w)
    q_ca = smooth_valve_flow(P[P_CHARGE] - p_a, 0.0, P[G_CHECK], w)
    q_cb = smooth_valve_flow(P[P_CHARGE] - p_b, 0.0, P[G_CHECK], w)
    net_a = q_a - q_load - q_rel + q_ca
    net_b = q_b + q_load + q_rel + q_cb
    ka = effective_bulk_modulus(p_a, P[K_L], P[AIR], P[P_AIR_REF], P[N_POLY], P[P_CAV])
    kb = effective_bulk_modulus(p_b, P[K_L], P[AIR], P[P_AIR_REF], P[N_POLY], P[P_CAV])
    dpa = ka / P[V_LINE] * net_a * cavitation_factor(p_a, net_a, P[P_CAV])
    dpb = kb / P[V_LINE] * net_b * cavitation_factor(p_b, net_b, P[P_CAV])
    return dpa, dpb, q_load, q_rel, q_ca, q_cb


@njit(cache=True)
def pump_rhs(
    t: float,
    y: np.ndarray,
    dy: np.ndarray,
    P: np.ndarray,
    tab_ang: np.ndarray,
    tab_a: np.ndarray,
    tab_b: np.ndarray,
    st: np.ndarray,
    sv: np.ndarray,
    wt: np.ndarray,
    wv: np.ndarray,
) -> None:
    """In-place right-hand side of the pump + circuit over the state layout of this module."""
    z = int(P[Z])
    omega, alpha = speed_input(t, P, wt, wv)
    gamma, gdot, gddot = swash_input(t, P, st, sv)
    pch = y[1 : z + 1]
    p_a = y[z + 1]
    p_b = y[z + 2]
    dpch = dy[1 : z + 1]
    qa, qb, ql, qd, mp, mi, mf, tq, jadd, store = pump_chambers(
        y[0], omega, alpha, gamma, gdot, gddot, pch, p_a, p_b, P, tab_ang, tab_a, tab_b, dpch
    )
    dy[0] = omega
    dpa, dpb, q_load, q_rel, q_ca, q_cb = pump_lines(p_a, p_b, qa, qb, P)
    dy[z + 1] = dpa
    dy[z + 2] = dpb
    if P[ACCUM] > 0.5:
        dy[z + 3] = qd
        dy[z + 4] = qa
        dy[z + 5] = qb
        dy[z + 6] = ql


@njit(cache=True)
def _rhs_alloc(t, y, P, tab_ang, tab_a, tab_b, st, sv, wt, wv):
    dy = np.zeros_like(y)
    pump_rhs(t, y, dy, P, tab_ang, tab_a, tab_b, st, sv, wt, wv)
    return dy


@njit(cache=True)
def pump_jacobian(t, y, P, tab_ang, tab_a, tab_b, st, sv, wt, wv, atol):
    """Forward-difference Jacobian ``∂f/∂y`` of :func:`pump_rhs`, computed in one compiled call.

    Step ``h_j = max(1e-7 |y_j|, 0.1 atol_j)``. Handing this to the integrator (``jac=``) replaces ``n + 1``
    Python-level right-hand side calls per Jacobian by one call.
    """
    n = y.shape[0]
    f0 = np.zeros(n)
    f1 = np.zeros(n)
    pump_rhs(t, y, f0, P, tab_ang, tab_a, tab_b, st, sv, wt, wv)
    J = np.empty((n, n))
    yy = y.copy()
    for j in range(n):
        h = max(1e-7 * abs(y[j]), 0.1 * atol[j])
        yy[j] = y[j] + h
        pump_rhs(t, yy, f1, P, tab_ang, tab_a, tab_b, st, sv, wt, wv)
        for i in range(n):
            J[i, j] = (f1[i] - f0[i]) / h
        yy[j] = y[j]
    return J


#: Columns of :func:`pump_signals`.
SIGNAL_COLUMNS = (
    "port_a_flow_m3_s",
    "port_b_flow_m3_s",
    "leakage_flow_m3_s",
    "displacement_flow_m3_s",
    "swash_moment_pressure_nm",
    "swash_moment_inertia_nm",
    "swash_moment_friction_nm",
    "shaft_torque_nm",
    "piston_inertia_at_pivot_kg_m2",
    "compression_flow_m3_s",
    "load_flow_m3_s",
    "relief_flow_m3_s",
    "check_flow_a_m3_s",
    "check_flow_b_m3_s",
    "swash_angle_rad",
    "swash_rate_rad_s",
    "shaft_speed_rad_s",
)


@njit(cache=True)
def pump_signals(t, Y, P, tab_ang, tab_a, tab_b, st, sv, wt, wv) -> np.ndarray:
    """Output signals at sampled states ``Y`` (n_states, n_t): array (n_t, len(SIGNAL_COLUMNS))."""
    z = int(P[Z])
    n = t.shape[0]
    out = np.empty((n, 17))
    dpch = np.empty(z)
    pch = np.empty(z)
    for k in range(n):
        omega, alpha = speed_input(t[k], P, wt, wv)
        gamma, gdot, gddot = swash_input(t[k], P, st, sv)
        for i in range(z):
            pch[i] = Y[1 + i, k]
        p_a = Y[z + 1, k]
        p_b = Y[z + 2, k]
        qa, qb, ql, qd, mp, mi, mf, tq, jadd, store = pump_chambers(
            Y[0, k], omega, alpha, gamma, gdot, gddot, pch, p_a, p_b, P, tab_ang, tab_a, tab_b, dpch
        )
        dpa, dpb, q_load, q_rel, q_ca, q_cb = pump_lines(p_a, p_b, qa, qb, P)
        vals = (qa, qb, ql, qd, mp, mi, mf, tq, jadd, store, q_load, q_rel, q_ca, q_cb, gamma, gdot, omega)
        for j in range(17):
            out[k, j] = vals[j]
    return out


# ---- model assembly -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PumpModel:
    """Everything the kernels need: the packed parameter vector and the input/valve-plate tables."""

    z: int
    P: np.ndarray
    tab_ang: np.ndarray
    tab_a: np.ndarray
    tab_b: np.ndarray
    swash_t: np.ndarray
    swash_v: np.ndarray
    speed_t: np.ndarray
    speed_v: np.ndarray
    displacement_m3: float
    swash: SwashInput
    accumulate: bool
    metadata: dict = field(default_factory=dict)

    @property
    def arrays(self) -> tuple[np.ndarray, ...]:
        """The kernel's array arguments after ``P``: valve-plate table, swash table, speed table."""
        return (self.tab_ang, self.tab_a, self.tab_b, self.swash_t, self.swash_v, self.speed_t, self.speed_v)

    @property
    def n_states(self) -> int:
        return 1 + self.z + 2 + (4 if self.accumulate else 0)

    def state_index(self, name: str) -> int:
        return self.state_names().index(name)

    def state_names(self) -> tuple[str, ...]:
        names = ["shaft_angle_rad"] + [f"chamber_pressure_{i + 1}_pa" for i in range(self.z)]
        names += ["line_a_pressure_pa", "line_b_pressure_pa"]
        if self.accumulate:
            names += ["displaced_volume_m3", "port_a_volume_m3", "port_b_volume_m3", "leakage_volume_m3"]
        return tuple(names)


def _resolve(path_str: str, source: str) -> Path:
    p = Path(path_str)
    if not p.is_absolute() and source and Path(source).is_file():
        p = Path(source).parent / p
    return p


def _valve_table(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    from ..io import read_csv_columns

    cols = read_csv_columns(path, ("angle_deg", "area_suction_m2", "area_delivery_m2"))
    ang = np.deg2rad(cols["angle_deg"])
    if np.any(np.diff(ang) <= 0) or ang[0] < 0 or ang[-1] >= 2 * math.pi:
        raise DataError(f"{path}: angle_deg must increase strictly within [0, 360)")
    if np.any(cols["area_suction_m2"] < 0) or np.any(cols["area_delivery_m2"] < 0):
        raise DataError(f"{path}: areas must be >= 0 m^2")
    return ang, np.ascontiguousarray(cols["area_delivery_m2"]), np.ascontiguousarray(cols["area_suction_m2"])


def pump_model(
    params,
    *,
    swash: SwashInput | float | None = None,
    speed_rad_s: float | None = None,
    delivery_pressure_pa: float | None = None,
    accumulate: bool = False,
    leakage: bool | None = None,
) -> PumpModel:
    """Pack the pump, valve plate, fluid and circuit sections of ``params`` for the kernels.

    ``swash``: a :class:`SwashInput` or a constant angle in rad (default: ``swash_plate.max_angle_rad``).
    ``speed_rad_s`` and ``delivery_pressure_pa`` override the circuit section; ``leakage=False`` turns
    leakage off. The load orifice is sized so that the theoretical flow at the largest swash angle of the
    input drops ``delivery_pressure - charge_pressure`` across it (the actual flow is lower by the volumetric
    losses, and so is the pressure: about 32 MPa for 35 at 18 deg); the loading valve (``load_kind =
    "relief"``) holds the line at ``delivery_pressure`` (its setting is lowered by the override at that flow).
    """
    pu, vp, fl, ci = params.pump, params.valve_plate, params.fluid, params.circuit
    gmax = params.swash_plate.max_angle_rad
    if swash is None:
        swash = SwashInput.constant(gmax)
    elif not isinstance(swash, SwashInput):
        swash = SwashInput.constant(float(swash))
    if swash.max_abs_angle() > gmax + 1e-9:
        raise ConfigError(
            f"swash angle {math.degrees(swash.max_abs_angle()):.4g} deg: beyond swash_plate.max_angle_rad = "
            f"{math.degrees(gmax):.4g} deg; command at most that"
        )
    omega = ci.shaft_speed_rad_s if speed_rad_s is None else float(speed_rad_s)
    if not (math.isfinite(omega) and omega >= 0):
        raise ConfigError(f"shaft speed {omega!r} rad/s: must be a finite number >= 0")
    p_set = ci.delivery_pressure_pa if delivery_pressure_pa is None else float(delivery_pressure_pa)
    if not (math.isfinite(p_set) and ci.charge_pressure_pa < p_set < ci.relief_pressure_pa):
        raise ConfigError(
            f"delivery pressure {p_set / 1e6:.4g} MPa: must lie between circuit.charge_pressure_pa "
            f"({ci.charge_pressure_pa / 1e6:g} MPa) and circuit.relief_pressure_pa ({ci.relief_pressure_pa / 1e6:g} MPa)"
        )
    z = pu.piston_count
    area = piston_area(pu.piston_diameter_m)
    R = pu.pitch_radius_m
    disp = geometric_displacement(z, pu.piston_diameter_m, R, gmax)

    if leakage is False or pu.leakage_model == "off":
        g_leak = 0.0
    elif pu.leakage_model == "lumped":
        g_leak = pu.chamber_leakage_m3_s_per_pa
    else:
        g_leak = laminar_annulus_conductance(
            pu.piston_diameter_m, pu.piston_clearance_m, pu.piston_gap_length_m, fl.viscosity_pa_s, pu.piston_eccentricity
        )
        if pu.slipper_gap_m > 0:
            g_leak += slipper_conductance(
                pu.slipper_gap_m, pu.slipper_inner_radius_m, pu.slipper_outer_radius_m, fl.viscosity_pa_s
            )

    if vp.kind == "table":
        tab_ang, tab_a, tab_b = _valve_table(_resolve(vp.table_csv, params.source))
    else:
        tab_ang, tab_a, tab_b = np.zeros(2), np.zeros(2), np.zeros(2)

    speed_t, speed_v = np.zeros(2), np.zeros(2)
    speed_kind = 0
    if ci.speed_table_csv and speed_rad_s is None:
        from ..io import read_csv_columns

        path = _resolve(ci.speed_table_csv, params.source)
        cols = read_csv_columns(path, ("time_s", "speed_rpm"))
        if len(cols["time_s"]) < 2 or np.any(np.diff(cols["time_s"]) <= 0):
            raise DataError(f"{path}: time_s must increase strictly (at least 2 rows)")
        speed_t = np.ascontiguousarray(cols["time_s"])
        speed_v = np.ascontiguousarray(cols["speed_rpm"] * math.pi / 30.0)
        speed_kind = 1

    g_size = swash.max_abs_angle()
    q_size = z * area * 2 * R * math.tan(g_size) * omega / (2 * math.pi)
    load_cda = q_size / math.sqrt(2 * (p_set - ci.charge_pressure_pa) / fl.density_kg_m3)

    P = np.zeros(N_PARAMS)
    P[Z] = z
    P[AREA] = area
    P[RADIUS] = R
    P[V0] = pu.dead_volume_m3 + area * R * math.tan(gmax)
    P[MASS] = pu.piston_mass_kg
    P[P_CASE] = ci.case_pressure_pa
    P[MU_SLIP] = pu.slipper_friction_coefficient
    P[C_SLIP] = pu.slipper_viscous_n_s_per_m
    P[E_PIVOT] = pu.pivot_offset_m
    P[C_SHAFT] = pu.shaft_viscous_nm_s_per_rad
    P[G_LEAK] = g_leak
    P[VP_KIND] = 1.0 if vp.kind == "table" else 0.0
    P[PORT_ANGLE] = vp.port_angle_rad
    P[WINDOW_ANGLE] = vp.window_angle_rad
    P[WINDOW_AREA] = vp.window_area_m2
    P[GROOVE_ANGLE] = vp.groove_angle_rad
    P[GROOVE_AREA] = vp.groove_area_m2
    P[TIMING] = vp.timing_offset_rad
    P[EPS] = vp.smoothing_rad
    P[CD] = vp.discharge_coefficient
    P[RHO] = fl.density_kg_m3
    P[K_L] = fl.bulk_modulus_pa
    P[AIR] = fl.air_fraction
    P[P_AIR_REF] = fl.air_reference_pressure_pa
    P[N_POLY] = fl.polytropic_index
    P[P_CAV] = fl.cavitation_pressure_pa
    P[DP_T] = fl.orifice_transition_pa
    P[V_LINE] = ci.line_volume_m3
    P[P_CHARGE] = ci.charge_pressure_pa
    P[G_CHECK] = ci.check_valve_gain_m3_s_per_pa
    P[LOAD_KIND] = 0.0 if ci.load_kind == "orifice" else 1.0
    P[LOAD_CDA] = load_cda
    # loading valve: its setting is lowered by the override at the sizing flow, so the line sits at p_set
    P[P_SET] = max(p_set - ci.charge_pressure_pa - q_size / ci.load_valve_gain_m3_s_per_pa, 0.0)
    P[G_LOAD] = ci.load_valve_gain_m3_s_per_pa
    P[P_RELIEF] = ci.relief_pressure_pa - ci.charge_pressure_pa
    P[G_RELIEF] = ci.relief_gain_m3_s_per_pa
    P[W_VALVE] = ci.valve_smoothing_pa
    P[SPEED_KIND] = speed_kind
    P[OMEGA] = omega
    swash_t, swash_v = np.zeros(2), np.zeros(2)
    if swash.kind == "constant":
        P[SWASH_KIND], P[G0] = 0, swash.angle_rad
    elif swash.kind == "ramp":
        P[SWASH_KIND], P[G0], P[G1], P[T0], P[T1] = 1, swash.angle_rad, swash.end_angle_rad, swash.start_s, swash.end_s
    elif swash.kind == "sine":
        P[SWASH_KIND], P[G0], P[G1], P[T0] = 2, swash.angle_rad, swash.amplitude_rad, swash.frequency_hz
    else:
        P[SWASH_KIND] = 3
        swash_t = np.asarray(swash.table_time_s, dtype=float)
        swash_v = np.asarray(swash.table_angle_rad, dtype=float)
    P[ACCUM] = 1.0 if accumulate else 0.0
    return PumpModel(
        z=z,
        P=P,
        tab_ang=np.ascontiguousarray(tab_ang, dtype=float),
        tab_a=np.ascontiguousarray(tab_a, dtype=float),
        tab_b=np.ascontiguousarray(tab_b, dtype=float),
        swash_t=swash_t,
        swash_v=swash_v,
        speed_t=speed_t,
        speed_v=speed_v,
        displacement_m3=disp,
        swash=swash,
        accumulate=accumulate,
        metadata={
            "displacement_m3_per_rev": disp,
            "delivery_pressure_pa": p_set,
            "shaft_speed_rad_s": omega,
            "charge_pressure_pa": ci.charge_pressure_pa,
            "chamber_leakage_m3_s_per_pa": g_leak,
            "load_orifice_cd_area_m2": load_cda,
            "port_smoothing_rad": vp.smoothing_rad,
        },
    )


def initial_state(model: PumpModel, t0: float = 0.0, shaft_angle_rad: float = 0.0) -> np.ndarray:
    """A start near the periodic regime: the delivering line at the working pressure, the other at charge
    pressure, and each chamber at the pressure of the port it faces (nearest port inside a bridge)."""
    P = model.P
    gamma = swash_input(t0, P, model.swash_t, model.swash_v)[0]
    p_hi = P[P_SET] + P[P_CHARGE]
    p_lo = P[P_CHARGE]
    p_a, p_b = (p_hi, p_lo) if gamma > 0 else ((p_lo, p_hi) if gamma < 0 else (p_lo, p_lo))
    y = np.zeros(model.n_states)
    y[0] = shaft_angle_rad
    for i in range(model.z):
        phii = (shaft_angle_rad + 2 * math.pi * i / model.z - P[TIMING]) % (2 * math.pi)
        y[1 + i] = p_a if phii < math.pi else p_b
    y[model.z + 1] = p_a
    y[model.z + 2] = p_b
    return y


def state_atol(model: PumpModel) -> np.ndarray:
    """Per-state absolute tolerances: 1e-7 rad, 100 Pa (with rtol 1e-6: 35 Pa at 35 MPa), 1e-12 m³."""
    atol = np.full(model.n_states, _STATE_ATOL_PA)
    atol[0] = _STATE_ATOL_RAD
    if model.accumulate:
        atol[model.z + 3 :] = _STATE_ATOL_M3
    return atol


def pump_system(model: PumpModel, y0: np.ndarray | None = None, name: str = "pump") -> OdeSystem:
    """The pump + circuit as an :class:`OdeSystem` (compiled right-hand side, named outputs)."""
    P = model.P
    arrs = model.arrays
    z = model.z

    def rhs(t, y):
        return _rhs_alloc(t, y, P, *arrs)

    def outputs(t, Y):
        Y = np.ascontiguousarray(Y, dtype=float)
        S = pump_signals(np.ascontiguousarray(t, dtype=float), Y, P, *arrs)
        sig = {c: S[:, j] for j, c in enumerate(SIGNAL_COLUMNS)}
        out = {
            "shaft_angle_rad": Y[0],
            "swash_angle_deg": np.degrees(sig["swash_angle_rad"]),
            "delivery_flow_m3_s": sig["port_a_flow_m3_s"],
            "delivery_pressure_pa": Y[z + 1],
            "swash_moment_nm": sig["swash_moment_pressure_nm"]
            + sig["swash_moment_inertia_nm"]
            + sig["swash_moment_friction_nm"],
            "shaft_torque_nm": sig["shaft_torque_nm"],
        }
        for i in range(z):
            out[f"chamber_pressure_{i + 1}_pa"] = Y[1 + i]
        out["line_b_pressure_pa"] = Y[z + 2]
        out.update(sig)
        if model.accumulate:
            for k, n in enumerate(model.state_names()[z + 3 :]):
                out[n] = Y[z + 3 + k]
        return out

    units = {
        "shaft_angle_rad": "rad",
        "swash_angle_deg": "deg",
        "delivery_flow_m3_s": "m^3/s",
        "delivery_pressure_pa": "Pa",
        "swash_moment_nm": "N*m",
        "shaft_torque_nm": "N*m",
        "line_b_pressure_pa": "Pa",
        "swash_angle_rad": "rad",
        "swash_rate_rad_s": "rad/s",
        "shaft_speed_rad_s": "rad/s",
        "piston_inertia_at_pivot_kg_m2": "kg*m^2",
    }
    for c in SIGNAL_COLUMNS:
        units.setdefault(c, "m^3/s" if c.endswith("_m3_s") else "N*m")
    for i in range(z):
        units[f"chamber_pressure_{i + 1}_pa"] = "Pa"

    def check(t, Y):
        pmax = float(np.max(Y[1 : z + 3]))
        if pmax > 5.0 * P[P_RELIEF] + 1e8:
            return f"a pressure reached {pmax / 1e6:.4g} MPa (far above the relief setting): the model diverged; try a tighter rtol"
        return None

    y0 = initial_state(model) if y0 is None else np.asarray(y0, dtype=float)
    names = model.state_names()
    return OdeSystem(
        name=name,
        rhs=rhs,
        y0=y0,
        atol=state_atol(model),
        state_names=names,
        state_units=tuple("rad" if n.endswith("_rad") else ("m^3" if n.endswith("_m3") else "Pa") for n in names),
        outputs=outputs,
        output_units=units,
        breakpoints=model.swash.breakpoints(),
        check=check,
        metadata=dict(model.metadata),
        kernel=_rhs_alloc,
        kernel_args=(P, *arrs),
    )


# ---- lumped option --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LumpedMoment:
    """Mean swash moment + ripple harmonics in shaft angle, for long control studies (no chamber states).

    ``M(φ, γ, Δp) = (Δp/Δp_ref)(M̄ + Σ_k a_k cos(k φ) + b_k sin(k φ)) · (|γ|/γ_ref if scale_with_angle)``
    with sign flip over centre. Calibrated from one per-chamber run by :func:`lumped_moment_from_result`.
    The pressure moment scales with Δp and depends only weakly on γ (through ``1/cos²γ`` and the
    precompression angle), so the calibrated mean is adequate while the control bandwidth stays well below the
    ripple fundamental (``z n`` = 225 Hz at 1500 rpm) and the mechanism's resonances are far from ``z n`` and
    ``2 z n``; for the overshoot of a reversal through zero (the moment changes sign with γ over a few
    revolutions), or when a drive mode is near a ripple harmonic, use the per-chamber model.
    """

    mean_nm: float
    orders: tuple[int, ...]
    cos_nm: tuple[float, ...]
    sin_nm: tuple[float, ...]
    reference_pressure_pa: float
    reference_angle_rad: float

    def moment(self, shaft_angle_rad, swash_angle_rad, pressure_difference_pa, ripple: bool = True):
        phi = np.asarray(shaft_angle_rad, dtype=float)
        g = np.asarray(swash_angle_rad, dtype=float)
        m = np.full(np.broadcast(phi, g).shape, self.mean_nm)
        if ripple:
            for k, a, b in zip(self.orders, self.cos_nm, self.sin_nm, strict=True):
                m = m + a * np.cos(k * phi) + b * np.sin(k * phi)
        cg_ref = math.cos(self.reference_angle_rad) ** 2
        # the moment of the delivering pistons changes sign with the swash angle (high pressure on the other port)
        sgn = np.tanh(g / 0.01)
        return sgn * m * (np.asarray(pressure_difference_pa) / self.reference_pressure_pa) * cg_ref / np.cos(g) ** 2


def lumped_moment_from_result(result, z: int, delivery_pressure_pa: float, charge_pressure_pa: float,
                              settle_revs: int = 3, n_harmonics: int = 4) -> LumpedMoment:
    """Fit mean + harmonics at multiples of ``z`` of the shaft frequency to a per-chamber run's swash moment
    (whole revolutions after ``settle_revs``; constant speed and angle)."""
    phi = np.asarray(result["shaft_angle_rad"])
    m = np.asarray(result["swash_moment_nm"])
    gamma = float(np.median(result["swash_angle_rad"]))
    revs = (phi - phi[0]) / (2 * math.pi)
    nrev = int(math.floor(revs[-1] + 1e-9))
    if nrev - settle_revs < 1:
        raise ConfigError(f"lumped moment fit: need more than {settle_revs} whole revolutions, got {nrev}")
    sel = (revs >= settle_revs) & (revs < nrev)
    ph, mm = phi[sel], m[sel]
    orders = tuple(z * (k + 1) for k in range(n_harmonics))
    cols = [np.ones_like(ph)]
    for k in orders:
        cols += [np.cos(k * ph), np.sin(k * ph)]
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), mm, rcond=None)
    sgn = 1.0 if gamma >= 0 else -1.0
    return LumpedMoment(
        mean_nm=float(coef[0]) * sgn,
        orders=orders,
        cos_nm=tuple(float(c) * sgn for c in coef[1::2]),
        sin_nm=tuple(float(c) * sgn for c in coef[2::2]),
        reference_pressure_pa=delivery_pressure_pa - charge_pressure_pa,
        reference_angle_rad=abs(gamma),
    )
