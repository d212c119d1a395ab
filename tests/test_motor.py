"""Servo motor (Eqs 11-13): at constant voltage and no load it settles at V / C_e."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from swashplate.physics.motor import armature_current_rate, motor_torque


@pytest.mark.parametrize("volt", [24.0, 100.0, 300.0])
def test_no_load_speed_is_voltage_over_back_emf(paper_params, volt):
    m = paper_params.motor
    j = m.rotor_inertia_kg_m2

    def f(t, y):
        i, w = y
        return [
            armature_current_rate(volt, i, w, m.resistance_ohm, m.inductance_h, m.back_emf_v_s_per_rad),
            motor_torque(i, m.torque_constant_nm_per_a) / j,  # no load, no damping
        ]

    sol = solve_ivp(f, (0, 0.5), [0.0, 0.0], method="Radau", rtol=1e-10, atol=1e-10)
    assert sol.y[1, -1] == pytest.approx(volt / m.back_emf_v_s_per_rad, rel=1e-6)
    assert abs(sol.y[0, -1]) < 1e-6  # no torque needed at no load
    # the whole transient against the closed-form solution of the linear system x' = A x + b V
    a = np.array([[-m.resistance_ohm / m.inductance_h, -m.back_emf_v_s_per_rad / m.inductance_h],
                  [m.torque_constant_nm_per_a / j, 0.0]])
    b = np.array([volt / m.inductance_h, 0.0])
    t = 2e-3
    exact = np.linalg.solve(a, (expm(a * t) - np.eye(2)) @ b)
    sol2 = solve_ivp(f, (0, t), [0.0, 0.0], method="Radau", rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(sol2.y[:, -1], exact, rtol=1e-6)
