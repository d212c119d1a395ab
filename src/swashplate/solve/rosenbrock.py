"""Rodas4: the compiled, L-stable, stiffly accurate Rosenbrock method of order 4(3), entirely in numba.

Method: RODAS of order 4 with an embedded order-3 error estimate and a continuous extension of order 3 (Hairer &
Wanner, *Solving Ordinary Differential Equations II*, 2nd ed. 1996, §IV.7, Table 7.2 and eq. (7.25)). Coefficients:
Hairer's Fortran code ``rodas.f`` (subroutine ``ROCOE``, ``METH = 1``), in the transformed form of Hairer & Wanner
eq. (7.23) (the same table as DifferentialEquations.jl ``Rodas4``). For ``y' = f(t, y)`` with ``J = ∂f/∂y``,
``f_t = ∂f/∂t``, ``γ = 1/4``::

    (I/(hγ) - J) k_i = f(t + c_i h, y + Σ_j a_ij k_j) + d_i h f_t + Σ_j (C_ij / h) k_j      i = 1..6
    y_new = y + Σ_{j<5} a_5j k_j + k_5 + k_6          (stages 5 and 6 sit at t + h: stiffly accurate)
    error = k_6 (difference between the order-4 and the embedded order-3 solutions)
    y(t + s h) = (1 - s) y + s (y_new + (1 - s) (q_1 + s q_2)),   q_1 = Σ h_1j k_j,  q_2 = Σ h_2j k_j.

Rosenbrock methods keep their order only with the exact Jacobian, so ``J`` and ``f_t`` are recomputed at every
accepted step (``jac_every = 1``; from ``jac_kernel`` when the system has one, else by compiled forward
differences); a rejected step keeps ``J`` and refactors ``I/(hγ) - J``. The stepping loop, step-size control and
dense output are those of :mod:`swashplate.solve._engine`, shared with ROS34PW2 (:mod:`.rosw`).

The right-hand side is a numba ``@njit`` function ``kernel(t, y, *kernel_args) -> dy``; :func:`solve` integrates.
"""

from __future__ import annotations

import math

import numpy as np

from . import _driver, _engine
from ._engine import STATUS_MAX_STEPS, STATUS_MESSAGES, STATUS_NONFINITE, STATUS_OK  # noqa: F401 (re-exported)

__all__ = ["solve", "TABLEAU", "STATUS_MESSAGES", "STATUS_NONFINITE", "STATUS_MAX_STEPS", "STATUS_OK"]

# ---- Rodas4 tableau (Hairer's rodas.f, ROCOE, METH = 1) -------------------------------------------------
GAMMA = 0.25
C2 = 0.386
C3 = 0.21
C4 = 0.63
D1 = 0.25
D2 = -0.1043
D3 = 0.1035
D4 = -0.3620000000000023e-01
A21 = 0.1544000000000000e01
A31 = 0.9466785280815826e00
A32 = 0.2557011698983284e00
A41 = 0.3314825187068521e01
A42 = 0.2896124015972201e01
A43 = 0.9986419139977817e00
A51 = 0.1221224509226641e01
A52 = 0.6019134481288629e01
A53 = 0.1253708332932087e02
A54 = -0.6878860361058950e00
C21 = -0.5668800000000000e01
C31 = -0.2430093356833875e01
C32 = -0.2063599157091915e00
C41 = -0.1073529058151375e00
C42 = -0.9594562251023355e01
C43 = -0.2047028614809616e02
C51 = 0.7496443313967647e01
C52 = -0.1024680431464352e02
C53 = -0.3399990352819905e02
C54 = 0.1170890893206160e02
C61 = 0.8083246795921522e01
C62 = -0.7981132988064893e01
C63 = -0.3152159432874371e02
C64 = 0.1631930543123136e02
C65 = -0.6058818238834054e01
H21 = 0.1012623508344586e02
H22 = -0.7487995877610167e01
H23 = -0.3480091861555747e02
H24 = -0.7992771707568823e01
H25 = 0.1025137723295662e01
H31 = -0.6762803392801253e00
H32 = 0.6087714651680015e01
H33 = 0.1643084320892478e02
H34 = 0.2476722511418386e02
H35 = -0.6594389125716872e01


def _tableau() -> tuple:
    a = np.zeros((6, 6))
    a[1, 0] = A21
    a[2, :2] = A31, A32
    a[3, :3] = A41, A42, A43
    a[4, :4] = A51, A52, A53, A54
    a[5, :5] = A51, A52, A53, A54, 1.0
    C = np.zeros((6, 6))
    C[1, 0] = C21
    C[2, :2] = C31, C32
    C[3, :3] = C41, C42, C43
    C[4, :4] = C51, C52, C53, C54
    C[5, :5] = C61, C62, C63, C64, C65
    m = np.array([A51, A52, A53, A54, 1.0, 1.0])
    e = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    c = np.array([0.0, C2, C3, C4, 1.0, 1.0])
    d = np.array([D1, D2, D3, D4, 0.0, 0.0])
    H = np.array([[H21, H22, H23, H24, H25, 0.0], [H31, H32, H33, H34, H35, 0.0]])
    # embedded order 3: error ~ h^4; the Jacobian is fresh every step, so holding h gains nothing (hold = 1)
    return _engine.Tableau(a, C, m, e, c, d, H, GAMMA, 0.25, 1.0)


#: Run-time tableau of :func:`swashplate.solve._engine.advance`.
TABLEAU = _tableau()


def solve(kernel, t0, t1, y0, rtol, atol, *, args=(), jac_kernel=None, max_step=math.inf, first_step=None,
          max_steps=None, jac_every=1, autonomous=False, inplace=None, progress=None):
    """Integrate with Rodas4 and return ``(t_steps, sol, nfev, njev, n_rejected, status, message)``.

    ``sol(t)`` evaluates the continuous extension: shape ``(n,)`` for a scalar ``t``, else ``(n, len(t))``.
    """
    return _driver.solve("Rodas4", TABLEAU, kernel, t0, t1, y0, rtol, atol, args=args, jac_kernel=jac_kernel,
                         max_step=max_step, first_step=first_step, max_steps=max_steps, jac_max_age=jac_every,
                         autonomous=autonomous, inplace=inplace, progress=progress)[:7]
