"""Frequency response of the two mechanisms: (a) linearised, (b) measured on the nonlinear model by sine testing.

(a) Linearised at rest at an operating angle (numerical Jacobian -> python-control ``StateSpace``):

* the closed loop T(s): swash angle command -> swash angle; its -3 dB cutoff is where |T(j w)| first falls
  3 dB below its DC gain (|T| at 1e-3 Hz);
* the loop transfer function L(s), for the phase and gain margins (``control.stability_margins``). The loop is
  broken at the output of the position controller, which both mechanisms drive from the error
  e = gamma* - gamma:

  - electromechanical (cascade): the plant G(s) is from the speed command w* (the position loop's output,
    rad/s of motor) to the swash angle, with the inner speed and current loops closed; L(s) = C_pos(s) G(s),
    C_pos = K_pos (1 + 1/(T_i s) + T_d s/(T_f s + 1)). G is linearised with K_pos = 0 for A and with
    K_pos = 1 (no integral/derivative) for B, so B = df/dw*.
  - valve-controlled: G(s) from the spool command u (before its clamp) to the swash angle; L = K_p (1 + 1/(T_i s)) G.

  With an error-driven controller and unity feedback, T = L / (1 + L): checked in the tests.

  Friction in the linearisation: at rest the smoothed Coulomb terms (cradle tanh, LuGre bristles) have
  stiction slopes (bristle spring sigma0 = 1e7 N/m to ground, cradle M_c / w = 1000 N*m*s/rad, screw drag
  T_f / w = 0.26 N*m*s/rad on the motor shaft, three times the speed loop's own gain) that hold only
  for micrometre motion (F_c / sigma0 = 4 um). A sine test of 0.1 deg already moves the nut 175 um, so the plate
  slides and friction is a bounded force (+-F_c). The linear model therefore leaves the Coulomb/LuGre terms out
  (the "sliding small-signal model"); the nonlinear sine test keeps them, and the agreement of (a) and (b) at
  small amplitude shows that they barely matter there.

(b) Measured: the nonlinear model, from rest at the offset, follows ``offset + A sin(2 pi f t)``; after the
transient (whole periods, at least ``SETTLE_MIN_S``) the fundamental of the swash angle is fitted by least
squares (offset + a sin + b cos over whole periods) -> gain sqrt(a^2 + b^2)/A and phase atan2(b, a). The cutoff is
interpolated (log-frequency) where the gain crosses -3 dB (re the static gain 1: both loops hold a constant
command within 0.01 deg, 0.001 dB).
Margins from the measurement use L = T / (1 - T) (the same unity-feedback identity), an equivalent-linear
(describing-function) estimate at that amplitude.

Large-signal limit: a rate limit R (plate rad/s) caps the output's slope. Its describing function depends only on
nu = 2 pi f A / R: gain 1 for nu <= 1 and, for a triangle output, 4 / (pi nu). :func:`rate_limit_cutoff_hz` gives
the -3 dB point of an ideal rate limiter, f = nu_3dB R / (2 pi A) with nu_3dB ~ 1.8 (computed, not assumed).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..solve import SolverOptions
from ..systems.signals import Signal
from .sine import (  # the sine tests, (b), live in .sine; re-exported here
    SinePoint,
    _sine_worker,
    fit_fundamental,
    run_parallel,
    sine_cost,
    sine_test,
)

__all__ = [
    "MECHANISMS",
    "LinearLoop",
    "SinePoint",
    "SineSweep",
    "linear_loop",
    "closed_loop_response",
    "loop_margins",
    "cutoff_frequency",
    "fit_fundamental",
    "sine_test",
    "sine_sweep",
    "margins_from_closed_loop",
    "rate_limit_cutoff_hz",
    "rate_limit_nu",
    "plate_rate_limit",
    "DC_FREQUENCY_HZ",
]

MECHANISMS = ("electromechanical", "valve")
#: Frequency at which the "DC" gain of a linear model is evaluated (Hz).
DC_FREQUENCY_HZ = 1e-3


def _check_mechanism(mechanism: str) -> None:
    from ..errors import ConfigError

    if mechanism not in MECHANISMS:
        raise ConfigError(f"--mechanism {mechanism!r}: allowed {', '.join(MECHANISMS)} (or 'both')")


# ------------------------------------------------------------------------------------------------ (a) linear


@dataclass(frozen=True)
class LinearLoop:
    """The linearised mechanism at ``angle_rad``: closed loop T, plant G, controller C, loop L = C G."""

    mechanism: str
    angle_rad: float
    closed: object  # control.StateSpace, command (rad) -> angle (rad)
    plant: object  # control.StateSpace, controller output -> angle (rad)
    controller: object  # control.TransferFunction
    loop: object  # control LTI, L = C G
    broken_at: str


def _controller_tf(kp: float, ti: float, td: float = 0.0, tf: float = 1.0):
    import control

    s = control.tf("s")
    c = kp + 0 * s
    if ti > 0:
        c = c + kp / (ti * s)
    if td > 0:
        c = c + kp * td * s / (tf * s + 1)
    return control.tf(c)


def _linearize_em(params, angle_rad: float, step_scale: float = 100.0):
    """Closed loop and plant (loop opened at the speed command) of the electromechanical mechanism, by name."""
    from ..systems.models.electromechanical import MechanismInputs, build_electromechanical, load_moment_signal
    from .linearize import LINEARIZATION_OFF, linearize

    ode = build_electromechanical(
        params,
        MechanismInputs(Signal.constant(angle_rad), load_moment_signal(params),
                        Signal.constant(params.piezo_preload.force_n)),
        initial_angle_rad=angle_rad, friction=False,
    )
    # Coulomb terms out of the Jacobian (module docstring): cradle friction, screw bearing/seal and preload drag
    system = ode.metadata["system"].with_params(LINEARIZATION_OFF)
    closed = linearize(system, ode.y0, inputs=["position.angle_cmd"], outputs=["plate.angle"], step_scale=step_scale)
    plant = linearize(system, ode.y0, inputs=["speed.speed_cmd"], outputs=["plate.angle"],
                      open=["position.speed_cmd -> speed.speed_cmd"], step_scale=step_scale)
    pos = system.block("position")
    ctrl = _controller_tf(pos.param("kp"), pos.param("ti"), pos.param("td"), pos.param("tf"))
    return closed, plant, ctrl


def linear_loop(params, mechanism: str, angle_rad: float) -> LinearLoop:
    """Linearise ``mechanism`` ('electromechanical' or 'valve') at rest at ``angle_rad`` (module docstring)."""
    _check_mechanism(mechanism)
    if mechanism == "electromechanical":
        closed, plant, ctrl = _linearize_em(params, angle_rad)
        where = "speed command (position-loop output, rad/s of motor)"
    else:
        from ..params import check_valve_baseline
        from ..systems.models.valve_controlled import valve_gains
        from .linearize import linearize_valve_controlled

        check_valve_baseline(params)
        closed, _ = linearize_valve_controlled(params, angle_rad)
        plant, _ = linearize_valve_controlled(params, angle_rad, open_loop=True)
        g = valve_gains(params)
        ctrl = _controller_tf(g.kp_per_rad, g.ti_s)
        where = "spool command (position-loop output, fraction of full opening)"
    import control

    loop = control.series(ctrl, plant)
    return LinearLoop(mechanism, angle_rad, closed, plant, ctrl, loop, where)


def _freqresp(sys, freqs_hz) -> np.ndarray:
    w = 2.0 * np.pi * np.asarray(freqs_hz, dtype=float)
    resp = sys.frequency_response(w)
    return np.asarray(resp.complex).reshape(-1)


def closed_loop_response(loop: LinearLoop, freqs_hz) -> dict:
    """Closed-loop gain (dB, relative to the DC gain), phase (deg, unwrapped from ~0) and the raw complex T."""
    t = _freqresp(loop.closed, freqs_hz)
    dc = abs(_freqresp(loop.closed, [DC_FREQUENCY_HZ])[0])
    phase = np.degrees(np.unwrap(np.angle(t)))
    return {
        "frequency_hz": np.asarray(freqs_hz, float),
        "gain_db": 20 * np.log10(np.abs(t) / dc),
        "phase_deg": phase,
        "complex": t,
        "dc_gain": dc,
    }


def loop_margins(loop) -> dict:
    """Gain margin (dB), phase margin (deg) and their frequencies (Hz) of the loop transfer function L."""
    import control

    lti = loop.loop if isinstance(loop, LinearLoop) else loop
    gm, pm, _sm, wpc, wgc, _wms = control.stability_margins(lti)

    def num(v, f=float):
        v = float(v)
        return f(v) if math.isfinite(v) and v > 0 else None

    return {
        "gain_margin_db": num(gm, lambda v: 20 * math.log10(v)),
        "phase_margin_deg": float(pm) if math.isfinite(pm) else None,
        "crossover_hz": num(wgc, lambda v: v / (2 * math.pi)),
        "phase_crossover_hz": num(wpc, lambda v: v / (2 * math.pi)),
    }


def cutoff_frequency(freqs_hz, gain_db, level_db: float = -3.0) -> float | None:
    """First frequency where ``gain_db`` falls below ``level_db`` (log-frequency interpolation); None if never."""
    f = np.asarray(freqs_hz, float)
    g = np.asarray(gain_db, float)
    below = np.flatnonzero(g < level_db)
    if below.size == 0:
        return None
    k = int(below[0])
    if k == 0:
        return float(f[0])
    lf0, lf1 = math.log(f[k - 1]), math.log(f[k])
    w = (level_db - g[k - 1]) / (g[k] - g[k - 1])
    return float(math.exp(lf0 + w * (lf1 - lf0)))


# ---------------------------------------------------------------------------------------------- (b) measured


@dataclass(frozen=True)
class SineSweep:
    mechanism: str
    offset_rad: float
    amplitude_rad: float
    frequency_hz: np.ndarray
    gain_db: np.ndarray  # 20 log10(gain): re the static gain 1 (both loops hold the command within 0.01 deg)
    phase_deg: np.ndarray  # unwrapped from the lowest frequency
    complex: np.ndarray  # raw T = gain * exp(j phase) (not normalised)
    points: tuple[SinePoint, ...] = field(default_factory=tuple)

    @property
    def cutoff_hz(self) -> float | None:
        return cutoff_frequency(self.frequency_hz, self.gain_db)


def sine_sweep(
    params,
    mechanism: str,
    offset_rad: float,
    amplitude_rad: float,
    freqs_hz: Sequence[float],
    options: SolverOptions | None = None,
    *,
    workers: int = 2,
    progress: bool = True,
) -> SineSweep:
    """(b) over a frequency grid, the points in parallel (``workers`` processes) with a tqdm bar."""
    _check_mechanism(mechanism)
    freqs = np.sort(np.asarray(freqs_hz, float))
    jobs = [(params, mechanism, offset_rad, amplitude_rad, float(f), options) for f in freqs]
    desc = f"sine {mechanism} {math.degrees(amplitude_rad):g} deg"
    points = run_parallel(_sine_worker, jobs, workers=workers, progress=progress, desc=desc, cost=sine_cost)
    return _sweep_from_points(mechanism, offset_rad, amplitude_rad, points)


def _sweep_from_points(mechanism, offset_rad, amplitude_rad, points) -> SineSweep:
    points = sorted(points, key=lambda q: q.frequency_hz)
    f = np.array([q.frequency_hz for q in points])
    g = np.array([q.gain for q in points])
    ph = np.degrees(np.unwrap(np.radians([q.phase_deg for q in points])))
    if ph.size and ph[0] > 90:
        ph -= 360.0
    t = g * np.exp(1j * np.radians(ph))
    return SineSweep(mechanism, offset_rad, amplitude_rad, f, 20 * np.log10(g), ph, t, tuple(points))


def margins_from_closed_loop(freqs_hz, t_complex) -> dict:
    """Equivalent-linear margins from a measured closed loop: L = T / (1 - T) (unity feedback, error-driven
    controller), crossover where |L| = 1 and phase crossover where arg L = -180 deg (log interpolation)."""
    f = np.asarray(freqs_hz, float)
    t = np.asarray(t_complex, complex)
    loop = t / (1.0 - t)
    mag = np.abs(loop)
    ph = np.degrees(np.unwrap(np.angle(loop)))
    if ph.size and ph[0] > 0:
        ph -= 360.0
    out = {"gain_margin_db": None, "phase_margin_deg": None, "crossover_hz": None, "phase_crossover_hz": None}
    lf = np.log(f)
    for k in range(1, f.size):
        if mag[k - 1] >= 1.0 > mag[k]:
            w = (0.0 - math.log(mag[k - 1])) / (math.log(mag[k]) - math.log(mag[k - 1]))
            out["crossover_hz"] = float(math.exp(lf[k - 1] + w * (lf[k] - lf[k - 1])))
            out["phase_margin_deg"] = float(180.0 + ph[k - 1] + w * (ph[k] - ph[k - 1]))
            break
    for k in range(1, f.size):
        if ph[k - 1] > -180.0 >= ph[k]:
            w = (-180.0 - ph[k - 1]) / (ph[k] - ph[k - 1])
            lm = math.log(mag[k - 1]) + w * (math.log(mag[k]) - math.log(mag[k - 1]))
            out["phase_crossover_hz"] = float(math.exp(lf[k - 1] + w * (lf[k] - lf[k - 1])))
            out["gain_margin_db"] = float(-20.0 * lm / math.log(10.0))
            break
    return out


# ------------------------------------------------------------------------------------------ rate limit (slew)


@lru_cache(maxsize=1)
def rate_limit_nu(level_db: float = -3.0) -> float:
    """nu = 2 pi f A / R at which an ideal rate limiter's describing-function gain is ``level_db``."""
    from scipy.optimize import brentq

    def gain(nu):
        n = 4000
        t = np.arange(6 * n + 1) / n  # 6 periods of a unit-frequency sine, amplitude 1, rate limit 2 pi / nu
        u = np.sin(2 * np.pi * t)
        dmax = 2 * np.pi / nu / n
        y = np.empty_like(u)
        y[0] = 0.0
        for k in range(1, u.size):
            y[k] = y[k - 1] + min(max(u[k] - y[k - 1], -dmax), dmax)
        m = t >= 3.0
        return fit_fundamental(t[m], y[m], 1.0)[0]

    target = 10 ** (level_db / 20)
    return float(brentq(lambda nu: gain(nu) - target, 1.0001, 5.0, xtol=1e-4))


def rate_limit_cutoff_hz(rate_rad_s: float, amplitude_rad: float) -> dict:
    """Slew-limit estimates of the large-signal cutoff: onset R/(2 pi A) and the ideal limiter's -3 dB point."""
    onset = rate_rad_s / (2 * math.pi * amplitude_rad)
    return {"rate_limit_rad_s": rate_rad_s, "onset_hz": onset, "cutoff_hz": rate_limit_nu() * onset}


def plate_rate_limit(params, mechanism: str, angle_rad: float) -> float:
    """The swash plate's rate limit (rad/s) at ``angle_rad``.

    Electromechanical: the motor speed clamp, w_max K1 dgamma/dx. Valve: the full-opening flow against the
    static load (centering spring + external moment) at that angle, the mean of the extending and retracting
    speeds, Q_0 sqrt(1 -+ p_L/(p_S - p_T)) / A * dgamma/dx.
    """
    from ..physics.swash_plate import SMALL_ANGLE, TANGENT, angle_derivatives, nut_from_angle

    sw = params.swash_plate
    kin = TANGENT if sw.kinematics == "tangent" else SMALL_ANGLE
    x = nut_from_angle(angle_rad, sw.lever_m, kin)
    g1, _ = angle_derivatives(x, sw.lever_m, kin)
    if mechanism == "electromechanical":
        return params.motor.max_speed_rad_s * params.ball_screw.lead_m / (2 * math.pi) * g1
    from ..physics.valve import centering_spring_force
    from ..systems.models.valve_controlled import piston_area, valve_gains

    cy, va = params.valve_cylinder, params.valve
    area = piston_area(params)
    f_load = centering_spring_force(x, cy.spring_stiffness_n_per_m, cy.spring_preload_n, cy.spring_smoothing_m)
    f_load -= g1 * params.load.moment_nm if params.load.kind == "constant" else 0.0
    pl = f_load / area / (va.supply_pressure_pa - va.tank_pressure_pa)
    q0 = valve_gains(params).no_load_flow_m3_s * params.valve_controller.max_command
    v = 0.5 * (math.sqrt(max(1 - pl, 0.0)) + math.sqrt(max(1 + pl, 0.0))) * q0 / area
    return v * g1
