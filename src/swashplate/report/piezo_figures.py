"""Figures of the piezo work (matplotlib, Agg backend, PNG), each written atomically by
:func:`~swashplate.report.figures.save_figure` (re-exported here)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .figures import save_figure  # noqa: E402

__all__ = ["save_figure", "convergence_figure", "loop_figure", "comparison_figure", "control_figure",
           "identify_figures", "pso_compare_figure"]


def convergence_figure(history, reference_fitness: float, title: str, definition: str):
    fig, ax = plt.subplots(figsize=(6.4, 4))
    ax.semilogy(np.arange(len(history)), np.maximum(history, 1e-16), label="PSO best fitness")
    ax.axhline(max(reference_fitness, 1e-16), color="k", ls="--", lw=1, label="certified reference fit")
    ax.set_xlabel("iteration")
    ax.set_ylabel("fitness")
    ax.set_title(title)
    ax.legend()
    fig.text(0.01, -0.04, definition, fontsize=7)
    return fig


def loop_figure(voltage, force_meas, force_model, force_ref=None, title: str = ""):
    """Measured vs identified hysteresis loop (as the paper's Figs 3–4)."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    a1.plot(voltage, force_meas, ".", ms=1.5, color="0.5", label="measured")
    a1.plot(voltage, force_model, "-", lw=1, label="identified (PSO)")
    if force_ref is not None:
        a1.plot(voltage, force_ref, "--", lw=0.8, label="reference fit")
    a1.set_xlabel("voltage (V)")
    a1.set_ylabel("force (N)")
    a1.set_title(title)
    a1.legend()
    a2.plot(voltage, force_meas - force_model, ".", ms=1.5)
    a2.set_xlabel("voltage (V)")
    a2.set_ylabel("measured − identified (N)")
    a2.set_title("residual")
    return fig


def comparison_figure(curves: dict[str, np.ndarray], reference_fitness: float, threshold: float, definition: str):
    """Convergence curves of both PSO variants over all seeds (median and 10–90 % band), as Fig. 5."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for (name, c), col in zip(curves.items(), ("C0", "C3"), strict=False):
        it = np.arange(c.shape[1])
        for row in c:
            ax.semilogy(it, np.maximum(row, 1e-16), color=col, alpha=0.12, lw=0.6)
        ax.semilogy(it, np.maximum(np.median(c, axis=0), 1e-16), color=col, lw=2, label=f"{name} (median of {c.shape[0]})")
    ax.axhline(max(reference_fitness, 1e-16), color="k", ls="--", lw=1, label="certified reference fit")
    ax.axhline(max(threshold, 1e-16), color="k", ls=":", lw=1, label="threshold")
    ax.set_xlabel("iteration")
    ax.set_ylabel("best fitness")
    ax.legend()
    fig.text(0.01, -0.04, definition, fontsize=7)
    return fig


def control_figure(result: dict):
    tr = result["traces"]
    t = tr["time_s"]
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex=True)
    for j, ref in enumerate(("sine", "step")):
        for i, plant in enumerate(("nominal", "mismatch")):
            ax = axes[i, j]
            ax.plot(t, tr[f"{ref}/reference_n"], "k-", lw=2, label="reference")
            for mode in ("open_loop", "ff", "pid", "ff+pid"):
                ax.plot(t, tr[f"{plant}/{ref}/{mode}/force_n"], lw=1, label=mode)
            ax.set_title(f"{ref} reference, plant {plant}")
            ax.set_ylabel("force (N)")
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=8)
    return fig


def identify_figures(data: dict) -> dict:
    """The figures of an ``identify`` run (experiments.runners.run_identify_case): convergence and loop."""
    res, meas = data["result"], data["measurement"]
    arrays = res["_arrays"]
    return {
        "convergence": convergence_figure(arrays["history"], res["reference_fit"]["fitness"],
                                          f"{data['algorithm']} PSO, seed {data['seed']}", res["fitness_definition"]),
        "loop": loop_figure(meas.voltage_v, meas.force_n, arrays["model_force_n"], arrays["reference_force_n"],
                            f"{meas.source}: measured vs identified"),
    }


def pso_compare_figure(data: dict):
    """The figure of a ``pso-compare`` run: every seed's convergence curve of both variants."""
    res = data["result"]
    return comparison_figure(res["_curves"], res["reference_fitness"], res["threshold"], res["fitness_definition"])
