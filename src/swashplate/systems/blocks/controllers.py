"""The servo drive's cascade as three blocks: swash-angle PID -> speed PI -> current PI (control/cascade.py).

Gains are designed from the bandwidths of ``[controller]`` (:func:`~swashplate.control.cascade.gains_from_bandwidths`)
or given. Each loop clamps its output (speed, current, voltage limits) with back-calculation anti-windup
(:func:`~swashplate.control.cascade.pi_loop`); the position loop's derivative acts on the filtered measurement.
"""

from __future__ import annotations

from ...compile import kernel
from ...control.cascade import gains_from_bandwidths, pid_law, pid_law_slopes, single_pid_gains
from ..block import Block, Layout, Param, Var, from_section

__all__ = ["POSITION_PID", "SINGLE_PID", "SPEED_PI", "CURRENT_PI", "position_pid", "single_pid", "speed_pi", "current_pi"]


_DESIGNED: list = [(None, None)]  # (parameter set, its gains): the last design, replaced as one tuple (threads)


def _designed(params):
    """``gains_from_bandwidths(params)``, designed once for the eight gains the cascade's blocks read from one (frozen,
    so unchanging) parameter set."""
    last, gains = _DESIGNED[0]
    if last is not params:
        gains = gains_from_bandwidths(params)
        _DESIGNED[0] = (params, gains)
    return gains


def _gain(name):
    return lambda params: getattr(_designed(params), name)


def _aw(params):
    """``controller.anti_windup`` governs the position-level integrator (the cascade's position PID or the single
    PID); the drive's own speed and current loops always have it, as servo drives do (their anti_windup parameter
    can still be set by name)."""
    return 1.0 if params.controller.anti_windup else 0.0


# ---------------------------------------------------------------------------------------------- position PID
POSITION_PID_LAYOUT = Layout(
    kind="position_pid",
    states=(Var("integral", "rad/s", atol=1e-3), Var("filtered_angle", "rad", atol=1e-8)),
    inputs=(Var("angle_cmd", "rad"), Var("angle", "rad")),
    outputs=(Var("speed_cmd", "rad/s"),),
    params=(Param("kp", "rad/s/rad", _gain("position_kp")), Param("ti", "s", _gain("position_ti_s")),
            Param("td", "s", _gain("position_td_s")), Param("tf", "s", _gain("derivative_filter_s")),
            *from_section("motor", limit="max_speed_rad_s"), Param("anti_windup", "1", _aw)),
)
XP, UP, YP, PP = POSITION_PID_LAYOUT.indices()


@kernel
def _position_law(x, u, p):
    gamma = u[UP.angle]
    if p[PP.td] > 0.0:
        d_term = -p[PP.kp] * p[PP.td] * (gamma - x[XP.filtered_angle]) / p[PP.tf]
    else:
        d_term = 0.0
    return pid_law(u[UP.angle_cmd] - gamma, x[XP.integral], p[PP.kp], p[PP.ti], p[PP.limit], d_term,
                   p[PP.anti_windup])


@kernel
def position_out(t, x, u, p, y):
    y[YP.speed_cmd] = _position_law(x, u, p)[0]


@kernel
def position_rhs(t, x, u, p, y, dx):
    dx[XP.integral] = _position_law(x, u, p)[1]
    dx[XP.filtered_angle] = (u[UP.angle] - x[XP.filtered_angle]) / p[PP.tf]


@kernel
def position_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """Hand-derived: the law's slopes (:func:`~swashplate.control.cascade.pid_law_slopes`) through
    ``e = gamma_cmd - gamma``, ``I``, and the derivative term ``-kp td (gamma - q) / tf``; ``q' = (gamma - q)/tf``."""
    gamma = u[UP.angle]
    kd = p[PP.kp] * p[PP.td] / p[PP.tf] if p[PP.td] > 0.0 else 0.0
    d_term = -kd * (gamma - x[XP.filtered_angle])
    out_v, rate_v = pid_law_slopes(u[UP.angle_cmd] - gamma, x[XP.integral], p[PP.kp], p[PP.ti], p[PP.limit], d_term,
                                   p[PP.anti_windup])
    # v = kp e + I + d_term: dv/dgamma_cmd = kp, dv/dgamma = -kp - kd, dv/dI = 1, dv/dq = kd
    dydu[YP.speed_cmd, UP.angle_cmd] = out_v * p[PP.kp]
    dydu[YP.speed_cmd, UP.angle] = out_v * (-p[PP.kp] - kd)
    dydx[YP.speed_cmd, XP.integral] = out_v
    dydx[YP.speed_cmd, XP.filtered_angle] = out_v * kd
    dfdu[XP.integral, UP.angle_cmd] = rate_v * p[PP.kp]
    dfdu[XP.integral, UP.angle] = rate_v * (-p[PP.kp] - kd)
    dfdx[XP.integral, XP.integral] = rate_v
    dfdx[XP.integral, XP.filtered_angle] = rate_v * kd
    if p[PP.ti] > 0.0:  # the error's own integral gain, outside v
        dfdu[XP.integral, UP.angle_cmd] += p[PP.kp] / p[PP.ti]
        dfdu[XP.integral, UP.angle] -= p[PP.kp] / p[PP.ti]
    dfdu[XP.filtered_angle, UP.angle] = 1.0 / p[PP.tf]
    dfdx[XP.filtered_angle, XP.filtered_angle] = -1.0 / p[PP.tf]


POSITION_PID = POSITION_PID_LAYOUT.spec(position_out, position_rhs, jacobian=position_jacobian, doc="w_cmd = clamp(kp e + I - kp td (gamma - q)/tf, +-w_max); q' = (gamma - q)/tf (derivative on measurement).")

# ---------------------------------------------------------------------------------------------- single PID
#: The paper-like single swash-angle PID: the position PID's law and kernels, its output the current command
#: (``pid_current``, torque mode) or the armature voltage (``pid_voltage``), clamped at the drive's limit. The layout
#: copies the position PID's slots in order, so the same kernels (and their index constants) serve both.
SINGLE_PID_LAYOUT = Layout(
    kind="single_pid",
    states=POSITION_PID_LAYOUT.states,
    inputs=POSITION_PID_LAYOUT.inputs,
    outputs=(Var("command", "A or V"),),
    params=tuple(Param(q.name, q.unit) for q in POSITION_PID_LAYOUT.params),
)
SINGLE_PID = SINGLE_PID_LAYOUT.spec(position_out, position_rhs, jacobian=position_jacobian,
                                    doc="u = clamp(kp e + I - kp td (gamma - q)/tf, +-u_max): one PID, no speed loop.")


# ---------------------------------------------------------------------------------------------- speed PI
SPEED_PI_LAYOUT = Layout(
    kind="speed_pi",
    states=(Var("integral", "A", atol=1e-4),),
    inputs=(Var("speed_cmd", "rad/s"), Var("speed", "rad/s")),
    outputs=(Var("current_cmd", "A"),),
    params=(Param("kp", "A*s/rad", _gain("speed_kp")), Param("ti", "s", _gain("speed_ti_s")),
            *from_section("motor", limit="peak_current_a"), Param("anti_windup", "1", lambda pr: 1.0)),
)
XS, US, YS, PS = SPEED_PI_LAYOUT.indices()


@kernel
def speed_out(t, x, u, p, y):
    y[YS.current_cmd] = pid_law(u[US.speed_cmd] - u[US.speed], x[XS.integral], p[PS.kp], p[PS.ti], p[PS.limit], 0.0,
                                  p[PS.anti_windup])[0]


@kernel
def speed_rhs(t, x, u, p, y, dx):
    dx[XS.integral] = pid_law(u[US.speed_cmd] - u[US.speed], x[XS.integral], p[PS.kp], p[PS.ti], p[PS.limit], 0.0,
                               p[PS.anti_windup])[1]


@kernel
def _pi_jacobian(error, integral, kp, ti, limit, ff, aw, y_row, x_row, dfdx, dydx, dfdu, dydu, u_cmd, u_meas, u_ff,
                 ff_gain):
    """A PI law's rows: ``v = kp (u_cmd - u_meas) + I + ff_gain u_ff`` through the clamp (out) and the integrator
    (rate, with the error's ``kp / ti``); ``u_ff < 0``: no feedforward input."""
    out_v, rate_v = pid_law_slopes(error, integral, kp, ti, limit, ff, aw)
    e_rate = kp / ti if ti > 0.0 else 0.0
    dydu[y_row, u_cmd] = out_v * kp
    dydu[y_row, u_meas] = -out_v * kp
    dydx[y_row, x_row] = out_v
    dfdu[x_row, u_cmd] = rate_v * kp + e_rate
    dfdu[x_row, u_meas] = -rate_v * kp - e_rate
    dfdx[x_row, x_row] = rate_v
    if u_ff >= 0:
        dydu[y_row, u_ff] = out_v * ff_gain
        dfdu[x_row, u_ff] = rate_v * ff_gain


@kernel
def speed_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """Hand-derived (:func:`_pi_jacobian`)."""
    _pi_jacobian(u[US.speed_cmd] - u[US.speed], x[XS.integral], p[PS.kp], p[PS.ti], p[PS.limit], 0.0,
                 p[PS.anti_windup], YS.current_cmd, XS.integral, dfdx, dydx, dfdu, dydu, US.speed_cmd, US.speed, -1,
                 0.0)


SPEED_PI = SPEED_PI_LAYOUT.spec(speed_out, speed_rhs, jacobian=speed_jacobian, doc="i_cmd = clamp(kp (w_cmd - w) + I, +-i_max): the drive's current-command clamp.")

# ---------------------------------------------------------------------------------------------- current PI
CURRENT_PI_LAYOUT = Layout(
    kind="current_pi",
    states=(Var("integral", "V", atol=1e-3),),
    inputs=(Var("current_cmd", "A"), Var("current", "A"), Var("speed", "rad/s")),
    outputs=(Var("voltage", "V"),),
    params=(Param("kp", "V/A", _gain("current_kp")), Param("ti", "s", _gain("current_ti_s")),
            *from_section("motor", limit="max_voltage_v", back_emf="back_emf_v_s_per_rad"),
            Param("anti_windup", "1", lambda pr: 1.0)),
)
XC, UC, YC, PC = CURRENT_PI_LAYOUT.indices()


@kernel
def _current_law(x, u, p):
    return pid_law(u[UC.current_cmd] - u[UC.current], x[XC.integral], p[PC.kp], p[PC.ti], p[PC.limit],
                   p[PC.back_emf] * u[UC.speed], p[PC.anti_windup])


@kernel
def current_out(t, x, u, p, y):
    y[YC.voltage] = _current_law(x, u, p)[0]


@kernel
def current_rhs(t, x, u, p, y, dx):
    dx[XC.integral] = _current_law(x, u, p)[1]


@kernel
def current_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """Hand-derived (:func:`_pi_jacobian`, the back-EMF feedforward ``C_e w`` through the speed input)."""
    _pi_jacobian(u[UC.current_cmd] - u[UC.current], x[XC.integral], p[PC.kp], p[PC.ti], p[PC.limit],
                 p[PC.back_emf] * u[UC.speed], p[PC.anti_windup], YC.voltage, XC.integral, dfdx, dydx, dfdu, dydu,
                 UC.current_cmd, UC.current, UC.speed, p[PC.back_emf])


CURRENT_PI = CURRENT_PI_LAYOUT.spec(current_out, current_rhs, jacobian=current_jacobian, doc="V = clamp(kp (i_cmd - i) + I + C_e w, +-V_max): back-EMF feedforward, DC-bus clamp.")


def position_pid(params, name: str = "position", **values) -> Block:
    return Block(name, POSITION_PID, POSITION_PID.pack(params, **values))


def single_pid(params, architecture: str, name: str = "position", **values) -> Block:
    """The single PID for ``architecture`` ('pid_current' or 'pid_voltage'), gains from
    :func:`~swashplate.control.cascade.single_pid_gains`."""
    g = single_pid_gains(params, architecture)
    v = dict(kp=g.kp, ti=g.ti_s, td=g.td_s, tf=g.derivative_filter_s, limit=g.limit, anti_windup=_aw(params))
    v.update(values)
    return Block(name, SINGLE_PID, SINGLE_PID_LAYOUT.pack(params, **v))


def speed_pi(params, name: str = "speed", **values) -> Block:
    return Block(name, SPEED_PI, SPEED_PI.pack(params, **values))


def current_pi(params, name: str = "current", **values) -> Block:
    return Block(name, CURRENT_PI, CURRENT_PI.pack(params, **values))
