"""Figures of the valve-controlled baseline and the frequency response (paper Figs 9-10), matplotlib (Agg)."""

from __future__ import annotations

import math

from . import paper_values as pv
from .figures import plt, step_panels

__all__ = ["bode_figure", "valve_step_figure"]

_COLORS = {"electromechanical": "tab:blue", "valve": "tab:red"}
_LABELS = {"electromechanical": "electromechanical", "valve": "valve-controlled"}
_MARKERS = "osD^v<>"


def bode_figure(run, title: str | None = None):
    """Closed-loop Bode (gain dB relative to DC, phase deg): linearised lines, sine-test markers per amplitude,
    the -3 dB line, both mechanisms on the same axes."""
    fig, (ax_g, ax_p) = plt.subplots(2, 1, figsize=(9, 7.5), sharex=True)
    for m, mb in run.mechanisms.items():
        c = _COLORS.get(m, None)
        ld = mb.linear_dense
        fc = mb.linear_cutoff_hz
        lab = f"{_LABELS.get(m, m)}, linearised at {math.degrees(mb.offset_rad):g} deg"
        if fc:
            lab += f" (f_c {fc:.2f} Hz, PM {mb.linear_margins['phase_margin_deg']:.0f} deg)"
        ax_g.semilogx(ld["frequency_hz"], ld["gain_db"], color=c, lw=1.6, label=lab)
        ax_p.semilogx(ld["frequency_hz"], ld["phase_deg"], color=c, lw=1.6)
        for k, (a, sw) in enumerate(mb.sweeps.items()):
            mk = _MARKERS[k % len(_MARKERS)]
            fcs = sw.cutoff_hz
            lab = f"{_LABELS.get(m, m)}, sine {a:g} deg" + (f" (f_c {fcs:.2f} Hz)" if fcs else "")
            ax_g.semilogx(sw.frequency_hz, sw.gain_db, mk, color=c, mfc="none", ms=6, label=lab)
            ax_p.semilogx(sw.frequency_hz, sw.phase_deg, mk, color=c, mfc="none", ms=6)
    ax_g.axhline(-3.0, color="k", ls="--", lw=0.8, label="-3 dB")
    for m, f_paper in (("electromechanical", pv.CUTOFF_EM_HZ), ("valve", pv.CUTOFF_VALVE_HZ)):
        if m in run.mechanisms:
            ax_g.axvline(f_paper, color=_COLORS[m], ls=":", lw=1.2, label=f"paper: {_LABELS[m]} cutoff {f_paper} Hz")
    ax_g.set_ylabel("gain (dB, re DC)")
    ax_p.set_ylabel("phase (deg)")
    ax_p.set_xlabel("frequency (Hz)")
    lo = min(min(sw.gain_db.min() for sw in mb.sweeps.values()) for mb in run.mechanisms.values())
    ax_g.set_ylim(max(min(lo - 2.0, -20.0), -40.0), 6.0)
    ax_p.set_ylim(-270, 20)
    for a in (ax_g, ax_p):
        a.grid(alpha=0.3, which="both")
    ax_g.legend(fontsize=7, loc="lower left")
    fig.suptitle(title or f"Closed-loop frequency response about {run.offset_deg:g} deg (paper Fig. 10)")
    fig.tight_layout()
    return fig


def valve_step_figure(run, title: str | None = None):
    """Swash angle vs command, spool command and position, chamber pressures, forces."""
    r = run.result
    fig, _ = step_panels(run, (
        ("fraction of full opening", ((r["spool_command"], "spool command", ":"),
                                      (r["spool_position"], "spool position"))),
        ("MPa", ((r["pressure_a_pa"] / 1e6, "p_A"), (r["pressure_b_pa"] / 1e6, "p_B"))),
        ("N", ((r["hydraulic_force_n"], "A (p_A - p_B) (N)"), (r["spring_force_n"], "centering spring (N)"),
               (-r["load_force_n"], "-moment / lever (N)"))),
    ), color="tab:red")
    fig.suptitle(title or f"valve-controlled step {run.from_deg:g} -> {run.target_deg:g} deg")
    fig.tight_layout()
    return fig
