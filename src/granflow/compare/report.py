"""Self-contained ``report.html`` of a reproduce run: figures embedded as base64 PNG.

No scripts, no external resources: readable from the file system in any browser.
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

from ..atomic import write_text
from .verdict import SOURCE_LABEL

ROWS = (("experiment", "freefall"), ("new", "freefall"), ("old", "freefall"),
        ("experiment", "vibrated"), ("new", "vibrated"), ("old", "vibrated"), ("bouncing_ball", "vibrated"))
COLS = (("takeoff_phase", "take-off phase (per cycle)", "{:.3f}", 1.0),
        ("landing_phase", "landing phase (per cycle)", "{:.3f}", 1.0),
        ("flight_fraction", "flight fraction (per cycle)", "{:.3f}", 1.0),
        ("takeoff_phase_pooled", "take-off (pooled)", "{:.3f}", 1.0),
        ("landing_phase_pooled", "landing (pooled)", "{:.3f}", 1.0),
        ("flight_fraction_pooled", "flight (pooled)", "{:.3f}", 1.0),
        ("tension_fraction", "tension fraction (a_b < 0)", "{:.3f}", 1.0),
        ("min_a_b", "min a_b [g]", "{:.3f}", 1.0),
        ("t50", "t50 [ms]", "{:.1f}", 1e3), ("t90", "t90 [ms]", "{:.1f}", 1e3),
        ("nu_plate_ratio", "ν at plate min/max", "{:.3f}", 1.0))
CAPTIONS = {
    "spacetime": "Space-time plots of the volume fraction ν(z, t): free fall (top; red: lid, dashed: flux "
                 "line) and the last vibrated cycle in the plate frame (bottom; the plate is z = 0). Columns: "
                 "particles, continuum with the new condition, continuum with the old condition. One colour scale.",
    "flux": "Free fall: number flux through the flux line 5 D below the lid (particles: connected points; "
            "new: solid; old: dashed).",
    "a_b": "a_b, the reference wall's force on the grains per unit weight: free fall (lid, left) and the last "
           "vibrated cycle (plate, right); bottom row: expanded axis around zero where tension (a_b < 0) shows. "
           "Vertical lines: take-off and landing of each source.",
    "velocity": "Vertical velocity w(z, phase) (top, plate frame) and granular temperature T(z, phase) (bottom, "
                "in units of gD) of the vibrated cycle. Particles: mass-weighted from the same modified-Voronoi "
                "cells and masked average as ν, shown where ν ≥ 0.05 (the mask of the L1 comparison).",
    "plate": "Plate trajectory of the vibrated DEM runs, all cycles overlaid against the drive phase, with the "
             "prescribed drive; the horizontal bar is one ball diameter. Bottom: deviation from the drive.",
}
CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;max-width:1150px;margin:2em auto;
padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.8em}
table{border-collapse:collapse;margin:.6em 0;font-size:.92em}td,th{border:1px solid #ccc;padding:.25em .55em;
text-align:right}th{background:#f3f3f3}td.l,th.l{text-align:left}
.confirmed{color:#11651b;font-weight:bold}.notconfirmed{color:#a11;font-weight:bold}
.undetermined{color:#a60;font-weight:bold}figure{margin:1.2em 0}figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:.9em;color:#444}pre{background:#f7f7f7;padding:.6em;overflow:auto;font-size:.8em;max-height:30em}
.pass{color:#11651b}.fail{color:#a11}.unk{color:#a60}
"""


def _fmt(v, fmt: str, scale: float) -> str:
    if v is None:
        return "–"
    try:
        return fmt.format(float(v) * scale)
    except (TypeError, ValueError):
        return html.escape(str(v))


CAL_LABEL = {"new": "continuum, new BC, calibrated", "old": "continuum, old BC, calibrated"}


def _rows(summary: dict):
    """(label source key, scenario, row dict): the paper's-e0 rows, then the calibrated ones."""
    cal = summary.get("calibrated") or {}
    for src, scen in ROWS:
        yield src, SOURCE_LABEL.get(src, src), scen, summary.get(src, {}).get(scen)
        if src == "old" and cal.get("available"):
            for bc in ("new", "old"):
                yield bc, CAL_LABEL[bc], scen, cal.get(bc, {}).get(scen)


def _table(summary: dict) -> str:
    head = "".join(f"<th>{html.escape(c[1])}</th>" for c in COLS)
    rows = [f"<tr><th class='l'>source</th><th class='l'>scenario</th>{head}</tr>"]
    for src, label, scen, s in _rows(summary):
        if s is None:
            continue
        se = s.get("stderr", {})
        cells = []
        for k, _, fmt, scale in COLS:
            txt = _fmt(s.get(k), fmt, scale)
            if se.get(k) is not None and s.get(k) is not None:
                txt += f" ± {_fmt(se[k], fmt, scale)}"
            cells.append(f"<td>{txt}</td>")
        if src == "experiment":
            label += f" ({s.get('n_repeats', '?')} repeats)"
        rows.append(f"<tr><td class='l'>{html.escape(label)}</td><td class='l'>{scen}</td>{''.join(cells)}</tr>")
    return "<table>" + "".join(rows) + "</table>"


def _per_cycle(summary: dict) -> str:
    s = summary.get("experiment", {}).get("vibrated", {})
    pc = s.get("per_cycle")
    if not pc:
        return ""
    parts = [f"{html.escape(k.replace('_', ' '))} {_fmt(v.get('mean'), '{:.3f}', 1)} ± "
             f"{_fmt(v.get('sd'), '{:.3f}', 1)} (sd, n = {_fmt(v.get('n'), '{:.0f}', 1)})" for k, v in pc.items()]
    cm = [f"{k.replace('_', ' ')} {_fmt(s.get(k + '_cm'), '{:.3f}', 1)} (force − CM "
          f"{_fmt(s.get(k + '_force_minus_cm'), '{:+.3f}', 1)} ± {_fmt(s.get(k + '_force_minus_cm_sd'), '{:.3f}', 1)} sd)"
          for k in ("takeoff_phase", "landing_phase", "flight_fraction")]
    return ("<p><b>Which reduction the verdicts use.</b> The particles' take-off, landing and flight in the "
            "table are the <i>per-cycle</i> means: each analysed cycle of each repeat is timed on its own a_b "
            "(the plate force), and the ± is the standard error over those cycles. The continuum is "
            "deterministic, so it is compared with the mean cycle; the <i>pooled</i> columns (events of the "
            "phase-binned a_b, the paper's method) are shown beside it and are not used by the verdicts. "
            "Scattered cycles make the pooled flight shorter than the mean cycle's.</p>"
            "<p>Particles per cycle: " + "; ".join(parts) + ". From the centre-of-mass a_b (the camera-data "
            "route) per cycle: " + html.escape("; ".join(cm)) + ". Take-off, landing and flight are blank for a "
            "wall that never released (the old condition: its contact state stays 1); its tension interval "
            "(a_b < 0) is reported instead.</p>")


def _verdicts(summary: dict) -> str:
    out = []
    for v in summary.get("verdicts", []):
        cls = v["status"].replace(" ", "")
        items = "".join(
            f"<li class='{ {True: 'pass', False: 'fail'}.get(c['passed'], 'unk')}'>{'✔' if c['passed'] else ('✘' if c['passed'] is False else '?')} "
            f"{html.escape(c['text'])}</li>" for c in v["checks"])
        out.append(f"<li><span class='{cls}'>{html.escape(v['status'].upper())}</span> — "
                   f"{html.escape(v['title'])}<ul>{items}</ul></li>")
    th = summary.get("thresholds", {})
    thr = ", ".join(f"{html.escape(k)} = {v}" for k, v in th.items())
    return (f"{_side_by_side(summary)}<h3>Checks with the paper's e₀</h3><ul>{''.join(out)}</ul>"
            f"{_calibrated_checks(summary)}<p><small>Thresholds: {thr} (docs/reproduce.md).</small></p>")


def _status_span(status: str, upper: bool = True) -> str:
    return f"<span class='{status.replace(' ', '')}'>{html.escape(status.upper() if upper else status)}</span>"


def _side_by_side(summary: dict) -> str:
    """One row per claim: the verdict with the paper's e0 and with the calibrated overlay."""
    cal = summary.get("calibrated") or {}
    cal_v = {v["claim"]: v["status"] for v in cal.get("verdicts", [])}
    over = ", ".join(f"{k} = {v}" for k, v in (cal.get("overrides") or {}).items())
    rows = ["<tr><th class='l'>claim</th><th class='l'>paper's e₀ (continuum defaults)</th>"
            f"<th class='l'>calibrated ({html.escape(over or 'unavailable')})</th></tr>"]
    for v in summary.get("verdicts", []):
        rows.append(f"<tr><td class='l'>{html.escape(v['title'])}</td><td class='l'>{_status_span(v['status'], False)}"
                    f"</td><td class='l'>{_status_span(cal_v.get(v['claim'], 'unavailable'), False)}</td></tr>")
    note = ("" if cal.get("available") else
            f"<p><b>Calibrated rows unavailable:</b> {html.escape(str(cal.get('message', 'no overlay')))}</p>")
    return "<table>" + "".join(rows) + "</table>" + note


def _calibrated_checks(summary: dict) -> str:
    cal = summary.get("calibrated") or {}
    if not cal.get("available"):
        return ""
    out = []
    for v in cal.get("verdicts", []):
        items = "".join(f"<li>{'✔' if c['passed'] else ('✘' if c['passed'] is False else '?')} "
                        f"{html.escape(c['text'])}</li>" for c in v["checks"])
        out.append(f"<li>{_status_span(v['status'], False)} — {html.escape(v['title'])}<ul>{items}</ul></li>")
    return (f"<h3>Checks with the calibrated dissipation ({html.escape(str(cal.get('overlay')))})</h3>"
            f"<ul>{''.join(out)}</ul>")


def _img(path: Path) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return f"<img alt='{html.escape(Path(path).stem)}' src='data:image/png;base64,{data}'>"


def _agreement(summary: dict) -> str:
    ag = summary.get("agreement", {})
    cl = summary.get("closer_to_particles", {})
    cal = summary.get("calibrated") or {}
    cag = cal.get("agreement", {}) if cal.get("available") else {}
    rows = ["<tr><th class='l'>scenario</th><th class='l'>quantity</th><th>new − particles</th>"
            "<th>old − particles</th><th class='l'>closer</th><th>new calibrated − particles</th>"
            "<th>old calibrated − particles</th></tr>"]
    for scen, ks in (("freefall", ("t50", "t90", "min_a_b")),
                     ("vibrated", ("takeoff_phase", "landing_phase", "flight_fraction", "min_a_b"))):
        for k in ks:
            scale, fmt = (1e3, "{:+.1f} ms") if k in ("t50", "t90") else (1.0, "{:+.3f}")
            n = ag.get("new_minus_experiment", {}).get(scen, {}).get(k)
            o = ag.get("old_minus_experiment", {}).get(scen, {}).get(k)
            cn = cag.get("new_minus_experiment", {}).get(scen, {}).get(k)
            co = cag.get("old_minus_experiment", {}).get(scen, {}).get(k)
            rows.append(f"<tr><td class='l'>{scen}</td><td class='l'>{k}</td><td>{_fmt(n, fmt, scale)}</td>"
                        f"<td>{_fmt(o, fmt, scale)}</td><td class='l'>{cl.get(scen, {}).get(k, '')}</td>"
                        f"<td>{_fmt(cn, fmt, scale)}</td><td>{_fmt(co, fmt, scale)}</td></tr>")
    return "<table>" + "".join(rows) + "</table>"


def _field_l1(summary: dict) -> str:
    fl = summary.get("field_l1", {})
    if not fl:
        return ""
    rows = ["<tr><th class='l'>scenario</th><th class='l'>model</th><th>ν</th><th>w</th><th>T</th></tr>"]
    cal = summary.get("calibrated") or {}
    cfl = cal.get("field_l1", {}) if cal.get("available") else {}
    for scen, d in fl.items():
        for label, dd in (("", d), (" calibrated", cfl.get(scen))):
            if not dd:
                continue
            for bc in ("new", "old"):
                v = dd.get(f"{bc}_vs_experiment", {})
                rows.append(f"<tr><td class='l'>{scen}</td><td class='l'>{bc}{label}</td>" +
                            "".join(f"<td>{_fmt(v.get(k), '{:.3f}', 1)}</td>" for k in ("nu", "w", "T")) + "</tr>")
    return ("<p>Field distances: L1 of model − particles over the particles' (phase or time, z) grid, divided "
            "by the particles' L1 (w and T where the particles' ν ≥ 0.05).</p><table>" + "".join(rows) + "</table>")


def _run_info(summary: dict) -> str:
    m = summary.get("metadata", {})
    v = m.get("versions", {})
    ver = ", ".join(f"{html.escape(k)} {html.escape(str(x))}" for k, x in v.items() if x)
    st = "".join(f"<tr><td class='l'>{html.escape(r['stage'])}</td><td class='l'>{r['status']}</td>"
                 f"<td>{r['seconds']:.1f}</td><td class='l'>{html.escape(r.get('detail', ''))}</td></tr>"
                 for r in m.get("stages", []))
    cfgs = "".join(f"<details><summary>{html.escape(k)}</summary><pre>{html.escape(json.dumps(c, indent=1))}</pre>"
                   f"</details>" for k, c in m.get("configs", {}).items())
    quick = " <b>(--quick smoke run: not the paper's statistics)</b>" if m.get("quick") else ""
    return (f"<p>Started {html.escape(str(m.get('started')))}; {m.get('repeats')} DEM repeats per scenario"
            f"{quick}; {m.get('workers')} worker process(es) on {m.get('cpu_count')} cores; "
            f"DEM master seed {m.get('dem_seed')} ({html.escape(str(m.get('seed_rule')))}); "
            f"vibrated DEM: transient rule {html.escape(str((m.get('transient') or {}).get('rule')))}; cycles dropped "
            f"per repeat {html.escape(str((m.get('transient') or {}).get('dropped_per_repeat')))}. "
            f"Wall time up to the report: {m.get('wall_seconds_before_report', float('nan')):.1f} s.</p>"
            f"<p>Versions: {ver}.</p>"
            f"<table><tr><th class='l'>stage</th><th class='l'>status</th><th>seconds</th><th class='l'>detail</th></tr>"
            f"{st}</table><h3>Resolved configurations</h3>{cfgs}")


def build_html(summary: dict, figures: dict) -> str:
    figs = "".join(f"<figure>{_img(p)}<figcaption>({chr(97 + i)}) {html.escape(CAPTIONS.get(k, k))}"
                   f"</figcaption></figure>" for i, (k, p) in enumerate(figures.items()))
    return (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        "<title>granflow reproduce: new boundary conditions for granular fluids</title>"
        f"<style>{CSS}</style></head><body>"
        "<h1>granflow reproduce — “New boundary conditions for granular fluids”</h1>"
        "<p>The paper's comparison, end to end: a DEM particle simulation of the experiment (the stand-in for the "
        "lab), the continuum with the new (cavitation) wall condition and with the old one, for free fall from "
        "the lid and for a layer on the vibrated plate.</p>"
        f"<h2>Verdict per claim</h2>{_verdicts(summary)}"
        f"<h2>Key figures</h2>{_table(summary)}{_per_cycle(summary)}"
        f"<h3>Agreement with the particles</h3>{_agreement(summary)}{_field_l1(summary)}"
        f"<h2>Figures</h2>{figs}"
        f"<h2>What was run</h2>{_run_info(summary)}"
        "</body></html>")


def write_report(path: Path, summary: dict, figures: dict) -> Path:
    """Write report.html atomically; ``figures``: name -> PNG path (in display order)."""
    path = Path(path)
    return write_text(path, build_html(summary, figures))
