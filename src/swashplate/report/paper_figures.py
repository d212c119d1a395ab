"""Figures of the paper's experiments (``swashplate reproduce``): one function per entry of
:data:`swashplate.experiments.registry.PAPER`, each ``data -> {stem: figure}`` drawn from the data its run returned.
"""

from __future__ import annotations

from . import paper_values as pv

__all__ = ["render_all", "step_comparison_figure", "hysteresis_figures", "piezo_control_figures",
           "friction_figures", "switching_figures", "pump_figures", "step_comparison_figures", "bode_figures"]


def render_all(figures: dict) -> dict[str, dict[str, bytes]]:
    """Each figure as PNG and SVG bytes (closed after rendering)."""
    from .figures import render_figures

    return render_figures(figures)


def hysteresis_figures(d: dict) -> dict:
    from . import piezo_figures as pf

    meas = d["measurement"]
    return {
        "loop": pf.loop_figure(meas.voltage_v, meas.force_n, d["arrays"]["model_force_n"],
                               d["arrays"]["reference_force_n"],
                               title="measured (simulated rig) vs identified (improved PSO)"),
        "pso_comparison": pf.comparison_figure(d["curves"], d["reference_fitness"], d["threshold"],
                                               d["fitness_definition"]),
    }


def piezo_control_figures(res: dict) -> dict:
    from .piezo_figures import control_figure

    return {"piezo_control": control_figure(res)}


def friction_figures(runs: dict) -> dict:
    from .figures import friction_figure

    return {"friction": friction_figure(runs)}


def switching_figures(d: dict) -> dict:
    from .figures import switching_figure

    return {"switching": switching_figure(d["cascade"]), "switching_cases": switching_cases_figure(d)}


def switching_cases_figure(d: dict):
    """The switching story in one figure: our cascade and the paper-like single PID in torque mode (no anti-windup,
    no stops), each without and with compensation; the cradle stops and the paper's overshoots drawn."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 5.5))
    styles = {"without_compensation": "-", "with_compensation": "--"}
    colors = {"cascade": "tab:blue", "paper_controller": "tab:red"}
    names = {"cascade": "cascade (ours)", "paper_controller": "single PID, torque mode, no anti-windup, no stops"}
    for arch in ("cascade", "paper_controller"):
        for key, run in d[arch].items():
            m = run.metrics
            ax.plot(run.result.time_s * 1e3, run.result["swash_angle_deg"], styles[key], color=colors[arch], lw=1.3,
                    label=f"{names[arch]}, {key.replace('_', ' ')}: overshoot {m['overshoot_pct']:.1f} %")
    r = d["cascade"]["without_compensation"].result
    ax.plot(r.time_s * 1e3, r["command_deg"], "k:", lw=1, label="command")
    stop = d["stop_angle_deg"]
    for sgn in (1, -1):
        ax.axhline(sgn * stop, color="0.3", lw=2.0, alpha=0.6)
    ax.text(r.time_s[-1] * 1e3, -stop, f"cradle stop -{stop:.1f} deg", ha="right", va="top", fontsize=8)
    ax.text(r.time_s[-1] * 1e3, stop, f"cradle stop +{stop:.1f} deg", ha="right", va="bottom", fontsize=8)
    paper = -18.0 - 36.0 * pv.SWITCHING_OVERSHOOT_PCT / 100
    ax.axhline(paper, color="tab:red", ls=":", lw=1,
               label=f"paper: {pv.SWITCHING_OVERSHOOT_PCT} % / {pv.SWITCHING_OVERSHOOT_COMPENSATED_PCT} % "
                     f"(without / with): the {pv.SWITCHING_OVERSHOOT_PCT} % peak would sit at {paper:.1f} deg")
    ax.set_xlabel("time from the switching command (ms)")
    ax.set_ylabel("swash angle (deg)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title("+18 -> -18 deg against the pump at 35 MPa: the overshoot comes from saturation and windup")
    fig.tight_layout()
    return fig


def pump_figures(run) -> dict:
    from . import pump_figures as pf

    return {f"pump_{stem}": fig for stem, fig in pf.pump_figures(run).items()}


def step_comparison_figure(runs: dict):
    """Fig. 9: swash angle of each mechanism's 0 -> 18 deg step."""
    import matplotlib.pyplot as plt

    from .figures import ms

    fig, ax = plt.subplots(figsize=(9, 4.8))
    for label, run in runs.items():
        m = run.metrics
        ax.plot(run.result.time_s * 1e3, run.result["swash_angle_deg"],
                label=f"{label}: rise {ms(m['rise_time_s'])}, settling {ms(m['settling_time_s'])}")
    ax.axhline(18.0, color="k", ls="--", lw=1, label="command")
    ax.axvline(pv.STEP_RESPONSE_TIME_S * 1e3, color="0.4", ls=":", lw=1.2,
               label=f"paper: electromechanical response time ~{pv.STEP_RESPONSE_TIME_S * 1e3:.0f} ms")
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("swash angle (deg)")
    ax.set_xlim(0, None)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title("0 -> 18 deg step: electromechanical vs valve-controlled (paper Fig. 9)")
    fig.tight_layout()
    return fig


def step_comparison_figures(d: dict) -> dict:
    from .figures import step_figure
    from .frequency_figures import valve_step_figure

    return {
        "step_comparison": step_comparison_figure(d["runs"]),
        "em_step": step_figure(d["em_pump"], title="electromechanical 0 -> 18 deg, driving the pump"),
        "valve_step": valve_step_figure(d["valve"], title="valve-controlled 0 -> 18 deg"),
    }


def bode_figures(d: dict) -> dict:
    from .frequency_figures import bode_figure

    return {d["name"]: bode_figure(d["run"])}
