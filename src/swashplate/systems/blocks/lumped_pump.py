"""The pump's lumped moment on the plate (mean + shaft-order harmonics, sign over centre): the cheap pump.

    M = tanh(gamma / w) (M_mean + sum_k a_k cos(k omega t) + b_k sin(k omega t)) s cos^2(gamma_ref) / cos^2(gamma)

with ``w`` = :data:`SIGN_WIDTH_RAD` and ``s = dp / dp_ref`` (``systems/models/pump.py::LumpedMoment`` fits it to a
per-chamber run). Parameter tail: the orders, then the cosine and sine amplitudes (``n`` each).
"""

from __future__ import annotations

import math

import numpy as np

from ...compile import kernel
from ..block import Block, Layout, Param, Var

__all__ = ["LUMPED_PUMP", "lumped_pump", "SIGN_WIDTH_RAD"]

#: Width of the tanh that turns the moment's sign over centre (rad): 0.57 deg.
SIGN_WIDTH_RAD = 0.01

LAYOUT = Layout(
    "lumped_pump",
    inputs=(Var("angle", "rad"),),
    outputs=(Var("moment", "N*m"),),
    params=(Param("mean", "N*m"), Param("omega", "rad/s"), Param("scale", "1"), Param("n", "1")),
)
X, U, Y, P = LAYOUT.indices()
_N0 = len(LAYOUT.params)


@kernel
def lumped_out(t, x, u, p, y):
    n = int(p[P.n])
    m = p[P.mean]
    wt = p[P.omega] * t
    for k in range(n):
        order = p[_N0 + k]
        m += p[_N0 + n + k] * math.cos(order * wt) + p[_N0 + 2 * n + k] * math.sin(order * wt)
    gamma = u[U.angle]
    cg = math.cos(gamma)
    y[Y.moment] = math.tanh(gamma / SIGN_WIDTH_RAD) * m * p[P.scale] / (cg * cg)


LUMPED_PUMP = LAYOUT.spec(lumped_out, doc=__doc__)


def lumped_pump(lumped, omega_rad_s: float, pressure_scale: float = 1.0, name: str = "lumped") -> Block:
    """Block from a ``LumpedMoment`` fit at shaft speed ``omega_rad_s``."""
    cg = math.cos(lumped.reference_angle_rad) ** 2
    orders = np.asarray(lumped.orders, dtype=float)
    head = LAYOUT.pack(mean=lumped.mean_nm, omega=omega_rad_s, scale=pressure_scale * cg, n=orders.size)
    return Block(name, LUMPED_PUMP, np.concatenate([head, orders, np.asarray(lumped.cos_nm, float),
                                                    np.asarray(lumped.sin_nm, float)]))
