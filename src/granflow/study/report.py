"""Figures and the self-contained ``report.html`` of ``granflow study`` (the style of
``granflow reproduce``: PNGs and the GIF embedded as base64, no scripts)."""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

import numpy as np

from ..atomic import write_bytes, write_text
from ..compare.report import CSS
from .measure import T_NU_MIN, heights, phase_maps
from ..plotting import pyplot

LABEL = {"particles": "particles (DEM)", "new": "continuum, new wall", "old": "continuum, old wall"}
NU_MAX = 0.85


def _save(fig, path: Path) -> Path:
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    write_bytes(path, buf.getvalue())
    return path


def _show_point(plan, keep: dict, points: list[dict]):
    """(frequency, value) shown in the snapshots: at the first frequency, the largest scan value
    with the most sources that ran (None: no run at all)."""
    if not keep:
        return None
    f = plan.frequencies[0] if any(k[0] == plan.frequencies[0] for k in keep) else next(iter(keep))[0]
    vals = {v for (ff, v, _) in keep if ff == f}
    return f, max(vals, key=lambda v: (sum((f, v, s) in keep for s in plan.sources), v))


def _last_frames(rec, frequency: float, n_cycles: int = 2) -> np.ndarray:
    dt = float(np.median(np.diff(rec.t)))
    per = int(round(1.0 / (frequency * dt)))
    n = min(len(rec.t), n_cycles * per)
    return np.arange(len(rec.t) - n, len(rec.t))


def snapshots(plan, keep, f, v, path: Path, n_phases: int = 4) -> Path:
    plt = pyplot()
    srcs = [s for s in plan.sources if (f, v, s) in keep]
    fig, axes = plt.subplots(n_phases, len(srcs), figsize=(4.2 * len(srcs), 1.6 * n_phases + 0.6),
                             squeeze=False, sharex=True, sharey=True)
    for j, s in enumerate(srcs):
        rec = keep[(f, v, s)]
        fr = _last_frames(rec, f, 2)
        pick = fr[np.linspace(0, len(fr) - 1, n_phases).round().astype(int)]
        for i, k in enumerate(pick):
            ax = axes[i, j]
            im = ax.imshow(rec.nu[k], origin="lower", aspect="auto", vmin=0, vmax=NU_MAX, cmap="viridis",
                           extent=(0, rec.x[-1] + rec.x[0], 0, rec.z[-1] + rec.z[0]))
            ax.plot(rec.x, heights(rec)[k], color="w", lw=0.8)
            ph = (rec.t[k] * f) % 2.0
            ax.set_title(f"{LABEL[s]}: t f mod 2 = {ph:.2f}", fontsize=8)
            if j == 0:
                ax.set_ylabel("z [D]")
    for ax in axes[-1]:
        ax.set_xlabel("x [D]")
    fig.colorbar(im, ax=axes, shrink=0.6, label="ν")
    return _save(fig, path)


def spacetime_h(plan, keep, f, v, path: Path) -> Path:
    plt = pyplot()
    srcs = [s for s in plan.sources if (f, v, s) in keep]
    fig, axes = plt.subplots(1, len(srcs), figsize=(4.2 * len(srcs), 3.2), squeeze=False, sharey=True)
    for j, s in enumerate(srcs):
        rec = keep[(f, v, s)]
        h = heights(rec)
        dh = h - h.mean(axis=1, keepdims=True)
        lim = max(float(np.nanmax(np.abs(dh))), 1e-3)
        ax = axes[0, j]
        im = ax.imshow(dh, origin="lower", aspect="auto", cmap="RdBu_r", vmin=-lim, vmax=lim,
                       extent=(0, rec.x[-1] + rec.x[0], rec.t[0] * f, rec.t[-1] * f))
        ax.set_title(LABEL[s], fontsize=9)
        ax.set_xlabel("x [D]")
        fig.colorbar(im, ax=ax, label="h − mean h [D]")
    axes[0, 0].set_ylabel("t f (cycles)")
    return _save(fig, path)


def scan_figure(plan, points, path: Path) -> Path:
    plt = pyplot()
    keys = (("subharmonic_amplitude", "f/2 surface amplitude [D]"), ("period_doubling", "period doubling (plate force)"),
            ("wavelength", "f/2 wavelength [D]")) if plan.study == "waves" else \
        (("density_inversion", "density inversion"), ("convection_strength", "convection strength"),
         ("rolls", "rolls"))
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.2))
    for ax, (k, lab) in zip(axes, keys):
        for f, ls in zip(plan.frequencies, ("-", "--", ":")):
            for s, c in zip(plan.sources, ("k", "C0", "C3")):
                pts = sorted((p for p in points if p["source"] == s and p["frequency"] == f and "failed" not in p),
                             key=lambda p: p[plan.scan])
                y = [np.nan if p.get(k) is None else p[k] for p in pts]
                ax.plot([p[plan.scan] for p in pts], y, ls, color=c, marker="o", ms=3,
                        label=f"{LABEL[s]}, {f:g} Hz")
        ax.set_xlabel("Γ" if plan.scan == "gamma" else "S = A²ω²/(gD)")
        ax.set_ylabel(lab)
    axes[0].legend(fontsize=7)
    return _save(fig, path)


def profiles_figure(plan, points, path: Path) -> Path:
    plt = pyplot()
    fig, axes = plt.subplots(1, len(plan.sources), figsize=(4 * len(plan.sources), 3.4), squeeze=False, sharey=True)
    for j, s in enumerate(plan.sources):
        ax = axes[0, j]
        for p in sorted((p for p in points if p["source"] == s and "failed" not in p), key=lambda p: p[plan.scan]):
            ax.plot(p["profile_nu"], p["profile_z"], label=f"S = {p['S']:.3g}")
        ax.set_title(LABEL[s], fontsize=9)
        ax.set_xlabel("time-averaged ν")
        ax.legend(fontsize=7)
    axes[0, 0].set_ylabel("z above the plate [D]")
    return _save(fig, path)


def t_maps(plan, keep, f, v, path: Path, diameter_mm: float, g: float, n_phases: int = 4) -> Path | None:
    """Phase-folded nu(x, z) and T(x, z) side by side for each source: folded over two drive
    periods after the transient (:func:`granflow.study.measure.phase_maps`), at ``n_phases``
    phases t f mod 2 = 0, 0.5, 1, 1.5; T on a log scale shared by all sources (grey: T not
    defined, folded nu < T_NU_MIN). None: no record with velocity channels."""
    from matplotlib.colors import LogNorm

    plt = pyplot()
    srcs, pm = [], []
    for s in plan.sources:
        if (f, v, s) in keep:
            m = phase_maps(keep[(f, v, s)], f, plan.transient, diameter_mm, g)
            if m is not None:
                srcs.append(s)
                pm.append(m)
    if not srcs:
        return None
    tv = np.concatenate([m["T"][np.isfinite(m["T"]) & (m["T"] > 0)] for m in pm])
    lo, hi = (np.percentile(tv, [5, 99]) if tv.size else (1e-3, 1.0))
    hi = max(float(hi), 1e-6)
    lo = min(max(float(lo), 1e-3 * hi), 0.1 * hi)  # at most three decades: a lone ball's T ~ 0 is not the scale
    fig, axes = plt.subplots(n_phases, 2 * len(srcs), figsize=(3.0 * 2 * len(srcs), 1.4 * n_phases + 0.8),
                             squeeze=False, sharex=True, sharey=True, gridspec_kw={"right": 0.9})
    cmap_t = plt.get_cmap("inferno").copy()
    cmap_t.set_bad("0.75")
    for j, (s, m) in enumerate(zip(srcs, pm)):
        rec = keep[(f, v, s)]
        ext = (0, rec.x[-1] + rec.x[0], 0, rec.z[-1] + rec.z[0])
        nb = m["nu"].shape[0]
        axes[0, 2 * j].set_title(f"{LABEL[s]}: ν", fontsize=8)
        axes[0, 2 * j + 1].set_title(f"{LABEL[s]}: T", fontsize=8)
        for i in range(n_phases):
            k = int(round(i * nb / n_phases)) % nb
            im_nu = axes[i, 2 * j].imshow(m["nu"][k], origin="lower", aspect="auto", vmin=0, vmax=NU_MAX,
                                          cmap="viridis", extent=ext)
            im_t = axes[i, 2 * j + 1].imshow(np.ma.masked_invalid(m["T"][k]), origin="lower", aspect="auto",
                                             cmap=cmap_t, norm=LogNorm(lo, hi), extent=ext)
            if j == 0:
                axes[i, 0].set_ylabel(f"t f mod 2 = {m['phase'][k]:.2f}\nz [D]", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("x [D]")
    fig.colorbar(im_nu, cax=fig.add_axes((0.915, 0.55, 0.012, 0.33)), label="ν (folded)")
    fig.colorbar(im_t, cax=fig.add_axes((0.915, 0.12, 0.012, 0.33)), label="T [g D]")
    return _save(fig, path)


def animation(plan, keep, f, v, path: Path, frames: int = 24) -> Path | None:
    """A short GIF (PillowWriter) of nu(x, z, t) over the last two cycles, sources side by side."""
    plt = pyplot()
    from matplotlib.animation import FuncAnimation, PillowWriter

    srcs = [s for s in plan.sources if (f, v, s) in keep]
    if not srcs:
        return None
    fig, axes = plt.subplots(1, len(srcs), figsize=(3.6 * len(srcs), 2.4), squeeze=False)
    recs = [keep[(f, v, s)] for s in srcs]
    idx = [_last_frames(r, f, 2) for r in recs]
    n = min(frames, min(len(i) for i in idx))
    ims = []
    for ax, r, s, ii in zip(axes[0], recs, srcs, idx):
        ims.append(ax.imshow(r.nu[ii[0]], origin="lower", aspect="auto", vmin=0, vmax=NU_MAX,
                             extent=(0, r.x[-1] + r.x[0], 0, r.z[-1] + r.z[0])))
        ax.set_title(LABEL[s], fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])

    def update(k):
        for im, r, ii in zip(ims, recs, idx):
            im.set_data(r.nu[ii[int(k * (len(ii) - 1) / max(n - 1, 1))]])
        return ims

    anim = FuncAnimation(fig, update, frames=n, blit=False)
    tmp = path.with_name(path.name + ".tmp.gif")
    anim.save(tmp, writer=PillowWriter(fps=8), dpi=60)
    plt.close(fig)
    tmp.replace(path)
    return path


def write_figures(plan, keep: dict, points: list[dict], out: Path, diameter_mm: float = 3.175,
                  g: float = 9.81) -> dict:
    """name -> path of every figure (in report order)."""
    shown = _show_point(plan, keep, points)
    if shown is None:
        return {}
    f, v = shown
    figs = {"snapshots": snapshots(plan, keep, f, v, out / "snapshots.png")}
    tm = t_maps(plan, keep, f, v, out / "T_maps.png", diameter_mm, g)
    if tm is not None:
        figs["T_maps"] = tm
    figs |= {
            "spacetime_h": spacetime_h(plan, keep, f, v, out / "spacetime_h.png"),
            "scan": scan_figure(plan, points, out / "scan.png")}
    if plan.study == "leidenfrost":
        figs["profiles"] = profiles_figure(plan, points, out / "profiles.png")
    gif = animation(plan, keep, f, v, out / "animation.gif")
    if gif is not None:
        figs["animation"] = gif
    return figs


CAPTIONS = {
    "snapshots": "ν(x, z) at four instants of the last two drive cycles (plate frame; white: the surface h(x)) "
                 "at the largest scan value, one column per source.",
    "T_maps": "ν(x, z) and the granular temperature T(x, z) folded over two drive cycles after the transient "
              "(the same scan point), at four phases, one pair of columns per source; T is the mass-weighted "
              "variance of the velocity about its phase mean, (T_x + T_z)/2, "
              f"on a log scale (grey: ν < {T_NU_MIN:g}).",
    "spacetime_h": "Space-time plot of the surface height h(x, t) minus its mean over x; an f/2 standing wave shows "
                   "as a checkerboard that repeats every two cycles.",
    "scan": "The measures against the scanned drive, per source and frequency.",
    "profiles": "Time-averaged ν(z) per S: a density inversion (a dense layer above a dilute gas) is the "
                "Leidenfrost state.",
    "animation": "ν(x, z, t) over the last two cycles (GIF, matplotlib PillowWriter), sources side by side.",
}


def _embed(name: str, path: Path) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    mime = "image/gif" if str(path).endswith(".gif") else "image/png"
    return f"<img alt='{html.escape(name)}' src='data:{mime};base64,{data}'>"


def _f(v, fmt="{:.3g}") -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    try:
        return fmt.format(v)
    except (TypeError, ValueError):
        return html.escape(str(v))


def _points_table(summary: dict) -> str:
    st = summary["study"]
    cols = (["subharmonic_amplitude", "wavelength", "period_doubling", "waves", "doubled"] if st == "waves"
            else ["density_inversion", "leidenfrost", "convection_strength", "convection_persistence",
                  "convection", "rolls"])
    head = "".join(f"<th>{c}</th>" for c in ["f [Hz]", "Γ", "S", "source", "x walls"] + cols + ["wall s", "load"])
    rows = []
    for p in summary["points"]:
        rows.append("<tr>" + "".join(f"<td>{_f(x)}</td>" for x in (p["frequency"], p["gamma"], p["S"])) +
                    f"<td class='l'>{html.escape(p['source'])}</td><td class='l'>{html.escape(p['x_boundary'])}</td>" +
                    ("".join(f"<td>{_f(p.get(c))}</td>" for c in cols) if "failed" not in p else
                     f"<td class='l fail' colspan='{len(cols)}'>failed: {html.escape(p['failed'])}</td>") +
                    f"<td>{_f(p['wall_seconds'], '{:.0f}')}</td><td>{_f(p['load_before'], '{:.1f}')}</td></tr>")
    return f"<table><tr>{head}</tr>{''.join(rows)}</table>"


def _onsets_table(summary: dict) -> str:
    rows = []
    for f, d in summary["onsets"].items():
        for s, o in d.items():
            extra = o.get("wavelengths", o.get("rolls", {}))
            rows.append(f"<tr><td class='l'>{html.escape(f)}</td><td class='l'>{html.escape(LABEL.get(s, s))}</td>" +
                        "".join(f"<td>{_f(v)}</td>" for k, v in o.items()
                                if k not in ("wavelengths", "rolls", "failed", "measured")) +
                        f"<td class='l'>{html.escape(json.dumps(extra))}</td>"
                        f"<td class='l'>{html.escape(json.dumps(o.get('measured', [])))}</td>"
                        f"<td class='l'>{html.escape(json.dumps(o.get('failed', {})))}</td></tr>")
    keys = ("f/2 waves onset", "period doubling onset", "wavelength [D] per Γ") if summary["study"] == "waves" \
        else ("Leidenfrost onset S", "convection onset S", "rolls per S")
    head = ("<tr><th class='l'>f</th><th class='l'>source</th>" + "".join(f"<th>{k}</th>" for k in keys) +
            "<th>values measured</th><th>failed runs</th></tr>")
    return f"<table>{head}{''.join(rows)}</table>"


def build_html(summary: dict, figures: dict) -> str:
    st = summary["study"]
    title = ("Subharmonic standing waves of a wide vibrated layer" if st == "waves"
             else "The Leidenfrost state and convection of a strongly shaken layer")
    walls = summary["continuum_x_boundary"]
    wall_note = ("The continuum runs between side walls (grid.x_boundary = walls)." if walls == "walls" else
                 "The continuum runs with <b>periodic x</b> (grid.x_boundary = periodic, asked for with --set, or a "
                 "build without side walls in the continuum). The particles always have side walls, so the two "
                 "sources differ in their x boundary.")
    quick = "<p><b>--quick smoke run: tiny cell, few cycles; the numbers test the pipeline, not the physics.</b></p>" \
        if summary["quick"] else ""
    th = summary["thresholds"]
    figs = "".join(f"<figure>{_embed(k, p)}<figcaption>({chr(97 + i)}) {html.escape(CAPTIONS.get(k, k))}"
                   f"</figcaption></figure>" for i, (k, p) in enumerate(figures.items()))
    return (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>granflow study {st}</title><style>{CSS}</style></head><body>"
        f"<h1>granflow study {st} — {html.escape(title)}</h1>{quick}"
        "<p>Three sources in the same wide cell with the same sinusoidal plate: the DEM particle simulation, "
        "the continuum with the new (cavitation) wall condition and with the old one. " + wall_note +
        f" The continuum's initial layer carries a seeded {100 * summary['perturbation']:.0f} % x-perturbation "
        "(a uniform layer would stay uniform).</p>"
        f"<p>Thresholds: f/2 waves when the alternating surface amplitude exceeds {th['wave_D']} D; period "
        f"doubling when the plate force's cycle-to-cycle rms difference exceeds {th['doubling']} of its rms; "
        f"Leidenfrost when the density inversion exceeds {th['inversion']}; convection when the mean vertical mass "
        f"flux at the centre of mass reaches {th['convection']} ν √(gD). Onset: the first scanned value from "
        "which the state holds at every larger one.</p>"
        f"<h2>Onsets</h2>{_onsets_table(summary)}"
        f"<h2>Every run</h2>{_points_table(summary)}"
        f"<h2>Figures</h2>{figs}"
        f"<h2>What was run</h2><p>{summary['cpu_count']} cores; total wall time {summary['wall_seconds']:.0f} s.</p>"
        f"<details><summary>plan</summary><pre>{html.escape(json.dumps(summary['plan'], indent=1))}</pre></details>"
        "</body></html>")


def write_report(path: Path, summary: dict, figures: dict) -> Path:
    return write_text(Path(path), build_html(summary, figures))
