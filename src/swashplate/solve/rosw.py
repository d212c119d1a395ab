"""A compiled Rosenbrock-W integrator that reuses its Jacobian and LU factors across steps: ROS34PW2, in numba.

Method: ROS34PW2 of Rang & Angermann, "New Rosenbrock W-methods of order 3 for partial differential algebraic
equations of index 1", BIT 45 (2005) 761-787: four stages, order 3 with an embedded order-2 solution, L-stable,
stiffly accurate, and a **W-method**: it keeps order 3 for *any* matrix ``W`` in place of the Jacobian
``J = ∂f/∂y`` (Hairer & Wanner, *Solving ODEs II*, 2nd ed. 1996, §IV.7 "W-methods", Steihaug & Wolfbrandt 1979).
The error estimate then still measures the true local error, so ``J`` need not be fresh: it is computed at the
start, after an error-test failure when it is older than the current step, after a non-finite stage, and after
``jac_max_age`` accepted steps — and reused in between, as CVODE and LSODA reuse theirs. The iteration matrix
``I/(hγ) - J`` is factored only when ``J`` or ``h`` changes; a proposed step increase below ``HOLD_FACTOR`` keeps
``h`` and the factors.

In the transformed variables of Hairer & Wanner eq. (7.23) (``u = Γ k``), with ``γ = 0.4358665215``::

    (I/(hγ) - J) u_i = f(t + c_i h, y + Σ_{j<i} a_ij u_j) + d_i h f_t + Σ_{j<i} (C_ij / h) u_j     i = 1..4
    y_new = y + Σ m_j u_j,     error = Σ (m_j - m̂_j) u_j

where ``a = α Γ⁻¹``, ``C = diag(1/γ) - Γ⁻¹``, ``m = b Γ⁻¹``, ``c``, ``d`` the row sums of ``α`` and ``Γ``
(computed below from the published ``α, Γ, b, b̂``). Stage 1 reuses ``f(t, y)`` of the previous step (its last
right-hand side call, at the accepted point): 3 new calls per step plus one at the accepted point.

The stepping loop (step-size control with exponent 1/3, the Jacobian and its reuse, LU factors, pause and
resume for a progress display) is :mod:`swashplate.solve._engine`, shared with Rodas4 (:mod:`.rosenbrock`).
Dense output: the cubic Hermite interpolant through ``(y, f)`` at both ends of each step (third order, as the
method).
"""

from __future__ import annotations

import math

import numpy as np

from . import _driver, _engine
from ._engine import STATUS_NONFINITE, STATUS_OK  # noqa: F401 (re-exported)

__all__ = ["solve", "TABLEAU", "GAMMA", "STATUS_NONFINITE"]

# ---- ROS34PW2 in the form of Rang & Angermann (2005), Table 3.1 -------------------------------------------
_G = 0.435866521508459
_ALPHA = np.array([
    [0.0, 0.0, 0.0, 0.0],
    [0.87173304301691801, 0.0, 0.0, 0.0],
    [0.84457060015369423, -0.11299064236484185, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
])
_GAMMA = np.array([
    [_G, 0.0, 0.0, 0.0],
    [-0.87173304301691801, _G, 0.0, 0.0],
    [-0.90338057013044082, 0.054180672388095326, _G, 0.0],
    [0.24212380706095346, -1.2232505839045147, 0.54526025533510214, _G],
])
_B = np.array([0.24212380706095346, -1.2232505839045147, 1.5452602553351020, _G])
_BHAT = np.array([0.37810903145819369, -0.096042292212423178, 0.5, 0.2179332607542295])


def _transformed():
    gi = np.linalg.inv(_GAMMA)
    a = _ALPHA @ gi
    c = np.diag(1.0 / np.diag(_GAMMA)) - gi
    m = _B @ gi
    me = (_B - _BHAT) @ gi
    return np.tril(a, -1), np.tril(c, -1), m, me, _ALPHA.sum(axis=1), _GAMMA.sum(axis=1)


#: (a, C, m, m - m̂, c, d) of the transformed form (module docstring).
TABLEAU = _transformed()
GAMMA = _G
ERR_EXP = 1.0 / 3.0  # embedded order 2: error ~ h^3
#: A proposed step increase by less than this factor keeps h and the LU factors of I/(h gamma) - J.
HOLD_FACTOR = 1.2
#: Run-time tableau of :func:`swashplate.solve._engine.advance` (no H rows: Hermite dense output).
ENGINE_TABLEAU = _engine.Tableau(*TABLEAU, np.zeros((0, 4)), GAMMA, ERR_EXP, HOLD_FACTOR)


def solve(kernel, t0, t1, y0, rtol, atol, *, args=(), jac_kernel=None, max_step=math.inf, first_step=None,
          max_steps=None, jac_max_age=None, autonomous=False, inplace=None, progress=None, pauses: int = 100):
    """Integrate with ROS34PW2 and return ``(t_steps, sol, nfev, njev, n_rejected, status, message, n_lu)``.

    ``sol(t)`` evaluates the dense output: shape ``(n,)`` for a scalar ``t``, else ``(n, len(t))``.
    ``progress(t)``, if given, is called ``pauses`` times along the run (the steps do not depend on it).
    """
    from ._constants import ROSW_JAC_MAX_AGE

    return _driver.solve("ROS34PW2", ENGINE_TABLEAU, kernel, t0, t1, y0, rtol, atol, args=args,
                         jac_kernel=jac_kernel, max_step=max_step, first_step=first_step, max_steps=max_steps,
                         jac_max_age=ROSW_JAC_MAX_AGE if jac_max_age is None else jac_max_age, autonomous=autonomous,
                         inplace=inplace, progress=progress, pauses=pauses)
