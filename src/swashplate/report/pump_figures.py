"""Figures of a pump run (matplotlib, Agg): flow, pressure, swash moment and their spectra.

Each ``*_figure`` returns a matplotlib figure; :func:`render_pump_figures` renders them all to PNG bytes in memory
so a caller can compute everything before writing anything.
"""

from __future__ import annotations

import io as _io
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..analysis.ripple import revolution_window  # noqa: E402

__all__ = ["flow_figure", "pressure_figure", "moment_figure", "spectra_figure", "render_pump_figures"]


def _window(run, n_revs: int = 2):
    res = run.result
    mask = revolution_window(res["shaft_angle_rad"], run.summary.get("settle_revs", 2), max_revs=n_revs)
    return res.time_s[mask], mask


def _kinematic_overlay(ax, run, t, mask):
    from ..physics.pump import kinematic_flow

    gamma = math.radians(run.summary["swash_angle_deg"])
    omega = run.summary["shaft_speed_rpm"] * math.pi / 30
    m = run.model
    q = kinematic_flow(run.result["shaft_angle_rad"][mask], m.z, m.piston_area_m2, m.pitch_radius_m, gamma, omega)
    ax.plot((t - t[0]) * 1e3, np.abs(q) * 6e4, "k--", lw=0.8, label="kinematic (ideal porting, rigid oil)")


def flow_figure(run):
    t, mask = _window(run)
    res = run.result
    fig, ax = plt.subplots(figsize=(8, 3.8))
    line_b = run.summary["delivering_line"] == "B"
    q = res["port_b_flow_m3_s"] if line_b else res["port_a_flow_m3_s"]
    ax.plot((t - t[0]) * 1e3, q[mask] * 6e4, lw=1.0, label=f"delivered flow (port {'B' if line_b else 'A'})")
    _kinematic_overlay(ax, run, t, mask)
    s = run.summary
    ax.set_title(
        f"flow: mean {abs(s['mean_flow_l_min']):.1f} L/min, ripple {s['flow_ripple_pct'] or 0:.1f} % p-p, "
        f"{s['swash_angle_deg']:g} deg, {s['shaft_speed_rpm']:g} rpm"
    )
    ax.set_xlabel("time in window (ms)")
    ax.set_ylabel("flow (L/min)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def pressure_figure(run):
    t, mask = _window(run)
    res = run.result
    fig, ax = plt.subplots(figsize=(8, 3.8))
    ax.plot((t - t[0]) * 1e3, res["chamber_pressure_1_pa"][mask] / 1e6, lw=0.8, label="chamber 1")
    ax.plot((t - t[0]) * 1e3, res["delivery_pressure_pa"][mask] / 1e6, lw=1.2, label="line A")
    ax.plot((t - t[0]) * 1e3, res["line_b_pressure_pa"][mask] / 1e6, lw=1.2, label="line B")
    s = run.summary
    ax.set_title(f"pressure: delivery {s['mean_delivery_pressure_mpa']:.2f} MPa, ripple {s['pressure_ripple_mpa']:.3f} MPa p-p")
    ax.set_xlabel("time in window (ms)")
    ax.set_ylabel("pressure (MPa, absolute)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def moment_figure(run):
    t, mask = _window(run)
    res = run.result
    fig, ax = plt.subplots(figsize=(8, 3.8))
    tt = (t - t[0]) * 1e3
    ax.plot(tt, res["swash_moment_nm"][mask], lw=1.2, label="total")
    ax.plot(tt, res["swash_moment_pressure_nm"][mask], lw=0.8, label="pressure part")
    ax.plot(tt, res["swash_moment_inertia_nm"][mask], lw=0.8, label="piston inertia part")
    s = run.summary
    ax.set_title(
        f"swash moment (+ increases the angle): mean {s['mean_swash_moment_nm']:.0f} N*m, "
        f"ripple {s['swash_moment_ripple_nm']:.0f} N*m p-p"
    )
    ax.set_xlabel("time in window (ms)")
    ax.set_ylabel("moment (N*m)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def spectra_figure(run, f_max_hz: float | None = None):
    n_hz = run.summary["shaft_speed_rpm"] / 60
    f_max_hz = f_max_hz or 8 * run.model.z * n_hz
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for ax, (name, scale, unit) in zip(
        axes,
        (("delivery_flow_m3_s", 6e4, "L/min"), ("delivery_pressure_pa", 1e-6, "MPa"), ("swash_moment_nm", 1.0, "N*m")),
        strict=True,
    ):
        f, a = run.spectra[name]
        sel = f <= f_max_hz
        ax.stem(f[sel], a[sel] * scale, markerfmt=" ", basefmt=" ")
        ax.set_ylabel(f"{name.split('_m3')[0].split('_pa')[0].split('_nm')[0]} ({unit})", fontsize=8)
        for k in range(1, int(f_max_hz / (run.model.z * n_hz)) + 1):
            ax.axvline(k * run.model.z * n_hz, color="0.8", lw=0.6, zorder=0)
        ax.grid(alpha=0.3)
    axes[0].set_title(f"amplitude spectra (grey: multiples of z*n = {run.model.z * n_hz:g} Hz)")
    axes[-1].set_xlabel("frequency (Hz)")
    return fig


def render_pump_figures(run) -> dict[str, bytes]:
    """PNG bytes of every pump figure, by file name."""
    out = {}
    for name, fn in (("flow", flow_figure), ("pressure", pressure_figure), ("moment", moment_figure), ("spectra", spectra_figure)):
        fig = fn(run)
        buf = _io.BytesIO()
        fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
        plt.close(fig)
        out[f"{name}.png"] = buf.getvalue()
    return out
