"""Servo motor as a DC-equivalent RL armature (paper Eqs 11-13, model-spec §1.1).

    V = L di/dt + R i + V_e,     V_e = C_e * omega0,     T_m = K_2 i

The paper writes V_e = C_e * dtheta1/dt; the back-EMF belongs to the motor shaft (omega0 = dtheta0/dt).
Limits: the current limit is a clamp on the current command of the drive's current loop, the voltage limit a
clamp on the armature voltage (DC bus); both live in the controller (``control/cascade.py``).
"""

from __future__ import annotations

from ..compile import compiled_only

__all__ = ["armature_current_rate", "motor_torque"]


@compiled_only
def armature_current_rate(voltage_v, current_a, speed_rad_s, resistance_ohm, inductance_h, back_emf_v_s_per_rad):
    """di/dt = (V - R i - C_e omega0) / L  (Eqs 11-12)."""
    return (voltage_v - resistance_ohm * current_a - back_emf_v_s_per_rad * speed_rad_s) / inductance_h


@compiled_only
def motor_torque(current_a, torque_constant_nm_per_a):
    """T_m = K_2 i  (Eq 13)."""
    return torque_constant_nm_per_a * current_a
