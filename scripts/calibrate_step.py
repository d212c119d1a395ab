"""Rerunnable choice of the position-loop bandwidth and speed-loop integral time (paper.toml [controller]).

The paper gives no controller. We choose the cascade's two free outer-loop values on a grid, within plausible
servo-drive ranges (position 8-30 Hz, at least ~3x below the 80 Hz speed loop; speed-loop integral time
5-50 ms), so that the 0 -> 18 deg step settles (2 %) in about the paper's 0.06 s without overshoot, with the
motor's current and speed within its limits. Prints the grid and the choice; change nothing by itself.

    .venv/bin/python scripts/calibrate_step.py [--config FILE] [--target-settling-s 0.06]
"""

from __future__ import annotations

import argparse
import itertools

from swashplate.experiments.step import run_step
from swashplate.params import load_parameters
from swashplate.solve import SolverOptions


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=None)
    ap.add_argument("--target-settling-s", type=float, default=0.06)
    a = ap.parse_args()
    base = load_parameters(a.config)
    rows = []
    for bw, ti in itertools.product([8.0, 10.0, 12.0, 15.0, 20.0, 25.0, 30.0], [0.005, 0.01, 0.02, 0.03, 0.05]):
        p = base.replaced(**{"controller.position_bandwidth_hz": bw, "controller.speed_integral_time_s": ti})
        m = run_step(p, target_deg=18.0, duration_s=0.25, options=SolverOptions(progress=False)).metrics
        speed_ok = m["peak_speed_rad_s"] <= 1.02 * p.motor.max_speed_rad_s
        rows.append((bw, ti, m, speed_ok))
        print(f"position {bw:5.1f} Hz  speed Ti {ti * 1e3:5.1f} ms: rise {m['rise_time_s'] * 1e3:6.1f} ms, "
              f"settling {m['settling_time_s'] * 1e3:6.1f} ms, overshoot {m['overshoot_pct']:5.2f} %, peak speed "
              f"{m['peak_speed_rad_s']:6.1f} rad/s{'' if speed_ok else '  (speed > 1.02 x limit)'}")
    ok = [r for r in rows if r[3] and r[2]["overshoot_pct"] < 0.5]
    best = min(ok, key=lambda r: (abs(r[2]["settling_time_s"] - a.target_settling_s), r[0]))
    print(f"\nchoice: position_bandwidth_hz = {best[0]}, speed_integral_time_s = {best[1]} "
          f"(settling {best[2]['settling_time_s'] * 1e3:.1f} ms, target {a.target_settling_s * 1e3:.0f} ms)")


if __name__ == "__main__":
    main()
