"""Figures and the self-contained ``report.html`` of ``granflow validate`` (figures as base64 PNG,
no scripts, no external resources)."""

from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np

from ..atomic import write_text

EVENTS = (("takeoff_phase", "take-off phase"), ("landing_phase", "landing phase"))
STATUS_TEXT = {1: "confirmed", 0: "not confirmed", -1: "undetermined"}


def _save(fig, stem: Path) -> Path:
    """PNG (embedded in the report) and PDF, atomically; returns the PNG."""
    import matplotlib.pyplot as plt

    from ..atomic import write_figure

    for ext in ("png", "pdf"):
        write_figure(fig, stem.with_suffix(f".{ext}"), dpi=110)
    plt.close(fig)
    return stem.with_suffix(".png")


def events_figure(ds, out: Path) -> Path:
    """Take-off and landing against Gamma (one line per N) and against N (one line per Gamma):
    particles' per-cycle mean +- SD band, their pooled value (x), the new condition (o, solid)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    G = ds["vibration.gamma"].values
    N = ds["cell.n_balls"].values
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), constrained_layout=True)
    for row, (k, label) in enumerate(EVENTS):
        for col, (xname, x, other, oname) in enumerate((("Γ", G, N, "N"), ("N", N, G, "Γ"))):
            ax = axes[row, col]
            for m, val in enumerate(other):
                sel = (slice(None), m) if col == 0 else (m, slice(None))
                c = f"C{m}"
                mean = ds[f"particles_{k}"].values[sel]
                sd = ds[f"particles_{k}_sd"].values[sel]
                ax.fill_between(x, mean - sd, mean + sd, color=c, alpha=0.18, lw=0)
                ax.plot(x, mean, color=c, ls=":", lw=1.2, label=f"particles {oname} = {val:g} (mean ± SD)")
                ax.plot(x, ds[f"particles_{k}_pooled"].values[sel], "x", color=c, ms=7,
                        label=f"particles pooled {oname} = {val:g}")
                ax.plot(x, ds[f"new_{k}"].values[sel], "o-", color=c, lw=1.8, label=f"new BC {oname} = {val:g}")
            ax.set_xlabel(xname)
            ax.set_ylabel(f"{label} [cycles]")
            ax.set_xticks(x)
            if row == 0 and col == 0:
                ax.legend(fontsize=7, ncol=1)
            elif row == 0 and col == 1:
                ax.legend(fontsize=7, ncol=1)
    fig.suptitle("take-off and landing: particles (band: per-cycle mean ± SD; x: pooled) and the calibrated new "
                 "condition (the old condition never releases)", fontsize=10)
    return _save(fig, out / "events")


def distances_figure(ds, out: Path) -> Path:
    """L1 distances of nu and T (normalised) per point, new and old."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    G = ds["vibration.gamma"].values
    N = ds["cell.n_balls"].values
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    for ax, f in zip(axes, ("nu", "T")):
        for m, n in enumerate(N):
            ax.plot(G, ds[f"l1_{f}_new"].values[:, m], "o-", color=f"C{m}", label=f"new, N = {n}")
            ax.plot(G, ds[f"l1_{f}_old"].values[:, m], "s--", color=f"C{m}", mfc="none", label=f"old, N = {n}")
        ax.set_xlabel("Γ")
        ax.set_ylabel(f"L1({'ν' if f == 'nu' else 'T'} model − particles) / L1(particles)")
        ax.set_xticks(G)
        ax.legend(fontsize=7)
    return _save(fig, out / "distances")


def figures(ds, out: Path) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    return {"events": events_figure(ds, out), "distances": distances_figure(ds, out)}


CAPTIONS = {
    "events": "Take-off (top) and landing (bottom) phase against Γ (left, one colour per N) and against N (right, "
              "one colour per Γ). Band and dotted line: the particles' per-cycle mean ± SD over all analysed "
              "cycles of all repeats; x: the particles' pooled (phase-binned) value; o and solid line: the "
              "continuum with the new condition and the calibrated dissipation. The old condition never releases "
              "(no take-off or landing).",
    "distances": "Field distances per point: L1 of model − particles over the particles' (phase, z) grid divided "
                 "by the particles' L1, for ν (left) and T (right, where the particles' ν ≥ 0.05); solid: new, "
                 "dashed: old.",
}

CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;max-width:1200px;margin:2em auto;
padding:0 1em;color:#222;line-height:1.45}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.8em}
table{border-collapse:collapse;margin:.6em 0;font-size:.88em}td,th{border:1px solid #ccc;padding:.25em .5em;
text-align:right}th{background:#f3f3f3}td.l,th.l{text-align:left}.confirmed{color:#11651b;font-weight:bold}
.notconfirmed{color:#a11;font-weight:bold}.undetermined{color:#a60;font-weight:bold}figure{margin:1.2em 0}
figure img{max-width:100%;border:1px solid #ddd}figcaption{font-size:.9em;color:#444}
pre{background:#f7f7f7;padding:.6em;overflow:auto;font-size:.8em;max-height:30em}
"""


def _f(v, fmt="{:.3f}") -> str:
    if v is None:
        return "–"
    try:
        x = float(v)
    except (TypeError, ValueError):
        return html.escape(str(v))
    return "–" if not np.isfinite(x) else fmt.format(x)


def _status(v: dict | None) -> str:
    s = (v or {}).get("status", "missing")
    return f"<span class='{s.replace(' ', '')}'>{html.escape(s)}</span>"


def _points_table(summary: dict) -> str:
    head = ("<tr><th>Γ</th><th>N</th><th>particles take-off<br>mean ± SD (pooled)</th>"
            "<th>new take-off</th><th>particles landing<br>mean ± SD (pooled)</th><th>new landing</th>"
            "<th>n cycles</th><th>old tension<br>phase</th><th>L1 ν<br>new / old</th><th>L1 T<br>new / old</th>"
            "<th class='l'>new timing within tolerance</th>"
            "<th class='l'>new leaves like the particles</th><th class='l'>old sticks</th></tr>")
    rows = [head]
    for p in summary.get("points", []):
        e, n, o, fl = p["experiment"], p["new"], p["old"], p["field_l1"]
        ln, lo = fl.get("new_vs_experiment", {}), fl.get("old_vs_experiment", {})
        rows.append(
            f"<tr><td>{_f(p['gamma'], '{:g}')}</td><td>{_f(p['n_balls'], '{:g}')}</td>"
            f"<td>{_f(e.get('takeoff_phase'))} ± {_f(e.get('takeoff_phase_sd'))} ({_f(e.get('takeoff_phase_pooled'))})</td>"
            f"<td>{_f(n.get('takeoff_phase'))}</td>"
            f"<td>{_f(e.get('landing_phase'))} ± {_f(e.get('landing_phase_sd'))} ({_f(e.get('landing_phase_pooled'))})</td>"
            f"<td>{_f(n.get('landing_phase'))}</td><td>{_f(e.get('takeoff_phase_n'), '{:.0f}')}</td>"
            f"<td>{_f(o.get('tension_start'))}–{_f(o.get('tension_end'))}</td>"
            f"<td>{_f(ln.get('nu'))} / {_f(lo.get('nu'))}</td><td>{_f(ln.get('T'))} / {_f(lo.get('T'))}</td>"
            f"<td class='l'>{ {True: 'yes', False: 'no'}.get(p.get('new_events_within_tolerance'), '–')}</td>"
            f"<td class='l'>{_status(p['verdicts'].get('vibrated_new'))}</td>"
            f"<td class='l'>{_status(p['verdicts'].get('vibrated_old'))}</td></tr>")
    return "<table>" + "".join(rows) + "</table>"


def _checks(summary: dict) -> str:
    items = []
    for p in summary.get("points", []):
        for claim, v in p["verdicts"].items():
            cks = "".join(f"<li>{'✔' if c['passed'] else ('✘' if c['passed'] is False else '?')} "
                          f"{html.escape(c['text'])}</li>" for c in v["checks"])
            items.append(f"<li>Γ = {_f(p['gamma'], '{:g}')}, N = {_f(p['n_balls'], '{:g}')}: {_status(v)} — "
                         f"{html.escape(v['title'])}<ul>{cks}</ul></li>")
    return "<details><summary>every check of every point</summary><ul>" + "".join(items) + "</ul></details>"


def _img(path: Path) -> str:
    import base64

    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return f"<img alt='{html.escape(Path(path).stem)}' src='data:image/png;base64,{data}'>"


def build_html(summary: dict, figures: dict) -> str:
    c = summary.get("counts", {})
    m = summary.get("metadata", {})
    th = m.get("thresholds", {})
    n_pts = len(summary.get("points", []))
    cnt = "".join(f"<li>{'new condition leaves the plate like the particles' if bc == 'new' else 'old condition sticks'}"
                  f": confirmed at {c.get(bc, {}).get('confirmed', 0)} of {n_pts} points, not confirmed at "
                  f"{c.get(bc, {}).get('not confirmed', 0)}, undetermined at {c.get(bc, {}).get('undetermined', 0)}"
                  f"</li>" for bc in ("new", "old"))
    ev, pl = c.get("new_events_within_tolerance", {}), c.get("particles_leave_plate", {})
    if ev:
        cnt += (f"<li>new condition's take-off and landing both within tolerance of the particles' per-cycle mean "
                f"(the claim's timing checks alone): {ev.get('yes', 0)} of {n_pts} points</li>"
                f"<li>the particles themselves empty the plate region (ν within 1 D below {th.get('release_ratio')} of "
                f"its maximum): {pl.get('yes', 0)} of {n_pts} points</li>")
    figs = "".join(f"<figure>{_img(p)}<figcaption>({chr(97 + i)}) {html.escape(CAPTIONS.get(k, k))}</figcaption>"
                   f"</figure>" for i, (k, p) in enumerate(figures.items()))
    quick = " <b>(--quick smoke run: not the matrix's statistics)</b>" if m.get("quick") else ""
    stages = "".join(f"<tr><td class='l'>{html.escape(str(r.get('stage')))}</td><td>{_f(r.get('seconds'), '{:.1f}')}"
                     f"</td><td class='l'>{html.escape(json.dumps({k: v for k, v in r.items() if k not in ('stage', 'seconds')}))}"
                     f"</td></tr>" for r in m.get("stages", []))
    return (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>granflow validate</title>"
        f"<style>{CSS}</style></head><body><h1>granflow validate — the wall conditions against the particles "
        "over Γ × N</h1>"
        "<p>At each point of the matrix: DEM particle runs (the experiment stand-in) through the fields pipeline, "
        "and the continuum with the new (cavitation) and the old wall condition, both with the particles' "
        "dissipation measured by <code>granflow calibrate</code> (" +
        html.escape(", ".join(f"{k} = {v}" for k, v in (m.get("calibrated") or {}).items())) +
        f"; overlay {html.escape(str(m.get('overlay')))}). The verdicts are reproduce's two vibrated claims with "
        f"its thresholds (phase tolerance {th.get('phase_tol')} cycle or {th.get('n_stderr')} per-cycle SE of "
        f"the particles, release ratio {th.get('release_ratio')}).{quick}</p>"
        f"<h2>Verdict per point</h2><ul>{cnt}</ul>{_points_table(summary)}{_checks(summary)}"
        f"<h2>Figures</h2>{figs}"
        f"<h2>What was run</h2><p>Started {html.escape(str(m.get('started')))}; {m.get('repeats')} DEM repeats per "
        f"point; {m.get('workers')} worker(s) on {m.get('cpu_count')} cores; wall time {_f(m.get('wall_seconds'), '{:.1f}')} s."
        f"</p><table><tr><th class='l'>stage</th><th>seconds</th><th class='l'>detail</th></tr>{stages}</table>"
        f"<pre>{html.escape(json.dumps({k: v for k, v in m.items() if k != 'stages'}, indent=1))}</pre>"
        "</body></html>")


def write_report(path: Path, summary: dict, figures: dict) -> Path:
    return write_text(Path(path), build_html(summary, figures))
