"""Generate the valve-plate area table of the Hopsan in-line 9-piston reference case.

    python scripts/hopsan_valve_plate.py [OUT.csv]   # default examples/hopsan_inline/valve_plate.csv

The area law is HydraulicValvePlate.hpp as specified in ``../shared/data/hopsan-inline/README.md`` §3.3: arc
length ``x = u (π/180) R_f`` along the port, V-groove area ``k(y) = y² tan²θ_1 tan(θ_2/2)``, lens of two circles
of radius ``r``: ``lens(d) = 2r² acos(d/2r) - (d/2) sqrt(4r² - d²)``, and the first matching of the ten
intervals (its two ~1 % jumps are kept as steep 0.05° segments: the table is sampled every 0.05°). Port coordinates ``u_A = (ψ + 42.0033°) mod 360`` (suction, Hopsan port A) and
``u_B = (ψ - 137.9967°) mod 360`` (delivery, Hopsan port B), with ψ Hopsan's piston phase.

swashplate's chamber angle φ has ``x = R tanγ cos φ`` (volume largest at φ = 0); Hopsan's volume is
``V_0 + A_p s sin(ψ + 4.8 rad)``, so ``φ = ψ + 4.8 rad - 90°``. The table is written over φ in [0, 360):
``area_delivery_m2`` is Hopsan's port B (swashplate's port A at a positive angle), ``area_suction_m2`` port A.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

R_F = 0.029  # m, port pitch radius
G1 = math.radians(20.3) * R_F  # notch 1
G2 = math.radians(19.8) * R_F  # notch 2
RR = math.radians(7.8533) * R_F  # rounded-end radius (Delta_alpha)
RP = math.radians(30.3) * R_F  # cylinder-port length (alpha_f)
PHI = math.radians(127.7) * R_F  # kidney length (phi_P)
K_NOTCH = math.tan(math.radians(6.0)) ** 2 * math.tan(math.radians(45.0))
MIN_ANGLE_DEG = 90.0 - 127.7 / 2 - 20.3 - 7.8533  # -2.0033 deg
#: u_A = ψ + U_OFFSET_DEG: piston 0 sits at valve-plate index j = 8 (groove start 40°·j = 320° ≡ -40°), README §3.3
U_OFFSET_DEG = 40.0 - MIN_ANGLE_DEG  # 42.0033 deg
OFFSET_RAD = 4.8  # swivel_offset


def notch(y: float) -> float:
    return K_NOTCH * y * y


def lens(d: float) -> float:
    d = min(max(d, 0.0), 2 * RR)
    return 2 * RR * RR * math.acos(d / (2 * RR)) - 0.5 * d * math.sqrt(max(4 * RR * RR - d * d, 0.0))


def area(u_deg: float) -> float:
    """Opening area (m²) at port coordinate ``u`` (deg), README §3.3, first matching interval."""
    x = math.radians(u_deg % 360.0) * R_F
    if 0 <= x <= G1:
        return notch(x)
    if G1 <= x <= G1 + 2 * RR:
        return notch(G1) + lens(2 * RR - (x - G1))
    if G1 + 2 * RR <= x <= RP:
        return notch(G1) + math.pi * RR * RR + 2 * RR * (x - G1 - 2 * RR)
    if RP <= x <= RP + G1:
        return notch(G1 + RP - x) + math.pi * RR * RR + 2 * RR * (x - G1 - 2 * RR)
    if RP + G1 <= x <= G1 + PHI:
        return math.pi * RR * RR + 2 * RR * (RP - 2 * RR)
    if G1 + PHI <= x <= G1 + PHI + G2:
        return math.pi * RR * RR + 2 * RR * (RP - 2 * RR + PHI + G1 - x) + notch(x - G1 - PHI)
    if G1 + PHI + G2 <= x <= G1 + PHI + RP - 2 * RR:
        return notch(G2) + math.pi * RR * RR + 2 * RR * (RP - 2 * RR + PHI + G1 - x)
    if G1 + PHI + RP - 2 * RR <= x <= G1 + PHI + RP:
        return lens(x - G1 - PHI - RP + 2 * RR) + notch(G2)
    if G1 + PHI + RP <= x <= G1 + PHI + RP + G2:
        return notch(G1 + PHI + RP + G2 - x)
    return 0.0


def table(step_deg: float = 0.05) -> np.ndarray:
    """Rows ``(phi_deg, area_suction_m2, area_delivery_m2)`` over φ in [0, 360)."""
    phi = np.arange(0.0, 360.0, step_deg)
    shift = math.degrees(OFFSET_RAD) - 90.0  # φ = ψ + shift
    rows = []
    for f in phi:
        psi = f - shift
        rows.append((f, area(psi + U_OFFSET_DEG), area(psi + U_OFFSET_DEG - 180.0)))
    return np.array(rows)


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv else Path(__file__).resolve().parents[1] / "examples" / "hopsan_inline" / "valve_plate.csv"
    t = table()
    with open(out, "w", encoding="utf-8") as f:
        f.write("angle_deg,area_suction_m2,area_delivery_m2\n")
        for r in t:
            f.write(f"{r[0]:.4f},{r[1]:.9e},{r[2]:.9e}\n")
    print(f"wrote {out}: {len(t)} rows, max area {t[:, 1].max():.6e} m^2")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
