"""Two-inertia drive: motor shaft (J1) - coupling (torsional spring-damper) - screw shaft (J2) (Eqs 1-4).

    J1 domega0/dt = T_m - C0 omega0 - T_in - T_f sgn(omega0)                 (Eq 2)
    J2 domega1/dt = T_in - C1 omega1 - T_d                                   (Eq 3)
    T_in = k_c (theta0 - theta1) + c_c (omega0 - omega1)                    (model-spec §1.2)
    T_d  = K1 F_d,   K1 = P_h / (2 pi)                                       (Eq 1)

T_f is the screw's rotational friction torque. Its sign function is smoothed, sgn(w) ~ tanh(w / w_s), with a
stated width w_s so the stiff solver sees a smooth problem and no chattering. The preload-dependent part is
the ball screw catalogue's preload drag torque (HIWIN, "Ball screw technical information": T_d = K_p F_pre
P_h / (2 pi), K_p = 0.05 / sqrt(tan(beta_lead))).
"""

from __future__ import annotations

import math

from ..compile import compiled_only

__all__ = [
    "screw_conversion_factor",
    "coupling_torque",
    "smooth_sign",
    "preload_drag_coefficient",
    "screw_friction_torque",
]


@compiled_only
def screw_conversion_factor(lead_m):
    """K1 = P_h / (2 pi), metres of nut travel per radian of screw (Eq 1)."""
    return lead_m / (2.0 * math.pi)


@compiled_only
def coupling_torque(twist_rad, twist_rate_rad_s, stiffness_nm_per_rad, damping_nm_s_per_rad):
    """T_in = k_c (theta0 - theta1) + c_c (omega0 - omega1)."""
    return stiffness_nm_per_rad * twist_rad + damping_nm_s_per_rad * twist_rate_rad_s


@compiled_only
def smooth_sign(x, width):
    """tanh(x / width): a smooth sgn(x) with transition width ``width`` (same unit as x)."""
    return math.tanh(x / width)


def preload_drag_coefficient(nominal_diameter_m: float, lead_m: float) -> float:
    """K_p = 0.05 / sqrt(tan(beta)), beta = atan(P_h / (pi d)) the lead angle (HIWIN catalogue)."""
    tan_beta = lead_m / (math.pi * nominal_diameter_m)
    return 0.05 / math.sqrt(tan_beta)


@compiled_only
def screw_friction_torque(speed_rad_s, base_torque_nm, drag_coefficient, preload_n, lead_m, smoothing_rad_s):
    """T_f sgn(omega) with T_f = T_0 + K_p F_pre P_h / (2 pi) (bearing/seal drag + HIWIN preload drag)."""
    t_f = base_torque_nm + drag_coefficient * preload_n * lead_m / (2.0 * math.pi)
    return t_f * smooth_sign(speed_rad_s, smoothing_rad_s)
