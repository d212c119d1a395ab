"""Stiffness compensation: the piezo stack raises the double nut's preload in real time (paper §5, Figs 12-13).

**Idea.** A preloaded double nut stays stiff while both halves carry load; one half unloads when the axial load
exceeds the disengagement load 2^(3/2) F_pre (``physics/ball_screw.py``) and the nut then stiffens only as one
Hertzian contact (and, with no preload at all, would have zero stiffness at zero load). The swash plate's load
on the nut is large (the pump's destroking moment / l: thousands of N at 35 MPa) and it *reverses* when the plate
crosses zero during positive <-> negative switching. The law therefore commands a preload

    F_pre,req = margin * |F_load| / 2^(3/2)             (keep both halves engaged, with a reserve)
    F_pre,req = F_pre,0 + a * F_deliverable  while |gamma* - gamma| > threshold (a large move: the load reverses)

and the piezo delivers the difference to the base preload, F_delivered = max(F_pre,req - F_pre,0, 0), within
what it can give. F_load is the nut load measured by a load cell in the nut assembly (our assumption), low-pass
filtered.

**The stack inside the nut.** Table 2's Bouc-Wen model was identified with the stack on a force sensor (stiff:
it measures the blocked force y). Clamped between the nut halves the stack works against the preload loop, the
two Hertzian ball contacts in series, after closing the clearance g of its seat; the force it delivers is the
root of (y - F)/k_p - g = d(F) (physics/preload_loop.py), which linearised at the base preload is the share
y k_loop / (k_loop + k_p), k_loop = k_N(F_pre,0) / 4. The force loop controls y; its reference is the y that
delivers the requested preload increase, y_ref = F_req + k_p (g + d(F_req)).

**Force loop** (the paper's Fig. 6 in continuous time): u = sat(u_ff + K_p e + I) with the inverse-polynomial
feedforward k1 u_ff^3 + k2 u_ff^2 + d_p u_ff = y_ref + h_model (the model's hysteresis state runs alongside,
driven by the applied voltage: exact when plant = model), e = y_ref - y, back-calculation anti-windup; the
amplifier is a first-order lag with a current limit, |du/dt| <= I_max / C; the plant and the model obey Eq 17.

**Limits.** The voltage stays within [u_min, u_max] of the stack and the force within the blocking force; the
deliverable preload increase is the force balance's root at y(u_max) (~0.77 kN with Table 2 at 565 N base preload): the law can keep the nut
engaged only up to a load of 2^(3/2) (F_pre,0 + that) / margin. A higher preload also raises the screw's drag
torque (HIWIN preload drag) and shortens its life; holding it only during moves limits both.
"""

from __future__ import annotations

from ..compile import compiled_only
from ..physics.ball_screw import hertz_constant
from ..physics.piezo import polynomial, polynomial_slope
from ..physics.preload_loop import delivered_force, linear_share

__all__ = ["delivered_force_ratio", "deliverable_force", "invert_polynomial", "preload_request", "stack_force_limit"]


def _loop(params) -> tuple[float, float, float, float]:
    dn = params.double_nut
    return (params.piezo_preload.stack_stiffness_n_per_m, dn.base_preload_n,
            hertz_constant(dn.catalogue_rigidity_n_per_m, dn.dynamic_load_rating_n), dn.stack_clearance_m)


def delivered_force_ratio(params) -> float:
    """k_loop / (k_loop + k_p): the share of a small stack force that reaches the preload (the force balance
    linearised at the base preload; the model solves the nonlinear balance, :func:`deliverable_force`)."""
    k_p, f0, c, _ = _loop(params)
    return linear_share(k_p, f0, c)


def deliverable_force(params) -> float:
    """The largest preload increase the stack can deliver: the root of the clamped stack's force balance at
    its largest force :func:`stack_force_limit` (physics/preload_loop.py), after its clearance."""
    return delivered_force(stack_force_limit(params), *_loop(params))


def stack_force_limit(params) -> float:
    """Largest stack force the law may ask: y(u_max) of the Bouc-Wen model at saturation, and the blocking force."""
    pz = params.piezo
    h_sat = pz.alpha_n_per_v / (pz.beta_per_v + pz.lambda_per_v)
    y_max = polynomial(pz.max_voltage_v, pz.k1_n_per_v3, pz.k2_n_per_v2, pz.dp_n_per_v) - h_sat
    return min(y_max, params.piezo_preload.blocking_force_n)


@compiled_only
def invert_polynomial(y, k1, k2, dp, u_min, u_max):
    """u in [u_min, u_max] with k1 u^3 + k2 u^2 + d_p u = y (monotone when 3 k1 dp > k2^2; bracketed Newton)."""
    lo = u_min
    hi = u_max
    if polynomial(lo, k1, k2, dp) >= y:
        return lo
    if polynomial(hi, k1, k2, dp) <= y:
        return hi
    u = 0.5 * (lo + hi)
    for _ in range(60):
        f = polynomial(u, k1, k2, dp) - y
        if f < 0.0:
            lo = u
        else:
            hi = u
        d = polynomial_slope(u, k1, k2, dp)
        un = u - f / d if d > 0.0 else 0.5 * (lo + hi)
        if un <= lo or un >= hi:
            un = 0.5 * (lo + hi)
        if abs(un - u) < 1e-12:
            return un
        u = un
    return u


@compiled_only
def preload_request(load_abs_n, angle_error_rad, base_preload_n, deliverable_n, margin, move_threshold_rad,
                    move_fraction):
    """Delivered piezo force (N) the law asks for (see the module docstring), within [0, deliverable_n]."""
    need = margin * load_abs_n / 2.0**1.5 - base_preload_n
    if abs(angle_error_rad) > move_threshold_rad:
        need = max(need, move_fraction * deliverable_n)
    return min(max(need, 0.0), deliverable_n)


