"""The paper's figures from the reproduce datasets (PNG and PDF).

(a) ``spacetime``: nu(z, t), rows free fall / vibrated (last cycle, plate frame), columns
particles / new / old, one colour scale; (b) ``flux``: free-fall number flux, three sources;
(c) ``a_b``: a_b for free fall and the vibrated cycle, full and expanded axis around zero,
take-off and landing marked; (d) ``plate``: the plate trajectory of all vibrated DEM cycles
overlaid, with the drive and one ball diameter.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import plotting as gp
from ..atomic import write_figure
from .verdict import SOURCES

TITLE = {"experiment": "particles (DEM stand-in)", "new": "continuum, new BC", "old": "continuum, old BC"}
STYLE = {"experiment": dict(color="k", marker="o", ms=2.2, lw=0.8, ls="-"),
         "new": dict(color="C0", lw=1.6, ls="-"),
         "old": dict(color="C3", lw=1.6, ls="--")}
EVENT_LS = {"experiment": ":", "new": "-.", "old": (0, (5, 3))}
VMAX = 0.9  # one colour scale for all panels: up to hexagonal packing (0.907)
EXPANDED = 0.6  # g, half-range of the expanded a_b axis


def _save(fig, out: Path, stem: str) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in ("png", "pdf"):
        p = out / f"{stem}.{ext}"
        write_figure(fig, p, dpi=120)
        paths.append(p)
    return paths


def _ff_window(runs) -> tuple[float, float]:
    t_end = min(float(runs[s].time.values[-1]) for s in SOURCES if s in runs)
    return -0.01, t_end


def spacetime_figure(ff: dict, vib: dict, out: Path) -> list[Path]:
    plt = gp.pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(14, 7.5), sharey="row", constrained_layout=True)
    lo, hi = _ff_window(ff)
    m = None
    for j, s in enumerate(SOURCES):
        ax = axes[0, j]
        if s in ff:
            d = ff[s].sel(time=slice(lo, hi))
            m = gp.spacetime(d, ax, vmax=VMAX, title=f"free fall: {TITLE[s]}", legend=False)
            m.set_rasterized(True)  # x range: the data shown (within the common window)
        ax = axes[1, j]
        if s in vib:
            mv = gp.spacetime(gp.one_cycle(vib[s]), ax, frame="boundary", use_phase=True,
                              vmax=VMAX, title=f"vibrated (plate frame): {TITLE[s]}", legend=False)
            mv.set_rasterized(True)
            ax.set_ylim(-0.5, 30.0)
        if j > 0:
            axes[0, j].set_ylabel("")
            axes[1, j].set_ylabel("")
    for ax in axes[:, 0]:  # one legend per row: the lines are the same in every panel
        gp.add_legend(ax, loc="lower left", framealpha=0.6)
    if m is not None:
        fig.colorbar(m, ax=axes.ravel().tolist(), label=r"volume fraction $\nu$", shrink=0.9,
                     pad=0.01, aspect=35)
    paths = _save(fig, out, "spacetime")
    plt.close(fig)
    return paths


def flux_figure(ff: dict, summary: dict, out: Path) -> list[Path]:
    """Flux through the flux line (top) and the fraction of the balls that has passed (bottom)."""
    plt = gp.pyplot()
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True, constrained_layout=True,
                                  gridspec_kw=dict(height_ratios=[3, 2]))
    lo, hi = _ff_window(ff)
    for s in SOURCES:
        if s not in ff:
            continue
        d = ff[s].sel(time=slice(lo, hi))
        sm = summary.get(s, {}).get("freefall", {})
        lab = TITLE[s]
        t50, t90 = sm.get("t50"), sm.get("t90")
        if t50 is not None and t90 is not None and np.isfinite(t50) and np.isfinite(t90):
            lab += f"  (t50 {1e3 * t50:.1f} ms, t90 {1e3 * t90:.1f} ms)"
        gp.flux_series(d, ax, label=lab, **STYLE[s])
        n = float(d.attrs.get("N", d.attrs.get("n_particles", np.nan)))
        t = d.time.values
        j = np.nan_to_num(d.flux.values)
        after = t >= 0.0
        cum = np.concatenate([[0.0], np.cumsum(0.5 * (j[after][1:] + j[after][:-1]) * np.diff(t[after]))])
        if np.isfinite(n) and n > 0 and after.sum() > 1:
            ax2.plot(t[after], cum / n, color=STYLE[s]["color"], ls=STYLE[s]["ls"], lw=1.4)
    for lv in (0.5, 0.9):
        ax2.axhline(lv, color="0.5", lw=0.7, ls=":", label="50 % and 90 % passed" if lv == 0.5 else None)
    gp.add_legend(ax2, loc="lower right")
    ax2.set_ylabel("fraction passed")
    ax2.set_xlabel("time since release [s]")
    ax2.set_ylim(0, 1.05)
    ax.set_xlabel("")
    ax.set_xlim(lo, hi)
    ax.set_title("free fall: number flux through the flux line (5 D below the lid)")
    ax.legend(fontsize=8)
    paths = _save(fig, out, "flux")
    plt.close(fig)
    return paths


def ab_figure(ff: dict, vib: dict, summary: dict, out: Path) -> list[Path]:
    plt = gp.pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(13, 8), constrained_layout=True,
                             gridspec_kw=dict(height_ratios=[3, 2]))
    lo, hi = _ff_window(ff)
    for s in SOURCES:
        if s in ff:
            d = ff[s].sel(time=slice(lo, hi))
            y = d.a_b.values if "a_b" in d else d.a_b_cm.values
            for r, ax in enumerate(axes[:, 0]):
                ax.plot(d.time.values, y, label=TITLE[s] if r == 0 else None, **STYLE[s])
        if s in vib:
            x, y = gp.cycle_series(vib[s], "a_b" if "a_b" in vib[s] else "a_b_cm")
            sm = summary.get(s, {}).get("vibrated", {})
            for r, ax in enumerate(axes[:, 1]):
                ax.plot(x, y, label=TITLE[s] if r == 0 else None, **STYLE[s])
                gp.mark_events(ax, sm.get("takeoff_phase"), sm.get("landing_phase"),
                               color=STYLE[s]["color"], ls=EVENT_LS[s],
                               label=f"take-off / landing, {s}" if r == 0 else None)
    t_hi = min(hi, max(float(ff[s].time.values[-1]) for s in SOURCES if s in ff))
    for ax in axes[:, 0]:
        ax.set_xlim(lo, t_hi)
        ax.set_xlabel("time since release [s]")
        ax.set_ylabel("$a_b$ [g] (lid)")
    for ax in axes[:, 1]:
        ax.set_xlim(0, 1)
        ax.set_xlabel("phase of the drive cycle")
        ax.set_ylabel("$a_b$ [g] (plate)")
    for r, ax in enumerate(axes.ravel()):
        ax.axhline(0.0, color="k", lw=0.5, label="$a_b$ = 0: free flight" if r >= 2 else None)
    for ax in axes[1]:
        ax.set_ylim(-EXPANDED, EXPANDED)
        ax.axhspan(-EXPANDED, 0.0, color="C3", alpha=0.06)
        ax.text(0.01, 0.04, "tension (a_b < 0)", transform=ax.transAxes, fontsize=8, color="C3")
    axes[0, 0].set_title("free fall: lid force on the grains")
    axes[0, 1].set_title("vibrated: plate force on the grains, last cycle")
    axes[1, 0].set_title(f"free fall, expanded axis (±{EXPANDED:g} g)")
    axes[1, 1].set_title(f"vibrated, expanded axis (±{EXPANDED:g} g)")
    axes[0, 0].legend(fontsize=8)
    axes[0, 1].legend(fontsize=7, ncol=2)
    for ax in axes[1]:
        gp.add_legend(ax, fontsize=7, loc="upper right")
    paths = _save(fig, out, "a_b")
    plt.close(fig)
    return paths


def plate_figure(traces, frequency: float, drive, diameter: float, out: Path,
                 skip_cycles: int = 0) -> tuple[list[Path], int]:
    plt = gp.pyplot()
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True, constrained_layout=True,
                                  gridspec_kw=dict(height_ratios=[3, 1.3]))
    n = gp.plate_cycles(ax, traces, frequency, drive=drive, diameter=diameter, skip_cycles=skip_cycles)
    ax.set_title(f"vibrated: plate position, {n} cycles overlaid (DEM frames at the camera rate)")
    ax.legend(fontsize=8, loc="upper right")
    dev_max = 0.0
    for t, z in traces:
        d = (z - drive.true_position(t)) * 1e3
        ph = (t * frequency) % 1.0
        o = np.argsort(ph)
        ax2.plot(ph[o], d[o], ".", ms=1, color="0.3", alpha=0.3)
        dev_max = max(dev_max, float(np.nanmax(np.abs(d))) if d.size else 0.0)
    ax2.set_ylabel("DEM - drive [µm]")
    ax2.set_xlabel("phase of the drive cycle")
    ax2.set_title(f"deviation from the drive (max {dev_max:.2g} µm)", fontsize=9)
    ax.set_xlabel("")
    paths = _save(fig, out, "plate")
    plt.close(fig)
    return paths, n


def velocity_figure(vib: dict, out: Path) -> list[Path]:
    """w(z, phase) and T(z, phase) of the vibrated cycle in the plate frame: rows w, T;
    columns particles / new / old; one colour scale per row. Particles: the pooled
    phase-binned field, shown where its nu >= 0.05 (the comparison's mask)."""
    from .verdict import FIELD_NU_MIN

    plt = gp.pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(14, 7.5), sharex=True, sharey=True, constrained_layout=True)
    cyc = {s: gp.one_cycle(vib[s]) for s in SOURCES if s in vib and "T" in vib[s] and "w" in vib[s]}
    lim_w = max([float(np.nanpercentile(np.abs(d.w.values), 99)) for d in cyc.values()] + [1.0])
    lim_t = max([float(np.nanpercentile(d["T"].values, 99)) for d in cyc.values()] + [1e-3])
    meshes = {}
    for j, s in enumerate(SOURCES):
        for i, (name, kw) in enumerate((("w", dict(cmap="RdBu_r", vmin=-lim_w, vmax=lim_w)),
                                        ("T", dict(cmap="magma", vmin=0.0, vmax=lim_t)))):
            ax = axes[i, j]
            ax.set_title(f"{name}: {TITLE[s]}", fontsize=9)
            if s not in cyc:
                ax.text(0.5, 0.5, "not available", transform=ax.transAxes, ha="center")
                continue
            d = cyc[s]
            o = np.argsort(d.phase.values, kind="stable")
            v = np.asarray(d[name].values, float)[o]
            if s == "experiment":
                v = np.where(np.asarray(d.nu.values)[o] >= FIELD_NU_MIN, v, np.nan)
            m = ax.pcolormesh(d.phase.values[o], d.z.values, v.T, shading="nearest", **kw)
            m.set_rasterized(True)
            meshes[name] = m
            ax.set_ylim(-0.5, 30.0)
            if i == 1:
                ax.set_xlabel("phase of the drive cycle")
            if j == 0:
                ax.set_ylabel("height above the plate [mm]")
    if "w" in meshes:
        fig.colorbar(meshes["w"], ax=axes[0].tolist(), label="w [mm/s] (plate frame)", shrink=0.9)
    if "T" in meshes:
        fig.colorbar(meshes["T"], ax=axes[1].tolist(), label="T [g D]", shrink=0.9)
    paths = _save(fig, out, "velocity")
    plt.close(fig)
    return paths
