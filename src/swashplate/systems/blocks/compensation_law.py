"""The stiffness-compensation law with its load filter (control/stiffness_compensation.py has the law and its
reasoning): state the low-pass filtered |drive force| (the nut load), inputs drive force, angle command, angle;
output the stack force reference, the blocked force that delivers the requested preload increase,
``y_ref = F_req + k_p (g + d(F_req))`` (the inverse of the stack's force balance,
:mod:`~swashplate.systems.blocks.piezo_stack`: at F_req = 0 the stack just touches its seat).
"""

from __future__ import annotations

from ...compile import kernel
from ...control.stiffness_compensation import deliverable_force, preload_request
from ...physics.preload_loop import loop_stiffness, stack_force_for
from ..block import Layout, Param, Var, from_section
from .piezo_stack import PRELOAD_LOOP_PARAMS

__all__ = ["COMPENSATION_LAW", "LAW_LAYOUT"]

LAW_LAYOUT = Layout(
    "compensation_law",
    states=(Var("load_estimate", "N", atol=1e-2),),
    inputs=(Var("drive_force", "N"), Var("angle_cmd", "rad"), Var("angle", "rad")),
    outputs=(Var("force_ref", "N"), Var("load_estimate", "N")),
    params=(
        Param("enabled", "1"),
        *PRELOAD_LOOP_PARAMS,
        Param("deliverable", "N", deliverable_force),
        *from_section("stiffness_compensation", margin="engagement_margin", move_threshold="move_threshold_rad",
                      move_fraction="move_force_fraction", filter_time="load_filter_time_s"),
    ),
)
XL, UL, YL, PL = LAW_LAYOUT.indices()


@kernel
def law_out(t, x, u, p, y):
    f_load = x[XL.load_estimate]
    if p[PL.enabled] > 0.0:
        want = preload_request(f_load, u[UL.angle_cmd] - u[UL.angle], p[PL.base_preload], p[PL.deliverable],
                               p[PL.margin], p[PL.move_threshold], p[PL.move_fraction])
        y[YL.force_ref] = stack_force_for(want, p[PL.stack_stiffness], p[PL.base_preload], p[PL.hertz],
                                          p[PL.clearance])
    else:
        y[YL.force_ref] = 0.0
    y[YL.load_estimate] = f_load


@kernel
def law_rhs(t, x, u, p, y, dx):
    dx[XL.load_estimate] = (abs(u[UL.drive_force]) - x[XL.load_estimate]) / p[PL.filter_time]


@kernel
def law_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """Hand-derived: the request ``margin |F_d| / 2^1.5 - F_0`` clamped to ``[0, F_deliverable]`` (its slope in the
    load estimate inside, 0 where clamped or where the move floor governs; none in the angle error, piecewise
    constant), through ``y_ref = F + k_p (g + d(F))`` (``dy/dF = 1 + k_p / k_loop(F)`` for ``F > 0``); the filter
    ``(|F_d| - F)/T``."""
    dydx[YL.load_estimate, XL.load_estimate] = 1.0
    f_load = x[XL.load_estimate]
    if p[PL.enabled] > 0.0:
        need = p[PL.margin] * f_load / 2.0**1.5 - p[PL.base_preload]
        floor = need
        if abs(u[UL.angle_cmd] - u[UL.angle]) > p[PL.move_threshold]:
            floor = max(need, p[PL.move_fraction] * p[PL.deliverable])
        want = min(max(floor, 0.0), p[PL.deliverable])
        active = floor == need and 0.0 < need < p[PL.deliverable]
        if active:
            dy_df = 1.0 + p[PL.stack_stiffness] / loop_stiffness(want, p[PL.base_preload], p[PL.hertz])
            dydx[YL.force_ref, XL.load_estimate] = dy_df * p[PL.margin] / 2.0**1.5
    fd = u[UL.drive_force]
    sd = 1.0 if fd > 0.0 else (-1.0 if fd < 0.0 else 0.0)
    dfdu[XL.load_estimate, UL.drive_force] = sd / p[PL.filter_time]
    dfdx[XL.load_estimate, XL.load_estimate] = -1.0 / p[PL.filter_time]


COMPENSATION_LAW = LAW_LAYOUT.spec(law_out, law_rhs, doc="F_req from the filtered nut load and the angle error.",
                                   jacobian=law_jacobian)
