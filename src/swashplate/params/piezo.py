"""Parameter sections of the piezo actuator model, its identification and its control (model-spec §2).

Tables in ``paper.toml``: ``[piezo]`` (Eq 17 with Table 2's values, the stack's voltage range and capacitance),
``[piezo_experiment]`` (the paper's identification test as recorded by the charge amplifier), ``[pso]`` (the
optimiser, Eqs 18–21, and the search box) and ``[piezo_control]`` (the composite controller of Fig. 6).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ConfigError
from ._schema import spec

__all__ = [
    "PiezoParams",
    "PiezoExperimentParams",
    "PsoParams",
    "PiezoControlParams",
    "SECTIONS",
    "cross_check",
    "bouc_wen_theta",
]

_MEASURES = ("nrmse_range", "nrmse_std", "rmse", "nmae_range")


@dataclass(frozen=True)
class PiezoParams:
    """Asymmetric Bouc–Wen model y = k1u³ + k2u² + d_p u − h, ḣ = αu̇ − β|u̇|h − λu̇|h| (Eq 17)."""

    k1_n_per_v3: float = spec("N/V^3", "cubic coefficient k1 (Eq 17)")
    k2_n_per_v2: float = spec("N/V^2", "quadratic coefficient k2 (Eq 17)")
    dp_n_per_v: float = spec("N/V", "piezoelectric factor d_p (Eq 17)")
    alpha_n_per_v: float = spec("N/V", "hysteresis amplitude alpha (Eq 17)", lo=0)
    beta_per_v: float = spec("1/V", "hysteresis shape beta (Eq 17)")
    lambda_per_v: float = spec("1/V", "hysteresis shape lambda (Eq 17)")
    min_voltage_v: float = spec("V", "lowest allowed stack voltage", lo=-1000, hi=0)
    max_voltage_v: float = spec("V", "highest allowed stack voltage", lo=0, lo_open=True, hi=1000)
    capacitance_f: float = spec("F", "stack capacitance (amplifier current = C du/dt)", lo=0, lo_open=True)


@dataclass(frozen=True)
class PiezoExperimentParams:
    """The paper's identification test (§4.3): a sine voltage, the force read through a charge amplifier."""

    frequency_hz: float = spec("Hz", "drive sine frequency", lo=0, lo_open=True, hi=1000)
    amplitude_v: float = spec("V", "drive sine amplitude", lo=0, lo_open=True)
    offset_v: float = spec("V", "drive sine offset")
    periods: int = spec("-", "number of recorded periods", lo=1, hi=1000)
    sample_rate_hz: float = spec("Hz", "DAQ sampling rate of force and voltage", lo=1, hi=1e7)
    noise_n: float = spec("N", "RMS white noise of the charge amplifier + force sensor", lo=0)


@dataclass(frozen=True)
class PsoParams:
    """Particle swarm optimiser (Eqs 18–21): budget, schedules, the search box and the fitness measure."""

    n_particles: int = spec("-", "swarm size", lo=2, hi=100000)
    n_iterations: int = spec("-", "iterations N", lo=1, hi=1000000)
    w_max: float = spec("-", "improved PSO: initial inertia weight (Eq 20)", lo=0, hi=2)
    w_min: float = spec("-", "improved PSO: final inertia weight (Eq 20)", lo=0, hi=2)
    tanh_a: float = spec("-", "improved PSO: adjustment factor a of tanh(a i/N) (Eq 20)", lo=0, lo_open=True, hi=100)
    c1_max: float = spec("-", "improved PSO: initial cognitive factor (Eq 21)", lo=0, hi=5)
    c1_min: float = spec("-", "improved PSO: final cognitive factor (Eq 21)", lo=0, hi=5)
    c2_min: float = spec("-", "improved PSO: initial social factor (Eq 21)", lo=0, hi=5)
    c2_max: float = spec("-", "improved PSO: final social factor (Eq 21)", lo=0, hi=5)
    standard_w: float = spec("-", "standard PSO: constant inertia weight", lo=0, hi=2)
    standard_c1: float = spec("-", "standard PSO: constant cognitive factor", lo=0, hi=5)
    standard_c2: float = spec("-", "standard PSO: constant social factor", lo=0, hi=5)
    velocity_fraction: float = spec("-", "velocity limit as a fraction of each parameter's range", lo=0, lo_open=True, hi=1)
    lower_bounds: tuple[float, ...] = spec("-", "search box lower corner (k1, k2, dp, alpha, beta, lambda)")
    upper_bounds: tuple[float, ...] = spec("-", "search box upper corner (k1, k2, dp, alpha, beta, lambda)")
    measure: str = spec("-", "fitness error measure", choices=_MEASURES)
    threshold_factor: float = spec("-", "pso-compare: threshold = this x reference-fit fitness", lo=1)


@dataclass(frozen=True)
class PiezoControlParams:
    """Composite force control (Fig. 6): inverse-model feedforward + PID, and the comparison scenario."""

    sample_rate_hz: float = spec("Hz", "controller sampling rate", lo=1, hi=1e7)
    kp_v_per_n: float = spec("V/N", "PID proportional gain", lo=0)
    ki_v_per_n_s: float = spec("V/(N*s)", "PID integral gain", lo=0)
    kd_v_s_per_n: float = spec("V*s/N", "PID derivative gain", lo=0)
    derivative_filter_s: float = spec("s", "first-order filter time constant of the D term", lo=0)
    sine_mean_n: float = spec("N", "sine force reference: mean")
    sine_amplitude_n: float = spec("N", "sine force reference: amplitude", lo=0)
    sine_frequency_hz: float = spec("Hz", "sine force reference: frequency", lo=0, lo_open=True)
    step_from_n: float = spec("N", "step force reference: initial level")
    step_to_n: float = spec("N", "step force reference: final level")
    duration_s: float = spec("s", "length of each comparison run", lo=0, lo_open=True)
    mismatch: tuple[float, ...] = spec("-", "plant/model ratio per parameter (k1, k2, dp, alpha, beta, lambda)")
    sensor_noise_n: float = spec("N", "RMS noise on the measured force fed back", lo=0)


SECTIONS: dict[str, type] = {
    "piezo": PiezoParams,
    "piezo_experiment": PiezoExperimentParams,
    "pso": PsoParams,
    "piezo_control": PiezoControlParams,
}


def bouc_wen_theta(p) -> tuple[float, ...]:
    """(k1, k2, dp, alpha, beta, lambda) from a :class:`PiezoParams` (the order of ``physics.piezo``)."""
    return (p.k1_n_per_v3, p.k2_n_per_v2, p.dp_n_per_v, p.alpha_n_per_v, p.beta_per_v, p.lambda_per_v)


def cross_check(params) -> None:
    """Checks across fields of the piezo sections."""
    pz, ps, pc = params.piezo, params.pso, params.piezo_control
    if pz.min_voltage_v >= pz.max_voltage_v:
        raise ConfigError(f"piezo.min_voltage_v = {pz.min_voltage_v}: must be below max_voltage_v = {pz.max_voltage_v}")
    for name in ("lower_bounds", "upper_bounds"):
        if len(getattr(ps, name)) != 6:
            raise ConfigError(f"pso.{name} has {len(getattr(ps, name))} values: give 6 (k1, k2, dp, alpha, beta, lambda)")
    names = ("k1", "k2", "dp", "alpha", "beta", "lambda")
    for i, (lo, hi) in enumerate(zip(ps.lower_bounds, ps.upper_bounds, strict=True)):
        if not lo < hi:
            raise ConfigError(f"pso.lower_bounds[{i}] = {lo} ({names[i]}): must be below upper_bounds[{i}] = {hi}")
    if ps.lower_bounds[3] < 0:
        raise ConfigError(f"pso.lower_bounds[3] = {ps.lower_bounds[3]} (alpha): must be >= 0 (the operator assumes alpha >= 0)")
    if ps.w_min > ps.w_max:
        raise ConfigError(f"pso.w_min = {ps.w_min}: must not exceed w_max = {ps.w_max}")
    if len(pc.mismatch) != 6:
        raise ConfigError(f"piezo_control.mismatch has {len(pc.mismatch)} values: give 6 ratios (k1, k2, dp, alpha, beta, lambda)")
    ex = params.piezo_experiment
    if ex.sample_rate_hz < 20 * ex.frequency_hz:
        raise ConfigError(
            f"piezo_experiment.sample_rate_hz = {ex.sample_rate_hz}: use at least 20 samples per period "
            f"({20 * ex.frequency_hz:g} Hz)"
        )
