"""Figures of a pump run (matplotlib, Agg): flow, pressure, swash moment and their spectra.

Each ``*_figure`` returns a matplotlib figure; :func:`pump_figures` all of them by stem (the pump experiment's
figure function in the registry; :func:`~swashplate.report.figures.render_figures` renders them in memory, so a
caller can compute everything before writing anything).
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..analysis.ripple import revolution_window  # noqa: E402

__all__ = ["flow_figure", "pressure_figure", "moment_figure", "spectra_figure", "pump_figures"]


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


def _window_figure(run, curves, title: str, ylabel: str, kinematic: bool = False):
    """Result columns over the revolution window: ``curves`` = ``(column, scale, line width, label)`` each."""
    t, mask = _window(run)
    fig, ax = plt.subplots(figsize=(8, 3.8))
    for column, scale, lw, label in curves:
        ax.plot((t - t[0]) * 1e3, run.result[column][mask] * scale, lw=lw, label=label)
    if kinematic:
        _kinematic_overlay(ax, run, t, mask)
    ax.set_title(title)
    ax.set_xlabel("time in window (ms)")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def flow_figure(run):
    s = run.summary
    port = "B" if s["delivering_line"] == "B" else "A"
    return _window_figure(
        run, ((f"port_{port.lower()}_flow_m3_s", 6e4, 1.0, f"delivered flow (port {port})"),),
        f"flow: mean {abs(s['mean_flow_l_min']):.1f} L/min, ripple {s['flow_ripple_pct'] or 0:.1f} % p-p, "
        f"{s['swash_angle_deg']:g} deg, {s['shaft_speed_rpm']:g} rpm", "flow (L/min)", kinematic=True)


def pressure_figure(run):
    from ..systems.models.pump import line_signals

    s = run.summary
    line_a, line_b = line_signals(run.model)
    return _window_figure(
        run, (("chamber_pressure_1_pa", 1e-6, 0.8, "chamber 1"), (line_a, 1e-6, 1.2, "line A"),
              (line_b, 1e-6, 1.2, "line B")),
        f"pressure: delivery {s['mean_delivery_pressure_mpa']:.2f} MPa, ripple {s['pressure_ripple_mpa']:.3f} MPa p-p",
        "pressure (MPa, absolute)")


def moment_figure(run):
    s = run.summary
    return _window_figure(
        run, (("swash_moment_nm", 1.0, 1.2, "total"), ("swash_moment_pressure_nm", 1.0, 0.8, "pressure part"),
              ("swash_moment_inertia_nm", 1.0, 0.8, "piston inertia part")),
        f"swash moment (+ increases the angle): mean {s['mean_swash_moment_nm']:.0f} N*m, "
        f"ripple {s['swash_moment_ripple_nm']:.0f} N*m p-p", "moment (N*m)")


def spectra_figure(run, f_max_hz: float | None = None):
    n_hz = run.summary["shaft_speed_rpm"] / 60
    f_max_hz = f_max_hz or 8 * run.model.z * n_hz
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for ax, (name, scale, unit) in zip(
        axes,
        (("delivery_flow", 6e4, "L/min"), ("delivery_pressure", 1e-6, "MPa"), ("swash_moment", 1.0, "N*m")),
        strict=True,
    ):
        f, a = run.spectra[name]
        sel = f <= f_max_hz
        ax.stem(f[sel], a[sel] * scale, markerfmt=" ", basefmt=" ")
        ax.set_ylabel(f"{name} ({unit})", fontsize=8)
        for k in range(1, int(f_max_hz / (run.model.z * n_hz)) + 1):
            ax.axvline(k * run.model.z * n_hz, color="0.8", lw=0.6, zorder=0)
        ax.grid(alpha=0.3)
    axes[0].set_title(f"amplitude spectra (grey: multiples of z*n = {run.model.z * n_hz:g} Hz)")
    axes[-1].set_xlabel("frequency (Hz)")
    return fig


def pump_figures(run) -> dict:
    """Every pump figure, by stem: flow, pressure, moment, spectra."""
    return {"flow": flow_figure(run), "pressure": pressure_figure(run), "moment": moment_figure(run),
            "spectra": spectra_figure(run)}

