"""The pump's lumped moment: mean + shaft-order harmonics fitted to a per-chamber run, for long control studies.

The fit (:func:`lumped_moment_from_result`) becomes the cheap pump of a mechanism model through
:func:`swashplate.systems.blocks.lumped_pump.lumped_pump`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import ConfigError
from ..blocks.lumped_pump import SIGN_WIDTH_RAD

__all__ = ["LumpedMoment", "lumped_moment_from_result"]


@dataclass(frozen=True)
class LumpedMoment:
    """Mean swash moment + ripple harmonics in shaft angle, for long control studies (no chamber states).

    ``M(φ, γ, Δp) = tanh(γ/w) (Δp/Δp_ref)(M̄ + Σ_k a_k cos(k φ) + b_k sin(k φ)) cos²γ_ref / cos²γ`` with
    ``w`` = :data:`~swashplate.systems.blocks.lumped_pump.SIGN_WIDTH_RAD` (the sign flip over centre).
    Calibrated from one per-chamber run by :func:`lumped_moment_from_result`.
    The pressure moment scales with Δp and depends only weakly on γ (through ``1/cos²γ`` and the
    precompression angle), so the calibrated mean is adequate while the control bandwidth stays well below the
    ripple fundamental (``z n`` = 225 Hz at 1500 rpm) and the mechanism's resonances are far from ``z n`` and
    ``2 z n``; for the overshoot of a reversal through zero (the moment changes sign with γ over a few
    revolutions), or when a drive mode is near a ripple harmonic, use the per-chamber model.
    """

    mean_nm: float
    orders: tuple[int, ...]
    cos_nm: tuple[float, ...]
    sin_nm: tuple[float, ...]
    reference_pressure_pa: float
    reference_angle_rad: float

    def moment(self, shaft_angle_rad, swash_angle_rad, pressure_difference_pa, ripple: bool = True):
        phi = np.asarray(shaft_angle_rad, dtype=float)
        g = np.asarray(swash_angle_rad, dtype=float)
        m = np.full(np.broadcast(phi, g).shape, self.mean_nm)
        if ripple:
            for k, a, b in zip(self.orders, self.cos_nm, self.sin_nm, strict=True):
                m = m + a * np.cos(k * phi) + b * np.sin(k * phi)
        cg_ref = math.cos(self.reference_angle_rad) ** 2
        # the moment of the delivering pistons changes sign with the swash angle (high pressure on the other port)
        sgn = np.tanh(g / SIGN_WIDTH_RAD)
        return sgn * m * (np.asarray(pressure_difference_pa) / self.reference_pressure_pa) * cg_ref / np.cos(g) ** 2


def lumped_moment_from_result(result, z: int, delivery_pressure_pa: float, charge_pressure_pa: float,
                              settle_revs: int = 3, n_harmonics: int = 4) -> LumpedMoment:
    """Fit mean + harmonics at multiples of ``z`` of the shaft frequency to a per-chamber run's swash moment
    (whole revolutions after ``settle_revs``; constant speed and angle)."""
    phi = np.asarray(result["shaft_angle_rad"])
    m = np.asarray(result["swash_moment_nm"])
    gamma = float(np.median(result["swash_angle_rad"]))
    revs = (phi - phi[0]) / (2 * math.pi)
    nrev = int(math.floor(revs[-1] + 1e-9))
    if nrev - settle_revs < 1:
        raise ConfigError(f"lumped moment fit: need more than {settle_revs} whole revolutions, got {nrev}")
    sel = (revs >= settle_revs) & (revs < nrev)
    ph, mm = phi[sel], m[sel]
    orders = tuple(z * (k + 1) for k in range(n_harmonics))
    cols = [np.ones_like(ph)]
    for k in orders:
        cols += [np.cos(k * ph), np.sin(k * ph)]
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), mm, rcond=None)
    sgn = 1.0 if gamma >= 0 else -1.0
    return LumpedMoment(
        mean_nm=float(coef[0]) * sgn,
        orders=orders,
        cos_nm=tuple(float(c) * sgn for c in coef[1::2]),
        sin_nm=tuple(float(c) * sgn for c in coef[2::2]),
        reference_pressure_pa=delivery_pressure_pa - charge_pressure_pa,
        reference_angle_rad=abs(gamma),
    )
