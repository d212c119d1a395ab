"""The reproduction report: one self-contained HTML page, figure by figure and number by number.

Figures are embedded as base64 PNG; every number is taken from the experiments' outputs of the same run.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import json
import math

__all__ = ["build_report", "SUMMARY_ROWS"]

#: summary.json key -> (quantity, the paper's value, unit, how we obtain it)
SUMMARY_ROWS = {
    "em_response_time_s": ("electromechanical response time, 0 -> 18 deg", "about 0.06", "s",
                           "10-90 % rise time of the step, mechanism driving the per-chamber pump"),
    "valve_response_time_s": ("valve-controlled response time, 0 -> 18 deg", "slower than 0.06", "s",
                              "10-90 % rise time of the valve-controlled mechanism's step against the pump's lumped "
                              "moment"),
    "em_cutoff_hz": ("electromechanical -3 dB cutoff", "5.9", "Hz", "see the frequency-response section"),
    "valve_cutoff_hz": ("valve-controlled -3 dB cutoff", "2.65", "Hz", "see the frequency-response section"),
    "em_phase_margin_deg": ("electromechanical phase margin", "larger than the valve's", "deg",
                            "linearised loop transfer function"),
    "valve_phase_margin_deg": ("valve-controlled phase margin", "smaller", "deg", "linearised loop transfer function"),
    "switching_overshoot_pct": ("switching overshoot without compensation", "31.8", "% of 36 deg",
                                "+18 -> -18 deg against the pump"),
    "switching_overshoot_compensated_pct": ("switching overshoot with compensation", "1.9", "% of 36 deg",
                                            "same, piezo stiffness compensation on"),
    "switching_settling_time_s": ("switching settling time without compensation", "longer", "s", "2 % band"),
    "switching_settling_time_compensated_s": ("switching settling time with compensation", "shorter", "s", "2 % band"),
    "switching_overshoot_paper_controller_pct": ("switching overshoot, paper-like single PID, no compensation",
                                                 "31.8", "% of 36 deg",
                                                 "one PID -> current command, no anti-windup, no stops"),
    "switching_overshoot_paper_controller_compensated_pct": ("switching overshoot, paper-like single PID, "
                                                             "compensated", "1.9", "% of 36 deg", "same, law on"),
    "switching_unloaded_time_s": ("time with a nut half unloaded, no compensation", "-", "s",
                                  "|F_d| > 2^1.5 F_pre, cascade"),
    "switching_unloaded_time_compensated_s": ("time with a nut half unloaded, compensated", "-", "s", "same"),
    "switching_ripple_vibration_mdeg": ("steady ripple vibration of the plate, no compensation", "-", "mdeg rms",
                                        "above 100 Hz, last 50 ms"),
    "switching_ripple_vibration_compensated_mdeg": ("steady ripple vibration of the plate, compensated", "-",
                                                    "mdeg rms", "same"),
    "pso_fitness_standard": ("PSO fitness, standard", "0.0454", "-", "median over seeds"),
    "pso_fitness_improved": ("PSO fitness, improved", "0.0215", "-", "median over seeds"),
}

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;
color:#222;line-height:1.45}
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;width:100%;font-size:.9em;margin:1em 0}
th,td{border:1px solid #ddd;padding:.35em .5em;vertical-align:top;text-align:left}
th{background:#f3f3f3}td.num{font-family:ui-monospace,monospace;white-space:nowrap}
img{max-width:100%;border:1px solid #eee;margin:.5em 0}.note{background:#fff8e1;padding:.6em .8em;border-left:4px solid
#f0c000}.small{color:#666;font-size:.85em}
"""


def _fmt(v) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, int | float):
        if isinstance(v, float) and not math.isfinite(v):
            return "n/a"
        return f"{v:.4g}"
    return str(v)


def _img(png: bytes, alt: str) -> str:
    data = base64.b64encode(png).decode("ascii")
    return f'<img class="figure" alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def build_report(outputs, summary: dict, *, config: str, seed: int, differences: dict[str, str] | None = None,
                 wall_time_s: float | None = None) -> str:
    """The report's HTML text. ``outputs``: ExperimentOutput list in display order; ``summary``: summary.json."""
    differences = differences or {}
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        "<title>swashplate: reproduction of Zhang, Ma & Lin (2025)</title>",
        f"<style>{_CSS}</style></head><body>",
        "<h1>Reproduction of Zhang, Ma &amp; Lin, <i>Materials</i> 2025, 18, 520</h1>",
        f"<p class='small'>Generated by swashplate on {_dt.date.today().isoformat()} from <code>{html.escape(config)}"
        f"</code>, seed {seed}"
        + (f", in {wall_time_s:.0f} s of wall time" if wall_time_s else "")
        + ". Every number below was computed in this run; the paper's values are quoted from its text.</p>",
        "<h2 id='summary'>Summary: the paper's results beside ours</h2>",
        "<table id='summary-table'><thead><tr><th>quantity</th><th>paper</th><th>ours (assumed values)</th>"
        "<th>ours (calibrated values)</th><th>unit</th>"
        "<th>how ours was obtained</th><th>where and why we differ</th></tr></thead><tbody>",
    ]
    cal = summary.get("calibrated") or {}
    for key, (q, paper, unit, how) in SUMMARY_ROWS.items():
        parts.append(
            f"<tr data-key='{key}'><td>{html.escape(q)}</td><td class='num'>{html.escape(paper)}</td>"
            f"<td class='num'>{_fmt(summary.get(key))}</td><td class='num'>{_fmt(cal.get(key)) if cal else '-'}</td>"
            f"<td>{html.escape(unit)}</td><td>{html.escape(how)}</td>"
            f"<td>{html.escape(differences.get(key, ''))}</td></tr>"
        )
    parts.append("</tbody></table>")
    for out in outputs:
        parts.append(f"<h2 id='{out.name}'>{html.escape(out.title)}</h2>")
        parts.append(f"<p class='small'>experiment <code>{out.name}</code>, {out.wall_time_s:.1f} s wall time; data in "
                     + ", ".join(f"<code>{out.name}/{t}.csv</code>" for t in out.tables) + "</p>")
        for stem, blobs in out.figures.items():
            parts.append(_img(blobs["png"], f"{out.title}: {stem}"))
        if out.rows:
            parts.append("<table class='rows'><thead><tr><th>quantity</th><th>paper</th><th>ours</th>"
                         "<th>ours, calibrated</th><th>unit</th><th>how</th><th>difference</th></tr></thead><tbody>")
            for r in out.rows:
                c = getattr(r, "calibrated", None)
                parts.append(
                    f"<tr><td>{html.escape(r.quantity)}</td><td class='num'>{html.escape(r.paper)}</td>"
                    f"<td class='num'>{html.escape(_fmt(r.ours))}</td>"
                    f"<td class='num'>{html.escape(_fmt(c)) if c is not None else '-'}</td><td>{html.escape(r.unit)}</td>"
                    f"<td>{html.escape(r.how)}</td><td>{html.escape(r.differs)}</td></tr>"
                )
            parts.append("</tbody></table>")
        if out.notes:
            parts.append(f"<p class='note'>{html.escape(out.notes)}</p>")
    parts.append("<h2 id='numbers'>summary.json</h2><pre>" + html.escape(json.dumps(summary, indent=1, default=str))
                 + "</pre>")
    parts.append(
        "<script>window.addEventListener('load',function(){var im=document.images,ok=0;for(var i=0;i<im.length;i++)"
        "{if(im[i].complete&&im[i].naturalWidth>0)ok++;}document.body.setAttribute('data-images',im.length);"
        "document.body.setAttribute('data-images-loaded',ok);});</script>"
    )
    parts.append("</body></html>")
    return "\n".join(parts)
