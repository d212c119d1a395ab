"""Ball screw stiffness chain + preloaded double nut (paper Eqs 5-8, model-spec §2).

    F_d = F_el(u; K_lin(x), F_pre) + C_T (K_1 w1 - v),     du/dt = K_1 w1 - v,     F_pre = F_pre,0 + max(F_pzt, 0)

``u = K_1 th1 - x`` is the elastic deflection of the whole feed chain; ``K_lin(x)`` is torsion and axial shaft
stiffness in series with B = B_0 + x (Eqs 6-8), and the double nut two preloaded Hertzian contacts whose constant
comes from the catalogue rigidity (physics/ball_screw.py, ``chain_force`` solves the series law). The piezo stack
between the nuts adds its delivered force to the preload.
"""

from __future__ import annotations

import math

from ...compile import kernel
from ...physics.ball_screw import (
    axial_shaft_stiffness,
    chain_force,
    hertz_constant,
    linear_chain_stiffness,
    torsional_stiffness,
)
from ...physics.drivetrain import screw_conversion_factor
from ..block import Block, Layout, Param, Var, from_section

__all__ = ["BALL_SCREW", "ball_screw", "linear_chain"]

LAYOUT = Layout(
    "ball_screw",
    states=(Var("chain_deflection", "m", atol=1e-10),),
    inputs=(Var("screw_speed", "rad/s"), Var("nut_position", "m"), Var("nut_velocity", "m/s"),
            Var("piezo_force", "N")),
    outputs=(Var("drive_force", "N"), Var("nut_deflection", "m"), Var("stiffness", "N/m"), Var("preload", "N"),
             Var("piezo_force", "N"), Var("chain_deflection", "m")),
    params=(
        Param("k1", "m/rad", lambda pr: screw_conversion_factor(pr.ball_screw.lead_m)),
        *from_section("ball_screw", shear_modulus="shear_modulus_pa", youngs_modulus="youngs_modulus_pa",
                      nominal_diameter="nominal_diameter_m", root_diameter="root_diameter_m",
                      bearing_to_nut="bearing_to_nut_at_centre_m", axial_damping="axial_damping_n_s_per_m"),
        Param("hertz", "N/m^1.5", lambda pr: hertz_constant(pr.double_nut.catalogue_rigidity_n_per_m,
                                                           pr.double_nut.dynamic_load_rating_n)),
        *from_section("double_nut", base_preload="base_preload_n"),
    ),
)
X, U, Y, P = LAYOUT.indices()


@kernel
def linear_chain(p, x):
    """K_lin at nut position x (B = B_0 + x): Eqs 6-8 without the nut."""
    b = p[P.bearing_to_nut] + x
    k_theta = torsional_stiffness(p[P.shear_modulus], p[P.nominal_diameter], b)
    k_s = axial_shaft_stiffness(p[P.youngs_modulus], p[P.root_diameter], b)
    return linear_chain_stiffness(p[P.k1], k_theta, k_s)


@kernel
def ball_screw_out(t, x, u, p, y):
    f_pzt = max(u[U.piezo_force], 0.0)
    preload = p[P.base_preload] + f_pzt
    k_lin = linear_chain(p, u[U.nut_position])
    f_el, s_nut, k_t = chain_force(x[X.chain_deflection], k_lin, preload, p[P.hertz])
    y[Y.drive_force] = f_el + p[P.axial_damping] * (p[P.k1] * u[U.screw_speed] - u[U.nut_velocity])
    y[Y.nut_deflection] = s_nut
    y[Y.stiffness] = k_t
    y[Y.preload] = preload
    y[Y.piezo_force] = f_pzt
    y[Y.chain_deflection] = x[X.chain_deflection]


@kernel
def ball_screw_rhs(t, x, u, p, y, dx):
    dx[X.chain_deflection] = p[P.k1] * u[U.screw_speed] - u[U.nut_velocity]


@kernel
def ball_screw_jacobian(t, x, u, p, y, dfdx, dfdu, dydx, dydu):
    """Hand-derived. The series law ``K (u - s) = F_N(s, F_pre)`` differentiated implicitly (``k_n = dF_N/ds``,
    ``F_N' = dF_N/dF_pre``, ``S = K + k_n``): ``dF/du = K k_n / S`` (the tangent stiffness), ``dF/dK = (u - s) k_n / S``,
    ``dF/dF_pre = K F_N' / S``; ``ds/du = K / S``, ``ds/dK = (u - s) / S``, ``ds/dF_pre = -F_N' / S``;
    ``K_lin`` is proportional to ``1/B`` (Eqs 6-8), so ``dK/dx = -K / B``; the tangent stiffness
    ``K k_n / S`` through ``dk_n/ds`` and ``dk_n/dF_pre`` of the Hertz halves (``F = c delta^1.5``)."""
    f_in = u[U.piezo_force]
    s_pzt = 1.0 if f_in > 0.0 else 0.0  # d max(F_pzt, 0) / dF_pzt
    preload = p[P.base_preload] + max(f_in, 0.0)
    b = p[P.bearing_to_nut] + u[U.nut_position]
    k = linear_chain(p, u[U.nut_position])
    k_x = -k / b
    c = p[P.hertz]
    uu = x[X.chain_deflection]
    s = y[Y.nut_deflection]
    d0 = (preload / c) ** (2.0 / 3.0)
    d0_pre = 2.0 / 3.0 * d0 / preload if preload > 0.0 else 0.0
    ra = math.sqrt(d0 + s) if d0 + s > 0.0 else 0.0
    rb = math.sqrt(d0 - s) if d0 - s > 0.0 else 0.0
    kn = 1.5 * c * (ra + rb)
    fn_pre = 1.5 * c * (ra - rb) * d0_pre
    ia = 1.0 / ra if ra > 0.0 else 0.0
    ib = 1.0 / rb if rb > 0.0 else 0.0
    kn_s = 0.75 * c * (ia - ib)
    kn_pre = 0.75 * c * (ia + ib) * d0_pre
    sk = k + kn
    f_u, f_k, f_pre = k * kn / sk, (uu - s) * kn / sk, k * fn_pre / sk
    s_u, s_k, s_pre = k / sk, (uu - s) / sk, -fn_pre / sk
    kt_kn, kt_k = k * k / (sk * sk), kn * kn / (sk * sk)
    damp = p[P.axial_damping]
    dydx[Y.drive_force, X.chain_deflection] = f_u
    dydu[Y.drive_force, U.nut_position] = f_k * k_x
    dydu[Y.drive_force, U.piezo_force] = f_pre * s_pzt
    dydu[Y.drive_force, U.screw_speed] = damp * p[P.k1]
    dydu[Y.drive_force, U.nut_velocity] = -damp
    dydx[Y.nut_deflection, X.chain_deflection] = s_u
    dydu[Y.nut_deflection, U.nut_position] = s_k * k_x
    dydu[Y.nut_deflection, U.piezo_force] = s_pre * s_pzt
    dydx[Y.stiffness, X.chain_deflection] = kt_kn * kn_s * s_u
    dydu[Y.stiffness, U.nut_position] = (kt_kn * kn_s * s_k + kt_k) * k_x
    dydu[Y.stiffness, U.piezo_force] = kt_kn * (kn_s * s_pre + kn_pre) * s_pzt
    dydu[Y.preload, U.piezo_force] = s_pzt
    dydu[Y.piezo_force, U.piezo_force] = s_pzt
    dydx[Y.chain_deflection, X.chain_deflection] = 1.0
    dfdu[X.chain_deflection, U.screw_speed] = p[P.k1]
    dfdu[X.chain_deflection, U.nut_velocity] = -1.0


BALL_SCREW = LAYOUT.spec(ball_screw_out, ball_screw_rhs, doc=__doc__, jacobian=ball_screw_jacobian)


def ball_screw(params, name: str = "screw", **values) -> Block:
    return Block(name, BALL_SCREW, LAYOUT.pack(params, **values))
