"""A small registry of integrators for stiff problems.

Contract of a backend: ``backend(system, t0, t1, y0, rtol, atol, max_step, progress=None, **options)`` integrates
``dy/dt = system.rhs(t, y)`` (or its compiled ``system.kernel``; see :class:`~swashplate.solve.OdeSystem`) from
``t0`` to ``t1`` in **one** run and returns a :class:`BackendResult` with the accepted step times, a dense-output
callable ``sol(t_array) -> (n_states, n_t)`` valid on ``[t0, t1]``, the number of right-hand side and Jacobian
evaluations, of rejected steps (None where the backend does not report them), a success flag and a message.
``progress(t)``, if given, is called from inside the run as it advances; it must not change a single step. The
Jacobian comes from the system (``OdeSystem.jac`` for the scipy backends, ``OdeSystem.jac_kernel`` for the
compiled ones), never from ``options``. A backend does not print, except the one line saying that a compiled
integrator is being compiled for a model (once per model and install).

Every entry is exercised by the test suite (tests are parametrised over :data:`BACKENDS`).

The default method ``auto`` (:class:`~swashplate.solve.SolverOptions`) is the system's own choice
(``OdeSystem.auto_method``, with ``auto_atol_scale``: Rodas4 for every model of the mechanism or the pump), else
ROS34PW2 for a system with a compiled kernel (the valve baseline), else LSODA; LSODA and Radau stay as cross-checks (``tests/evals/test_golden.py`` holds both to the same
tight-tolerance reference).

* ``LSODA``: ODEPACK's automatic Adams/BDF switching with a finite-difference Jacobian
  (Petzold 1983). Right for problems that are stiff in some phases only, such as LuGre bristles that are
  stiff while sliding and mild while sticking.
* ``BDF``: variable-order (1-5) backward differentiation formulas, stiff, low to medium accuracy
  (Shampine & Reichelt 1997, SciPy ``solve_ivp``).
* ``Radau``: implicit Runge-Kutta Radau IIA of order 5, stiff, L-stable, accurate; costlier per step
  (Hairer & Wanner 1996).
* ``Rodas4``: compiled L-stable Rosenbrock method of order 4(3) with a continuous extension (Hairer & Wanner
  1996, §IV.7, ``rodas.f``), integrating entirely in numba, a fresh Jacobian every step
  (:mod:`swashplate.solve.rosenbrock`).
* ``ROS34PW2``: compiled L-stable Rosenbrock-W method of order 3(2) (Rang & Angermann 2005) that reuses its
  Jacobian and LU factors over many steps (:mod:`swashplate.solve.rosw`); needs the compiled ``kernel``. It runs
  with every absolute tolerance / 100 (``ROSW_ATOL_FACTOR``: at the systems' own atol its answer is atol-limited).

The scipy backends are stepped here (``OdeSolver.step``, exactly the loop of ``solve_ivp``) so that a progress
display can be fed from inside the run.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import SolverError
from ._constants import ROSW_ATOL_FACTOR

__all__ = ["BackendResult", "BACKENDS", "COMPILE_SECONDS"]

#: Rough cold compile time of a compiled integrator entry point on a 2-core machine (seconds): a per-kernel one.
COMPILE_SECONDS = {"Rodas4": 20, "ROS34PW2": 20}
#: The same for the shared one (every composed model, once per install), beside a first run's other compilations.
SHARED_COMPILE_SECONDS = 10


@dataclass(frozen=True)
class BackendResult:
    t_steps: np.ndarray
    sol: Callable[[np.ndarray], np.ndarray]
    nfev: int
    njev: int
    success: bool
    message: str
    nrej: int | None = None


def _no_jac_option(system, options: dict, method: str) -> dict:
    if "jac" in options:
        raise SolverError(
            f"{system.name}: backend option jac= is not accepted ({method}); the Jacobian belongs to the system: "
            "set OdeSystem.jac (Python callable, scipy backends) or OdeSystem.jac_kernel (numba, compiled backends)"
        )
    return options


def _scipy_backend(method: str):
    def run(system, t0, t1, y0, rtol, atol, max_step, progress=None, **options) -> BackendResult:
        # imported here: scipy.integrate is slow to import, and the compiled integrators (the defaults), the
        # background compilations and the pool workers never use it
        from scipy import integrate

        cls = getattr(integrate, method)
        options = _no_jac_option(system, dict(options), method)
        if system.jac is not None:
            options["jac"] = system.jac
        solver = cls(system.rhs, t0, y0, t1, rtol=rtol, atol=atol, max_step=max_step, **options)
        ts, interpolants, message = [t0], [], None
        while solver.status == "running":
            message = solver.step()
            if solver.status == "failed":
                break
            if solver.t == ts[-1]:
                continue
            ts.append(solver.t)
            interpolants.append(solver.dense_output())
            if progress is not None:
                progress(solver.t)
        ok = solver.status == "finished"
        t_steps = np.array(ts)
        if interpolants:
            sol = integrate.OdeSolution(t_steps, interpolants)
        else:
            y_first = np.asarray(y0, float)

            def sol(t):
                return np.repeat(y_first[:, None], np.size(t), axis=1)
        msg = "the solver successfully reached the end of the integration interval" if ok else (
            f"{method} failed at t = {solver.t:.9g} s: {message}")
        return BackendResult(t_steps=t_steps, sol=sol, nfev=int(solver.nfev), njev=int(solver.njev), success=ok,
                             message=msg, nrej=None)

    run.__name__ = f"scipy_{method}"
    return run


def _need_kernel(system, method: str) -> None:
    if system.kernel is None or not hasattr(system.kernel, "py_func"):
        raise SolverError(
            f"{system.name}: solver method {method} integrates in compiled code and needs the system's compiled "
            "right-hand side (OdeSystem.kernel = a numba @njit kernel(t, y, *kernel_args) -> dy), which this "
            "system does not provide; use --method LSODA (or BDF, Radau) instead"
        )


def _check_options(system, options: dict, allowed: set, method: str) -> None:
    unknown = sorted(set(_no_jac_option(system, options, method)) - allowed)
    if unknown:
        raise SolverError(
            f"{system.name}: solver backend option(s) {', '.join(unknown)} not understood by {method}; "
            f"allowed: {', '.join(sorted(allowed))}"
        )


_ANNOUNCED: set = set()


def _announce(method: str, system, run, kind: str, inplace: bool = True) -> None:
    """One line on the terminal when the compiled integrator is about to be compiled (``kind`` of
    :func:`~swashplate.solve._driver.runner`: ``shared`` once per install for every model, ``generated`` once per
    model, ``process`` once per process; ``inplace``: which of the two shared entry points)."""
    from . import _shared
    from ._codegen import is_cached

    key = ("shared", inplace) if kind == "shared" else run
    if key in _ANNOUNCED:  # one entry point serves both compiled methods
        return
    _ANNOUNCED.add(key)
    if kind == "shared":
        if _shared.is_cached(inplace):
            return
        ago = _shared.background_started() if inplace else None  # the child compiles the in-place one
        if ago is not None:
            print(f"compiling the model's kernels while the compiled integrator (Rodas4, ROS34PW2) compiles in the "
                  f"background ({ago:.0f} s so far, ~{SHARED_COMPILE_SECONDS} s in all, once per install)",
                  file=sys.stderr, flush=True)
            return
        if _shared.compiling_elsewhere(inplace):  # a parallel worker's or another command's compilation: no line of ours
            return
        print(f"compiling the compiled integrator (Rodas4, ROS34PW2) for every model (once per install, then loaded "
              f"from the disk cache, ~{SHARED_COMPILE_SECONDS} s)", file=sys.stderr, flush=True)
        return
    if kind == "generated" and is_cached(run):
        return
    where = "once, then loaded from the disk cache" if kind == "generated" else "once per process: kernel not importable"
    print(f"compiling the {method} integrator for {system.name} ({where}, ~{COMPILE_SECONDS[method]} s)",
          file=sys.stderr, flush=True)


def _precompile_while_waiting(system, jac_kernel, inplace=None) -> None:
    """While another process compiles the integrator (the background child of
    :func:`~swashplate.solve._shared.compile_in_background`, or a parallel worker), compile the model's own kernels
    at the signatures the integrator calls them with, instead of after it."""
    from . import _driver, _shared

    if _shared.is_cached() or not (_shared.background_started() is not None or _shared.compiling_elsewhere()):
        return
    _driver.dense_eval_compiled()
    if inplace is not None:
        pairs = ((inplace[0], _shared.EVALUATE_SIGNATURE), (inplace[1] if jac_kernel is not None else None,
                                                           _shared.JAC_INTO_SIGNATURE))
    else:
        pairs = ((system.kernel, _shared.RHS_SIGNATURE), (jac_kernel, _shared.JAC_SIGNATURE))
    for k, sig in pairs:
        if k is not None and hasattr(k, "compile"):
            k.compile(sig)


def _compiled_backend(method: str, module: str, allowed: set, atol_factor: float = 1.0, composed: bool = False):
    """A backend running the compiled Rosenbrock loop (:mod:`._engine`) with the tableau of ``module``, every absolute
    tolerance times ``atol_factor``; ``composed``: without a ``jac_kernel``, the system's composed Jacobian
    (:attr:`~swashplate.systems.ode_system.OdeSystem.composed_jacobian`) instead of the in-loop differences."""

    def run(system, t0, t1, y0, rtol, atol, max_step, progress=None, **options) -> BackendResult:
        import importlib

        from . import _driver

        _need_kernel(system, method)
        _check_options(system, options, allowed, method)
        jac = system.jac_kernel
        if jac is None and composed:
            jac = getattr(system, "composed_jacobian", None)
        inplace = getattr(system, "inplace_kernels", None)
        if inplace is not None and jac is not None and jac is not getattr(system, "composed_jacobian", None):
            inplace = None  # a Jacobian of the user's own: the forms that return arrays
        entry, kind = _driver.runner(system.kernel, jac, tuple(system.kernel_args),
                                     None if inplace is None else inplace[:2])
        _announce(method, system, entry, kind, inplace is not None)
        hook = getattr(system, "before_inplace_jacobian", None)
        if kind == "shared" and inplace is not None and jac is not None and hook is not None:
            hook()  # a child compiling the shape's Jacobian: its work, not ours
        if kind == "shared":
            _precompile_while_waiting(system, jac, inplace)
        t_steps, sol, nfev, njev, nrej, status, msg, *_ = importlib.import_module(f".{module}", __package__).solve(
            system.kernel, t0, t1, y0, rtol, atol * atol_factor, args=system.kernel_args, jac_kernel=jac,
            max_step=max_step, autonomous=getattr(system, "autonomous", False), inplace=inplace, progress=progress,
            **options,
        )
        return BackendResult(t_steps=t_steps, sol=sol, nfev=nfev, njev=njev, success=status == 0, message=msg,
                             nrej=nrej)

    run.__name__ = f"compiled_{method}"
    return run


BACKENDS: dict[str, Callable[..., BackendResult]] = {
    "LSODA": _scipy_backend("LSODA"),
    "BDF": _scipy_backend("BDF"),
    "Radau": _scipy_backend("Radau"),
    # Rodas4 needs a fresh Jacobian every step: the composed one (one compiled call) instead of n + 1 right-hand sides
    "Rodas4": _compiled_backend("Rodas4", "rosenbrock", {"max_steps", "first_step"}, composed=True),
    "ROS34PW2": _compiled_backend("ROS34PW2", "rosw", {"max_steps", "first_step", "jac_max_age"}, ROSW_ATOL_FACTOR),
}
