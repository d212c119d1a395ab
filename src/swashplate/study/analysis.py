"""Analysis of a study: metric-vs-parameter plots, histograms and percentiles, and a global sensitivity measure.

Sensitivity: **standardised regression coefficients** (SRC) from an ordinary least-squares fit (numpy ``lstsq``)
of each metric on the swept parameters, both standardised to zero mean and unit variance::

    (y - mean y) / std y  =  sum_i SRC_i (x_i - mean x_i) / std x_i  + e

SRC_i is the change of the metric, in its standard deviations, per standard deviation of parameter i, all else
held; with independent inputs sum SRC_i^2 = R^2 of the fit, and SRC_i^2 is parameter i's share of the variance.
The measure is trustworthy when the fit explains most of the variance (R^2 >~ 0.7, shown beside it). For a
monotone but non-linear response the same fit on ranks (SRRC, standardised rank regression coefficients) is
reported too. Both are computed from the study's own cases (grid, Latin hypercube or Monte Carlo); failed cases
and NaN metrics are left out. No Sobol indices: they need Saltelli's sampling design, which a study spec does
not prescribe.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import math

import numpy as np

__all__ = ["standardized_regression", "is_constant", "CONSTANT_RTOL", "summarise", "build_study_report", "write_report", "PERCENTILES"]

PERCENTILES = (5, 25, 50, 75, 95)

#: A metric whose spread (max - min) over the ok cases is below this fraction of its magnitude is constant: it
#: gets no sensitivity coefficients (a fit to rounding noise would look like information).
CONSTANT_RTOL = 1e-9


def is_constant(values, rtol: float = CONSTANT_RTOL) -> bool:
    """True when the finite ``values`` vary by at most ``rtol`` x their largest magnitude (all zero: True)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return False
    scale = float(np.max(np.abs(v)))
    return float(np.ptp(v)) <= rtol * scale


def standardized_regression(X, y, ranks: bool = False) -> dict:
    """SRC (or SRRC with ``ranks``) of ``y`` on the columns of ``X``: {"coefficients": (k,), "r2", "n"}.

    Rows with a non-finite value are dropped. A constant column gets a NaN coefficient (no information).
    """
    from scipy.stats import rankdata

    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    if X.ndim == 1:
        X = X[:, None]
    ok = np.isfinite(y) & np.all(np.isfinite(X), axis=1)
    X, y = X[ok], y[ok]
    k = X.shape[1]
    nan = {"coefficients": np.full(k, np.nan), "r2": math.nan, "n": int(y.size)}
    if y.size < k + 2:
        return nan
    if ranks:
        X = np.column_stack([rankdata(X[:, j]) for j in range(k)]) if k else X
        y = rankdata(y)
    if is_constant(y):
        return {**nan, "constant": True}
    sx, sy = X.std(axis=0), y.std()
    if sy == 0:
        return nan
    live = sx > 0
    Z = (X[:, live] - X[:, live].mean(axis=0)) / sx[live]
    zy = (y - y.mean()) / sy
    beta, *_ = np.linalg.lstsq(Z, zy, rcond=None)
    resid = zy - Z @ beta
    coef = np.full(k, np.nan)
    coef[live] = beta
    return {"coefficients": coef, "r2": float(1.0 - resid @ resid / (zy @ zy)), "n": int(y.size)}


def _numeric_inputs(df, spec) -> list[str]:
    out = []
    for name in spec.swept:
        col = df[name]
        if col.dtype.kind in "fi" and col.nunique() > 1:
            out.append(name)
    return out


def _numeric_metrics(df, spec) -> list[str]:
    return [m for m in spec.metrics if m in df and df[m].dtype.kind in "fi"]


def summarise(df, spec) -> dict:
    """Counts, percentiles of each numeric metric over the ok cases, and SRC/SRRC per metric."""
    ok = df[df["status"] == "ok"]
    out: dict = {
        "cases": int(len(spec.cases)),
        "recorded": int(len(df)),
        "ok": int((df["status"] == "ok").sum()),
        "failed": int((df["status"] == "failed").sum()),
        "lost": int((df["status"] == "lost").sum()),
        "sensitivity_method": "standardised regression coefficients (numpy least squares), and on ranks (SRRC)",
        "percentiles": {},
        "booleans": {},
        "sensitivity": {},
        "constant_metrics": [],
        "constant_rtol": CONSTANT_RTOL,
    }
    for m in spec.metrics:
        if m not in df:
            continue
        if df[m].dtype.kind not in "fi":
            vals = ok[m].dropna()
            out["booleans"][m] = {"fraction_true": float(vals.astype(float).mean()) if len(vals) else None,
                                  "n": int(len(vals))}
    params = _numeric_inputs(ok, spec)
    for m in _numeric_metrics(df, spec):
        v = ok[m].to_numpy(dtype=float)
        fin = v[np.isfinite(v)]
        entry = {"n": int(fin.size), "nan": int(v.size - fin.size)}
        if fin.size:
            entry.update({"mean": float(fin.mean()), "std": float(fin.std(ddof=1)) if fin.size > 1 else 0.0,
                          "min": float(fin.min()), "max": float(fin.max())})
            entry.update({f"p{p}": float(q) for p, q in zip(PERCENTILES, np.percentile(fin, PERCENTILES),
                                                          strict=True)})
        entry["constant"] = is_constant(fin)
        out["percentiles"][m] = entry
        if entry["constant"]:
            out["constant_metrics"].append(m)
        elif params:
            X = ok[params].to_numpy(dtype=float)
            src = standardized_regression(X, v)
            srrc = standardized_regression(X, v, ranks=True)
            out["sensitivity"][m] = {
                "n": src["n"],
                "r2": src["r2"],
                "src": {p: float(c) for p, c in zip(params, src["coefficients"], strict=True)},
                "srrc_r2": srrc["r2"],
                "srrc": {p: float(c) for p, c in zip(params, srrc["coefficients"], strict=True)},
            }
    return out


# ------------------------------------------------------------------------------------------------ figures


def _png(fig) -> bytes:
    from ..report.figures import render_figure

    return render_figure(fig, "png", dpi=90)


def _img(png: bytes, alt: str) -> str:
    return (f'<img class="figure" alt="{html.escape(alt)}" '
            f'src="data:image/png;base64,{base64.b64encode(png).decode("ascii")}">')


def metric_figure(df, spec, metric: str) -> bytes | None:
    """The metric against each swept numeric parameter (ok cases); grid: the mean per value as a line."""
    from matplotlib.figure import Figure

    ok = df[df["status"] == "ok"]
    params = _numeric_inputs(df, spec)
    if not params or metric not in ok:
        return None
    ncol = min(len(params), 3)
    nrow = math.ceil(len(params) / ncol)
    fig = Figure(figsize=(4.2 * ncol, 3.2 * nrow))
    y = ok[metric].astype(float)
    for i, p in enumerate(params):
        ax = fig.add_subplot(nrow, ncol, i + 1)
        ax.scatter(ok[p], y, s=12, alpha=0.6)
        if spec.method == "grid":
            g = ok.assign(_y=y).groupby(p)["_y"].mean()
            ax.plot(g.index, g.values, "-", color="C1", label="mean over the other parameters")
            if i == 0:
                ax.legend(fontsize=7)
        ax.set_xlabel(p, fontsize=8)
        ax.set_ylabel(metric, fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(metric, fontsize=10)
    return _png(fig)


def histogram_figure(df, metric: str, percentiles: dict) -> bytes | None:
    from matplotlib.figure import Figure

    v = df.loc[df["status"] == "ok", metric].to_numpy(dtype=float)
    v = v[np.isfinite(v)]
    if v.size < 2:
        return None
    fig = Figure(figsize=(5.0, 3.0))
    ax = fig.add_subplot(1, 1, 1)
    ax.hist(v, bins=min(40, max(8, int(math.sqrt(v.size)))), color="C0", alpha=0.8)
    for p in (5, 50, 95):
        q = percentiles.get(f"p{p}")
        if q is not None:
            ax.axvline(q, color="C3", ls="--" if p != 50 else "-", lw=1)
            ax.text(q, ax.get_ylim()[1] * 0.95, f"p{p}", fontsize=7, color="C3", ha="center")
    ax.set_xlabel(metric, fontsize=8)
    ax.set_ylabel("cases", fontsize=8)
    ax.grid(alpha=0.3)
    return _png(fig)


# ------------------------------------------------------------------------------------------------ report

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;
color:#222;line-height:1.45}
h1{font-size:1.5em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;font-size:.88em;margin:1em 0}
th,td{border:1px solid #ddd;padding:.3em .5em;text-align:left}th{background:#f3f3f3}
td.num{font-family:ui-monospace,monospace;white-space:nowrap;text-align:right}
img{max-width:100%;border:1px solid #eee;margin:.5em 0}.small{color:#666;font-size:.85em}
pre{background:#f7f7f7;padding:.6em;overflow-x:auto;font-size:.85em}
"""


def _f(v) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, int | float):
        return f"{v:.4g}"
    return html.escape(str(v))


def _describe_cases(spec) -> str:
    rows = []
    for name, entry in spec.parameters.items():
        if spec.method == "grid":
            desc = ", ".join(_f(v) for v in entry)
        elif spec.method == "latin_hypercube":
            desc = f"[{_f(entry['low'])}, {_f(entry['high'])}] ({entry['scale']})"
        elif entry["distribution"] == "normal":
            desc = f"normal(mean {_f(entry['mean'])}, std {_f(entry['std'])})"
        else:
            desc = f"{entry['distribution']}({_f(entry['low'])}, {_f(entry['high'])})"
        rows.append(f"<tr><td><code>{html.escape(name)}</code></td><td>{desc}</td></tr>")
    head = {"grid": "grid (Cartesian product)", "latin_hypercube": f"Latin hypercube, n = {spec.n}, seed {spec.seed}",
            "monte_carlo": f"Monte Carlo, n = {spec.n}, seed {spec.seed}"}[spec.method]
    return (f"<p>Cases: {head}, {len(spec.cases)} in all.</p><table><tr><th>parameter</th><th>values</th></tr>"
            + "".join(rows) + "</table>")


def build_study_report(df, spec, summary: dict, outcome: dict | None = None) -> str:
    """The report's HTML text (self-contained: figures as base64 PNG)."""
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        f"<title>swashplate study: {html.escape(spec.name)}</title><style>{_CSS}</style></head><body>",
        f"<h1>Design study: {html.escape(spec.name)}</h1>",
        f"<p class='small'>Generated by swashplate on {_dt.datetime.now().isoformat(timespec='seconds')} from "
        f"<code>{html.escape(spec.source)}</code>. Experiment <b>{spec.experiment}</b> on base configuration "
        f"<code>{html.escape(spec.base_label)}</code>.</p>",
        "<h2 id='cases'>Cases</h2>",
        _describe_cases(spec),
        "<p>Experiment options: <code>" + html.escape(", ".join(f"{k} = {v}" for k, v in spec.options.items()))
        + "</code></p>",
        f"<table id='status-table'><tr><th>cases</th><th>recorded</th><th>ok</th><th>failed</th><th>lost</th></tr>"
        f"<tr><td class='num'>{summary['cases']}</td><td class='num'>{summary['recorded']}</td>"
        f"<td class='num'>{summary['ok']}</td><td class='num'>{summary['failed']}</td>"
        f"<td class='num'>{summary['lost']}</td></tr></table>",
    ]
    if outcome:
        parts.append(f"<p class='small'>Last run: {outcome.get('computed', 0)} cases computed, "
                     f"{outcome.get('skipped', 0)} already done, on {outcome.get('workers', '?')} workers in "
                     f"{_f(outcome.get('wall_time_s'))} s.</p>")
    if "wall_time_s" in df and len(df):
        wt = df["wall_time_s"].to_numpy(dtype=float)
        wt = wt[np.isfinite(wt)]
        if wt.size:
            parts.append(f"<p class='small'>Wall time per case: median {np.median(wt):.3g} s, "
                         f"max {wt.max():.3g} s, total {wt.sum():.4g} s of worker time.</p>")

    parts.append("<h2 id='percentiles'>Metrics: distribution over the ok cases</h2>")
    pct = summary["percentiles"]
    if pct:
        cols = ["n", "nan", "mean", "std", "min"] + [f"p{p}" for p in PERCENTILES] + ["max"]
        parts.append("<table id='percentile-table'><tr><th>metric</th>" + "".join(f"<th>{c}</th>" for c in cols)
                     + "</tr>")
        for m, e in pct.items():
            parts.append(f"<tr><td>{html.escape(m)}</td>" + "".join(f"<td class='num'>{_f(e.get(c))}</td>"
                                                                     for c in cols) + "</tr>")
        parts.append("</table>")
    for m, e in summary["booleans"].items():
        parts.append(f"<p><code>{html.escape(m)}</code>: true in {_f(e['fraction_true'])} of {e['n']} ok cases.</p>")

    parts.append("<h2 id='sensitivity'>Global sensitivity: standardised regression coefficients</h2>")
    parts.append("<p class='small'>SRC: least-squares fit of the standardised metric on the standardised "
                 "parameters; SRC<sup>2</sup> is a parameter's share of the variance when the fit's R<sup>2</sup> is "
                 "near 1. SRRC: the same on ranks (monotone non-linear responses). Failed cases and NaN metrics "
                 "are left out.</p>")
    sens = summary["sensitivity"]
    if summary.get("constant_metrics"):
        parts.append("<p id='constant-metrics'>Constant over the ok cases (spread below "
                     f"{_f(summary['constant_rtol'])} of the value), so no coefficients are fitted: "
                     + ", ".join(f"<code>{html.escape(m)}</code>" for m in summary["constant_metrics"]) + ".</p>")
    if sens:
        params = list(next(iter(sens.values()))["src"])
        parts.append("<table id='sensitivity-table'><tr><th>metric</th><th>n</th><th>R<sup>2</sup></th>"
                     + "".join(f"<th>SRC {html.escape(p)}</th>" for p in params)
                     + "<th>R<sup>2</sup> ranks</th>" + "".join(f"<th>SRRC {html.escape(p)}</th>" for p in params)
                     + "</tr>")
        for m, e in sens.items():
            parts.append(f"<tr><td>{html.escape(m)}</td><td class='num'>{e['n']}</td><td class='num'>{_f(e['r2'])}"
                         "</td>" + "".join(f"<td class='num'>{_f(e['src'][p])}</td>" for p in params)
                         + f"<td class='num'>{_f(e['srrc_r2'])}</td>"
                         + "".join(f"<td class='num'>{_f(e['srrc'][p])}</td>" for p in params) + "</tr>")
        parts.append("</table>")
    else:
        parts.append("<p>Not enough varied numeric parameters or ok cases for a regression.</p>")

    parts.append("<h2 id='plots'>Each metric against each swept parameter</h2>")
    for m in _numeric_metrics(df, spec):
        png = metric_figure(df, spec, m)
        if png:
            parts.append(_img(png, f"{m} against the swept parameters"))
    if spec.method in ("monte_carlo", "latin_hypercube"):
        parts.append("<h2 id='histograms'>Histograms</h2><p class='small'>Dashed: 5th and 95th percentiles; "
                     "solid: median.</p>")
        for m in _numeric_metrics(df, spec):
            png = histogram_figure(df, m, pct.get(m, {}))
            if png:
                parts.append(_img(png, f"histogram of {m}"))

    failed = df[df["status"] != "ok"]
    if len(failed):
        parts.append(f"<h2 id='failures'>Failed cases ({len(failed)})</h2><table><tr><th>case</th><th>status</th>"
                     "<th>inputs</th><th>reason</th></tr>")
        for _, r in failed.head(50).iterrows():
            inputs = ", ".join(f"{p} = {_f(r[p])}" for p in spec.swept)
            parts.append(f"<tr><td class='num'>{int(r['case_index'])}</td><td>{html.escape(str(r['status']))}</td>"
                         f"<td>{inputs}</td><td>{html.escape(str(r['error']))}</td></tr>")
        parts.append("</table>" + ("<p class='small'>(first 50 shown; all are in results.csv)</p>"
                                   if len(failed) > 50 else ""))
    parts.append("<p class='small'>Files: results.csv / results.parquet (one row per case), cases.jsonl (the "
                 "append-only log), analysis.json (the numbers of this page).</p></body></html>")
    return "\n".join(parts)


def write_report(out_dir, spec, outcome: dict | None = None) -> dict:
    """Read the study's records in ``out_dir``, write ``analysis.json`` and ``report.html``; return the summary."""
    from pathlib import Path

    from ..io import atomic_write, run_record, write_json
    from .runner import ResultStore

    store = ResultStore(out_dir)
    df = store.table(spec)
    summary = summarise(df, spec)
    write_json(Path(out_dir) / "analysis.json", summary,
               run_record(spec.base, seed=spec.seed, options=spec.solver, spec=spec.source))
    text = build_study_report(df, spec, summary, outcome)
    with atomic_write(Path(out_dir) / "report.html", "w") as fh:
        fh.write(text)
    return summary
