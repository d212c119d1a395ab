"""The servo drive's outer loop: the swash-angle PID (derivative on the filtered measurement), and the paper-like
single PID that shares its law and kernels (control/cascade.py). Gains from the bandwidths of ``[controller]`` or
given; the output clamped at the motor's speed limit (the single PID: the drive's current or voltage limit) with
back-calculation anti-windup.
"""

from __future__ import annotations

from ...compile import kernel
from ...control.cascade import pid_law, pid_law_slopes, single_pid_gains
from ..block import Block, Layout, Param, Var, from_section
from ._loops import anti_windup, designed_gain

__all__ = ["POSITION_PID", "SINGLE_PID", "position_pid", "single_pid"]


POSITION_PID_LAYOUT = Layout(
    kind="position_pid",
    states=(Var("integral", "rad/s", atol=1e-3), Var("filtered_angle", "rad", atol=1e-8)),
    inputs=(Var("angle_cmd", "rad"), Var("angle", "rad")),
    outputs=(Var("speed_cmd", "rad/s"),),
    params=(Param("kp", "rad/s/rad", designed_gain("position_kp")), Param("ti", "s", designed_gain("position_ti_s")),
            Param("td", "s", designed_gain("position_td_s")), Param("tf", "s", designed_gain("derivative_filter_s")),
            *from_section("motor", limit="max_speed_rad_s"), Param("anti_windup", "1", anti_windup)),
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


def position_pid(params, name: str = "position", **values) -> Block:
    return Block(name, POSITION_PID, POSITION_PID.pack(params, **values))


def single_pid(params, architecture: str, name: str = "position", **values) -> Block:
    """The single PID for ``architecture`` ('pid_current' or 'pid_voltage'), gains from
    :func:`~swashplate.control.cascade.single_pid_gains`."""
    g = single_pid_gains(params, architecture)
    v = dict(kp=g.kp, ti=g.ti_s, td=g.td_s, tf=g.derivative_filter_s, limit=g.limit, anti_windup=anti_windup(params))
    v.update(values)
    return Block(name, SINGLE_PID, SINGLE_PID_LAYOUT.pack(params, **v))
