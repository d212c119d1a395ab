"""Figures of the mechanism's experiments (matplotlib, Agg), saved atomically as PNG (and SVG on request)."""

from __future__ import annotations

import io as _io
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ..io import atomic_write  # noqa: E402

__all__ = ["save_figure", "render_figure", "render_figures", "ms", "angle_panel", "panel", "step_panels", "step_figure",
           "friction_figure", "switching_figure"]


def render_figure(fig, fmt: str = "png", dpi: int = 120) -> bytes:
    """The figure's bytes in ``fmt`` (rendered in memory, so nothing is written if rendering fails)."""
    buf = _io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi, bbox_inches="tight")
    return buf.getvalue()


def render_figures(figures: dict, formats: tuple[str, ...] = ("png", "svg"), dpi: int = 120) -> dict[str, dict]:
    """``{stem: figure}`` rendered: ``{stem: {fmt: bytes}}``; each figure closed after rendering."""
    out = {}
    for stem, fig in figures.items():
        out[stem] = {fmt: render_figure(fig, fmt, dpi) for fmt in formats}
        plt.close(fig)
    return out


def save_figure(fig, path: str | os.PathLike, formats: tuple[str, ...] = ("png",)) -> list[Path]:
    """Write ``fig`` as ``path`` with each suffix in ``formats``, atomically; close the figure."""
    path = Path(path)
    blobs = {fmt: render_figure(fig, fmt) for fmt in formats}
    plt.close(fig)
    written = []
    for fmt, data in blobs.items():
        target = path.with_suffix("." + fmt)
        with atomic_write(target, "wb") as fh:
            fh.write(data)
        written.append(target)
    return written


def ms(seconds) -> str:
    """A duration for a label: '42 ms', or 'not reached' for NaN (the trace never got there)."""
    return "not reached" if seconds != seconds else f"{seconds * 1e3:.0f} ms"


def angle_panel(a, run, color: str | None = None) -> None:
    """Swash angle vs command with the step metrics in the title (shared by every step figure)."""
    r = run.result
    t_ms = r.time_s * 1e3
    m = run.metrics
    a.plot(t_ms, r["command_deg"], "k--", lw=1, label="command")
    a.plot(t_ms, r["swash_angle_deg"], lw=1.6, color=color, label="swash angle")
    a.set_ylabel("angle (deg)")
    a.set_title(
        f"rise {ms(m['rise_time_s'])}, settling {ms(m['settling_time_s'])}, overshoot {m['overshoot_pct']:.2f} %",
        fontsize=9,
    )
    a.legend(loc="lower right")


def panel(a, t, curves, ylabel: str, xlabel: str | None = None) -> None:
    """``curves``: ``(values, label)`` or ``(values, label, style)`` plotted against ``t`` on ``a``, with the
    y label (and x label), a legend and a grid."""
    for values, label, *style in curves:
        a.plot(t, values, *style, label=label)
    a.set_ylabel(ylabel)
    if xlabel:
        a.set_xlabel(xlabel)
    a.legend(loc="upper right", fontsize=8)
    a.grid(alpha=0.3)


def step_panels(run, panels, color: str | None = None):
    """A step response's 2x2 figure: the angle panel, then three :func:`panel` s, ``(ylabel, curves)`` each
    (curves as in :func:`panel`, values over the run's time in ms). Returns ``(fig, axes)``."""
    t_ms = run.result.time_s * 1e3
    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    angle_panel(ax[0, 0], run, color=color)
    ax[0, 0].grid(alpha=0.3)
    for a, (ylabel, curves), bottom in zip((ax[0, 1], ax[1, 0], ax[1, 1]), panels, (False, True, True), strict=True):
        panel(a, t_ms, curves, ylabel, "time (ms)" if bottom else None)
    return fig, ax


def step_figure(run, title: str | None = None):
    """Swash angle vs command, motor speed and current, drive/friction force and chain stiffness."""
    r = run.result
    fig, ax = step_panels(run, (
        ("rad/s", ((r["motor_speed_rad_s"], "motor speed (rad/s)"),
                   (r["speed_command_rad_s"], "speed command (rad/s)", ":"))),
        ("A, V/20", ((r["motor_current_a"], "current (A)"), (r["motor_voltage_v"] / 20.0, "voltage / 20 (V)"))),
        ("N", ((r["drive_force_n"], "drive force F_d (N)"), (r["friction_force_n"], "LuGre friction (N)"))),
    ))
    a2 = ax[1, 1].twinx()
    a2.plot(r.time_s * 1e3, r["stiffness_n_per_m"] / 1e6, "g:", label="K_T (N/um)")
    a2.set_ylabel("chain stiffness K_T (N/um)", color="g")
    fig.suptitle(title or f"step {run.from_deg:g} -> {run.target_deg:g} deg ({'with' if run.friction else 'without'} friction)")
    fig.tight_layout()
    return fig


def friction_figure(runs: dict):
    """Paper Fig. 11: the step with and without LuGre friction, and the difference."""
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for key, run in runs.items():
        r = run.result
        lab = key.replace("_", " ")
        ax[0].plot(r.time_s * 1e3, r["swash_angle_deg"], label=f"{lab} (overshoot {run.metrics['overshoot_pct']:.2f} %)")
        ax[1].plot(r.time_s * 1e3, r["drive_force_n"], lw=0.8, label=lab)
    ax[0].plot(r.time_s * 1e3, r["command_deg"], "k--", lw=1, label="command")
    ax[0].set_xlabel("time (ms)")
    ax[0].set_ylabel("swash angle (deg)")
    ax[1].set_xlabel("time (ms)")
    ax[1].set_ylabel("drive force F_d (N)")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle("Step response with and without LuGre friction (paper Fig. 11)")
    fig.tight_layout()
    return fig


def switching_figure(runs: dict):
    """Paper Figs 12-13: full positive -> negative switching without and with stiffness compensation."""
    fig, ax = plt.subplots(2, 2, figsize=(12, 7.5), sharex=True)
    for key, run in runs.items():
        r = run.result
        t = r.time_s * 1e3
        lab = key.replace("_", " ")
        m = run.metrics
        ax[0, 0].plot(t, r["swash_angle_deg"], label=f"{lab}: overshoot {m['overshoot_pct']:.2f} %, "
                      f"settling {m['settling_time_s'] * 1e3:.0f} ms")
        ax[0, 1].plot(t, r["nut_deflection_m"] * 1e6, lw=0.8, label=lab)
        ax[1, 0].plot(t, r["stiffness_n_per_m"] / 1e6, lw=0.8, label=lab)
        ax[1, 1].plot(t, r["preload_n"], lw=1.0, label=f"preload, {lab}")
    r = runs[next(iter(runs))].result
    ax[0, 0].plot(r.time_s * 1e3, r["command_deg"], "k--", lw=1, label="command")
    on = runs.get("with_compensation")
    if on is not None:
        a2 = ax[1, 1].twinx()
        a2.plot(on.result.time_s * 1e3, on.result["piezo_voltage_v"], "r:", lw=1, label="piezo voltage (with)")
        a2.set_ylabel("piezo voltage (V)", color="r")
    ax[0, 0].set_ylabel("swash angle (deg)")
    ax[0, 1].set_ylabel("nut contact deflection (um)")
    ax[1, 0].set_ylabel("feed-chain stiffness K_T (N/um)")
    ax[1, 1].set_ylabel("double-nut preload (N)")
    for a in ax[1]:
        a.set_xlabel("time from the switching command (ms)")
    for a in ax.flat:
        a.grid(alpha=0.3)
        a.legend(fontsize=7, loc="best")
    from .paper_values import SWITCHING_OVERSHOOT_COMPENSATED_PCT, SWITCHING_OVERSHOOT_PCT

    fig.suptitle("Positive -> negative full-displacement switching, pump at work (paper Figs 12-13: overshoot "
                 f"{SWITCHING_OVERSHOOT_PCT} % without, {SWITCHING_OVERSHOOT_COMPENSATED_PCT} % with compensation)")
    fig.tight_layout()
    return fig
