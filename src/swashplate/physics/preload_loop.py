"""The piezo stack clamped in the double nut's preload loop: the force it delivers, solved against the Hertz loop.

The stack sits between the two nut halves; the preload closes through the two ball contacts (one per half, each
F = c delta^(3/2), physics/ball_screw.py) in series with the stack. At the mechanical base preload F_0 each
contact sits at delta_0 = (F_0 / c)^(2/3). A stack whose blocked force is y (the force Table 2's Bouc-Wen model
gives on a rigid sensor) has the free stroke y / k_p; against a preload increase F it extends by
(y - F) / k_p, first closing a clearance g between the stack and its seat, and what is left compresses both
contacts from delta_0 to ((F_0 + F) / c)^(2/3):

    (y - F) / k_p - g = d(F),     d(F) = 2 [((F_0 + F) / c)^(2/3) - (F_0 / c)^(2/3)]      (F >= 0)

and F = 0 while y <= k_p g (the stroke has not closed the clearance). d is increasing and concave, so the force
balance has one root in 0 <= F <= y - k_p g. With s = (F_0 + F)^(1/3) it is the cubic

    s^3 + a s^2 = F_0 + a s_0^2 + y - k_p g,     a = 2 k_p c^(-2/3),  s_0 = F_0^(1/3)

increasing and convex for s > 0: Newton from s = (F_0 + y - k_p g)^(1/3), which lies right of the root,
converges monotonically. Linearised at F_0 (dd/dF = 4 / k_N(F_0) = 1 / k_loop) it is the share
F = (y - k_p g) k_loop / (k_loop + k_p); the Hertz loop stiffens as the preload grows, so the linear share
underestimates the delivered force, badly at a small base preload (0.074 of y at F_0 = 1 N with Table 1's stack).
The inverse is explicit: y(F) = F + k_p (g + d(F)).
"""

from __future__ import annotations

from ..compile import compiled_only

__all__ = ["loop_deflection", "loop_stiffness", "stack_force_for", "delivered_force", "delivered_slope", "linear_share"]


@compiled_only
def loop_deflection(force_n, base_preload_n, hertz_c):
    """d(F) = 2 [((F_0 + F) / c)^(2/3) - (F_0 / c)^(2/3)]: both contacts' extra approach under a preload
    increase F >= 0 (m); 0 for F <= 0."""
    if force_n <= 0.0:
        return 0.0
    return 2.0 * (((base_preload_n + force_n) / hertz_c) ** (2.0 / 3.0) - (base_preload_n / hertz_c) ** (2.0 / 3.0))


@compiled_only
def loop_stiffness(force_n, base_preload_n, hertz_c):
    """dF/dd = 0.75 c^(2/3) (F_0 + F)^(1/3) = k_N(F_0 + F) / 4: the two contacts in series (N/m)."""
    return 0.75 * hertz_c ** (2.0 / 3.0) * max(base_preload_n + force_n, 0.0) ** (1.0 / 3.0)


@compiled_only
def stack_force_for(force_n, stack_stiffness_n_per_m, base_preload_n, hertz_c, clearance_m):
    """The blocked force y the stack needs to deliver F >= 0: y = F + k_p (g + d(F)) (N)."""
    f = max(force_n, 0.0)
    return f + stack_stiffness_n_per_m * (clearance_m + loop_deflection(f, base_preload_n, hertz_c))


@compiled_only
def delivered_force(stack_force_n, stack_stiffness_n_per_m, base_preload_n, hertz_c, clearance_m):
    """The preload increase F a stack of blocked force y delivers: the root of (y - F)/k_p - g = d(F); 0 while
    y <= k_p g (N). Newton on the cubic in s = (F_0 + F)^(1/3) (module docstring)."""
    excess = stack_force_n - stack_stiffness_n_per_m * clearance_m
    if excess <= 0.0:
        return 0.0
    a = 2.0 * stack_stiffness_n_per_m * hertz_c ** (-2.0 / 3.0)
    s0 = base_preload_n ** (1.0 / 3.0)
    rhs = base_preload_n + a * s0 * s0 + excess
    s = (base_preload_n + excess) ** (1.0 / 3.0)
    for _ in range(60):
        g = (s + a) * s * s - rhs
        step = g / ((3.0 * s + 2.0 * a) * s)
        s -= step
        if abs(step) <= 1e-15 * s:
            break
    return min(max(s * s * s - base_preload_n, 0.0), excess)


@compiled_only
def delivered_slope(stack_force, delivered, stack_stiffness, base_preload, hertz, clearance):
    """``dF/dy`` of :func:`delivered_force`, implicitly from
    ``(y - F)/k_p - g = d(F)``: ``k_loop(F) / (k_loop(F) + k_p)``; 0 while the stroke has not closed the clearance."""
    if stack_force - stack_stiffness * clearance <= 0.0:
        return 0.0
    k_loop = loop_stiffness(delivered, base_preload, hertz)
    return k_loop / (k_loop + stack_stiffness)


@compiled_only
def linear_share(stack_stiffness_n_per_m, base_preload_n, hertz_c):
    """k_loop / (k_loop + k_p) with k_loop = loop_stiffness(0): the force balance linearised at F_0."""
    k_loop = loop_stiffness(0.0, base_preload_n, hertz_c)
    return k_loop / (k_loop + stack_stiffness_n_per_m)
