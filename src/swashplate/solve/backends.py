"""A small registry of integrators for stiff problems.

Contract of a backend: ``backend(system, t0, t1, y0, rtol, atol, max_step, **options)`` integrates
``dy/dt = system.rhs(t, y)`` (or its compiled ``system.kernel``; see :class:`~swashplate.solve.OdeSystem`) from
``t0`` to ``t1`` and returns a :class:`BackendResult` with the accepted step
times, a dense-output callable ``sol(t_array) -> (n_states, n_t)`` valid on ``[t0, t1]``, the number of
right-hand side and Jacobian evaluations, a success flag and a message. It must not print.

Every entry is exercised by the test suite (tests are parametrised over :data:`BACKENDS`).

* ``LSODA`` (default): ODEPACK's automatic Adams/BDF switching with a finite-difference Jacobian
  (Petzold 1983). Right for problems that are stiff in some phases only, such as LuGre bristles that are
  stiff while sliding and mild while sticking. Fastest accurate choice on our plant proxy.
* ``BDF``: variable-order (1-5) backward differentiation formulas, stiff, low to medium accuracy
  (Shampine & Reichelt 1997, SciPy ``solve_ivp``).
* ``Radau``: implicit Runge-Kutta Radau IIA of order 5, stiff, L-stable, accurate; costlier per step
  (Hairer & Wanner 1996).
* ``Rodas4``: compiled L-stable Rosenbrock method of order 4(3) with a continuous extension (Hairer & Wanner
  1996, §IV.7, ``rodas.f``), integrating entirely in numba: needs the system's compiled ``kernel`` (see
  :mod:`swashplate.solve.rosenbrock`). Several times faster than LSODA on the per-chamber pump.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["BackendResult", "BACKENDS"]


@dataclass(frozen=True)
class BackendResult:
    t_steps: np.ndarray
    sol: Callable[[np.ndarray], np.ndarray]
    nfev: int
    njev: int
    success: bool
    message: str


def _scipy_backend(method: str):
    def run(system, t0, t1, y0, rtol, atol, max_step, **options) -> BackendResult:
        if system.jac is not None and "jac" not in options:
            options = dict(options, jac=system.jac)
        res = solve_ivp(
            system.rhs,
            (t0, t1),
            y0,
            method=method,
            rtol=rtol,
            atol=atol,
            max_step=max_step,
            dense_output=True,
            **options,
        )
        sol = res.sol if res.sol is not None else (lambda t: np.full((len(y0), np.size(t)), np.nan))
        return BackendResult(
            t_steps=res.t,
            sol=sol,
            nfev=int(res.nfev),
            njev=int(res.njev),
            success=bool(res.success),
            message=str(res.message),
        )

    run.__name__ = f"scipy_{method}"
    return run


def _rodas4_backend(system, t0, t1, y0, rtol, atol, max_step, **options) -> BackendResult:
    from ..errors import SolverError
    from .rosenbrock import solve

    if system.kernel is None or not hasattr(system.kernel, "py_func"):
        raise SolverError(
            f"{system.name}: solver method Rodas4 integrates in compiled code and needs the system's compiled "
            "right-hand side (OdeSystem.kernel = a numba @njit kernel(t, y, *kernel_args) -> dy), which this "
            "system does not provide; use --method LSODA (or BDF, Radau) instead"
        )
    options = dict(options)
    options.pop("jac", None)  # a Python Jacobian cannot be called from compiled code (jac_kernel is used instead)
    allowed = {"max_steps", "first_step"}
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise SolverError(
            f"{system.name}: solver backend option(s) {', '.join(unknown)} not understood by Rodas4; "
            f"allowed: {', '.join(sorted(allowed))}"
        )
    t_steps, sol, nfev, njev, _nrej, status, msg = solve(
        system.kernel, t0, t1, y0, rtol, atol, args=system.kernel_args, jac_kernel=system.jac_kernel,
        max_step=max_step, **options,
    )
    return BackendResult(t_steps=t_steps, sol=sol, nfev=nfev, njev=njev, success=status == 0, message=msg)


BACKENDS: dict[str, Callable[..., BackendResult]] = {
    "LSODA": _scipy_backend("LSODA"),
    "BDF": _scipy_backend("BDF"),
    "Radau": _scipy_backend("Radau"),
    "Rodas4": _rodas4_backend,
}
