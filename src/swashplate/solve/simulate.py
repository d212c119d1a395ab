"""The one solver entry point: :func:`simulate`.

It integrates an :class:`~swashplate.systems.ode_system.OdeSystem` with a backend from the registry, restarting only
at the system's input discontinuities (the progress display is fed from inside the run and never cuts it), samples the dense output at the requested rate, computes the named output
signals, and checks the answer. A failed or diverging solve raises :class:`~swashplate.errors.SolverError`.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..errors import SolverError
from ..io import check_trace_memory
from ._constants import PROGRESS_DELAY_S
from .backends import BACKENDS
from .ode_system import OdeSystem
from .options import SolverOptions
from .result import SimulationResult, SolverStats

__all__ = ["simulate"]


def _segments(t0: float, t1: float, breakpoints) -> list[tuple[float, float]]:
    edges = {t0, t1}
    edges.update(b for b in breakpoints if t0 < b < t1)
    e = sorted(edges)
    return [(a, b) for a, b in zip(e[:-1], e[1:], strict=True) if b - a > 1e-12 * max(1.0, abs(b))]


class _Progress:
    """Progress display fed from inside the backend's run (``self(t)``): a tqdm bar that appears once the run has
    taken ``delay_s`` of wall time (at once for ``delay_s = 0``). It never touches the integration."""

    def __init__(self, t0: float, t1: float, desc: str, delay_s: float):
        self.t0, self.t1, self.desc, self.delay_s = t0, t1, desc, delay_s
        self.wall0 = time.perf_counter()
        self.bar = None
        self.shown = 0.0

    def __call__(self, t: float) -> None:
        if self.bar is None:
            if time.perf_counter() - self.wall0 < self.delay_s:
                return
            from tqdm import tqdm

            self.bar = tqdm(
                total=round(self.t1 - self.t0, 9), unit="sim-s", desc=self.desc, leave=False,
                bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.3f}/{total:.3f} sim-s [{elapsed}<{remaining}]",
            )
        done = round(min(max(t - self.t0, 0.0), self.t1 - self.t0), 9)
        if done > self.shown:
            self.bar.update(done - self.shown)
            self.shown = done

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def simulate(
    system: OdeSystem,
    duration_s: float,
    options: SolverOptions | None = None,
    *,
    t_start_s: float = 0.0,
    description: str | None = None,
    resample=None,
) -> SimulationResult:
    """Integrate ``system`` over ``[t_start_s, t_start_s + duration_s]`` and return sampled signals.

    ``resample(t_out, Y) -> times``, if given, is called with the sampled states after the solve; the solver's
    dense output is evaluated at the times it returns (within the run) and the outputs there are stored in
    ``result.metadata["resampled"]`` (``{"time_s": times, "signals": {...}}``), independent of the sample rate.
    """
    options = options or SolverOptions()
    if not (duration_s > 0 and math.isfinite(duration_s)):
        raise SolverError(f"duration {duration_s!r} s: must be a positive finite number of seconds")
    method = options.resolved_method(system)
    backend = BACKENDS[method]
    t0, t1 = float(t_start_s), float(t_start_s + duration_s)
    # the trace held in memory (every output and state sampled, and time), refused before any work if too large
    check_trace_memory(duration_s, options.sample_rate_hz, len(system.output_units))
    n_samples = max(2, int(round(duration_s * options.sample_rate_hz)) + 1)
    t_out = np.linspace(t0, t1, n_samples)
    atol_scale = options.atol_scale
    if options.method == "auto" and method == getattr(system, "auto_method", None):
        atol_scale *= getattr(system, "auto_atol_scale", 1.0)  # the system's own choice of method and tolerance
    atol = np.asarray(system.atol, dtype=float) * atol_scale
    y = np.array(system.y0, dtype=float)
    if not np.all(np.isfinite(y)):
        bad = [n for n, v in zip(system.state_names, y, strict=True) if not np.isfinite(v)]
        raise SolverError(f"{system.name}: initial state {', '.join(bad)} is not finite; check the parameters")

    show = options.progress
    segs = _segments(t0, t1, system.breakpoints)
    Y = np.empty((len(y), n_samples))
    filled = np.zeros(n_samples, dtype=bool)
    dense = []  # (a, b, sol) of each segment, kept only when resampling
    nfev = njev = steps = 0
    nrej: int | None = 0
    wall0 = time.perf_counter()
    bar = None if show is False else _Progress(t0, t1, description or system.name, 0.0 if show else PROGRESS_DELAY_S)
    try:
        for a, b in segs:
            try:
                with np.errstate(all="ignore"):
                    r = backend(system, a, b, y, options.rtol, atol, options.max_step_s, progress=bar,
                                **options.backend_options)
            except SolverError:
                raise
            except Exception as exc:  # a kernel error (e.g. ZeroDivision) becomes a SolverError
                raise SolverError(
                    f"{system.name}: the right-hand side failed between t = {a:.6g} s and {b:.6g} s "
                    f"({type(exc).__name__}: {exc}); check the parameters"
                ) from None
            nfev += r.nfev
            njev += r.njev
            nrej = None if nrej is None or r.nrej is None else nrej + r.nrej
            steps += max(len(r.t_steps) - 1, 0)
            if not r.success:
                t_fail = float(r.t_steps[-1]) if len(r.t_steps) else a
                raise SolverError(
                    f"{system.name}: {method} failed at t = {t_fail:.6g} s ({r.message}); "
                    "try --method Radau or a tighter rtol, or check the parameters for a non-physical value"
                )
            if resample is not None:
                dense.append((a, b, r.sol))
            mask = (t_out >= a) & (t_out <= b)
            if mask.any():
                Y[:, mask] = r.sol(t_out[mask])
                filled |= mask
            y = np.asarray(r.sol(np.array([b])))[:, 0]
            if not np.all(np.isfinite(y)):
                raise SolverError(
                    f"{system.name}: the solution became non-finite before t = {b:.6g} s; "
                    "the model diverged: check gains and parameters, or try a tighter rtol"
                )
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - wall0
    if not filled.all() or not np.all(np.isfinite(Y)):
        bad_t = t_out[~np.all(np.isfinite(Y), axis=0) | ~filled]
        raise SolverError(
            f"{system.name}: non-finite solution from t = {bad_t[0]:.6g} s; the model diverged: "
            "check gains and parameters, or try a tighter rtol"
        )
    if system.check is not None:
        msg = system.check(t_out, Y)
        if msg:
            raise SolverError(f"{system.name}: {msg}")
    signals = dict(system.outputs(t_out, Y))
    bad = _nonfinite_output(signals)
    if bad is not None:
        k = int(np.argmin(np.isfinite(signals[bad])))
        raise SolverError(f"{system.name}: output {bad} is not finite at t = {t_out[k]:.6g} s")
    stats = SolverStats(
        method=method,
        rhs_calls=nfev,
        jacobian_evals=njev,
        steps=steps,
        segments=len(segs),
        wall_time_s=wall,
        rtol=options.rtol,
        rejected_steps=nrej,
        atol_scale=atol_scale,
    )
    metadata = dict(system.metadata)
    if resample is not None:
        metadata["resampled"] = _resampled(system, dense, np.asarray(resample(t_out, Y), dtype=float))
    return SimulationResult(
        name=system.name,
        time_s=t_out,
        signals=signals,
        units=dict(system.output_units),
        states=Y,
        state_names=system.state_names,
        stats=stats,
        metadata=metadata,
    )


def _nonfinite_output(signals: dict) -> str | None:
    """The first output (in order) with a non-finite value, or None.

    A composed system's outputs are rows of one sampled array and of the states (:func:`~swashplate.systems.
    ode_system.to_ode_system`), so each distinct underlying buffer is checked once (one ``isfinite`` pass instead of
    one per signal); only when a buffer holds a non-finite value are the
    signals searched one by one."""
    seen: dict[int, bool] = {}
    for v in signals.values():
        a = np.asarray(v)
        b = a.base if isinstance(a.base, np.ndarray) else a
        ok = seen.get(id(b))
        if ok is None:
            ok = seen[id(b)] = bool(np.isfinite(b).all())
        if not ok:
            break
    else:
        return None
    return next((name for name, v in signals.items() if not np.isfinite(v).all()), None)


def _resampled(system: OdeSystem, dense: list, times: np.ndarray) -> dict:
    """The outputs of ``system`` at ``times`` from the segments' dense outputs ``(a, b, sol)``."""
    Yd = np.empty((len(system.y0), len(times)))
    done = np.zeros(len(times), dtype=bool)
    for a, b, sol in dense:
        m = (times >= a) & (times <= b) & ~done
        if m.any():
            Yd[:, m] = sol(times[m])
            done |= m
    if not done.all():
        raise SolverError(f"{system.name}: resampling times outside the run [{dense[0][0]:.6g}, {dense[-1][1]:.6g}] s")
    return {"time_s": times, "signals": dict(system.outputs(times, Yd))}

