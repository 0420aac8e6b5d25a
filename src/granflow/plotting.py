"""Figures from run datasets (continuum and particles alike: same names, dims, units).

Plain functions: each takes datasets and a matplotlib Axes (or makes a figure) and draws.
``plot_run(ds, out_dir)`` writes the standard PNGs of one run, ``plot_sweep(ds, out_dir,
stem)`` the figure of a sweep's combined file; ``plot_file`` picks one (``granflow plot``).
``pyplot()`` is matplotlib's pyplot on the file-only Agg backend, for every figure.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np

from .atomic import labels_as_index, write_figure
from .observables import last_cycle

NU_MAX = 0.85


def pyplot():
    """``matplotlib.pyplot`` on the non-interactive Agg backend (figures go to files)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def add_legend(ax, **kw):
    """A legend of every labelled artist of ``ax`` (none if there is none)."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(**{"fontsize": 8, "framealpha": 0.75, **kw})


def _is_vibrated(ds) -> bool:
    return ds.attrs.get("scenario") == "vibrated"


def spacetime(ds, ax, frame: str | None = None, vmax: float = NU_MAX, title: str | None = None,
              use_phase: bool | None = None, flux_height: float | None = None, legend: bool = True):
    """Space-time plot of nu(z, t). Vibrated runs: ``frame='lab'`` shifts by z_plate and
    draws the plate; ``frame='boundary'`` (default) plots height above the plate. Lines
    drawn (each in the legend): the lid (free fall), the flux line (free fall only; its
    height is the ``flux_line_z`` attribute), the plate, and for vibrated runs a line at
    ``flux_height`` [mm] above the plate (the line of the vibrated flux figure)."""
    t = ds.time.values
    z = ds.z.values
    nu = ds.nu.values
    xlab = "time [s]"
    vib = _is_vibrated(ds)
    if use_phase is None:
        use_phase = "phase" in ds.coords and vib
    x = t
    if use_phase:
        ph = ds.phase.values
        order = np.argsort(ph, kind="stable") if ds.attrs.get("source") == "particles" else None
        if order is not None:
            ph, nu = ph[order], nu[order]
            x = ph
        else:
            x = (t - t[0]) * float(ds.attrs.get("frequency", 1.0))
            x = x + ph[0]
        xlab = "phase of the drive cycle"
    boundary = ds.attrs.get("frame") == "boundary"
    if frame == "lab" and "z_plate" in ds:
        zp = ds.z_plate.values
        if use_phase and ds.attrs.get("source") == "particles":
            zp = zp[np.argsort(ds.phase.values, kind="stable")]
        Z = z[None, :] + zp[:, None]
        X = np.broadcast_to(x[:, None], Z.shape)
        m = ax.pcolormesh(X, Z, nu, vmin=0, vmax=vmax, cmap="viridis", shading="gouraud")
        ax.plot(x, zp, color="C1", lw=1.5, label="plate")
        ax.set_ylabel("z (lab) [mm]")
        ax.set_ylim(min(0.0, float(np.nanmin(zp))), float(np.nanmax(Z)))
    else:
        m = ax.pcolormesh(x, z, nu.T, vmin=0, vmax=vmax, cmap="viridis", shading="nearest")
        ax.set_ylabel("z above the plate [mm]" if boundary else "z [mm]")
        if boundary:
            ax.axhline(0.0, color="C1", lw=2, label="plate")
    if "cell_height_mm" in ds.attrs and ds.attrs.get("scenario") == "freefall":
        ax.axhline(float(ds.attrs["cell_height_mm"]), color="r", lw=2, label="lid")
    if "flux_line_z" in ds.attrs and ds.attrs.get("scenario") == "freefall":
        ax.axhline(float(ds.attrs["flux_line_z"]), color="w", ls="--", lw=1, label="flux line")
    if flux_height is not None and vib and frame != "lab":
        ax.axhline(flux_height, color="w", ls="--", lw=1, label=f"flux line ({flux_height:.3g} mm above the plate)")
    ax.set_xlim(float(np.nanmin(x)), float(np.nanmax(x)))
    ax.set_xlabel(xlab)
    if title:
        ax.set_title(title)
    if legend:
        add_legend(ax, loc="upper right")
    return m


def ab_series(ds, ax, label: str | None = None, use_phase: bool = False, **kw):
    """a_b [g] against time (or phase)."""
    x = ds.phase.values if use_phase and "phase" in ds.coords else ds.time.values
    y = ds.a_b.values if "a_b" in ds else ds.a_b_cm.values
    if use_phase:
        o = np.argsort(x, kind="stable")
        x, y = x[o], y[o]
    ax.plot(x, y, label=label, **kw)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_ylabel("$a_b$ [g]")
    ax.set_xlabel("phase" if use_phase else "time [s]")


def flux_series(ds, ax, label: str | None = None, **kw):
    """Number flux through the flux line [1/s]."""
    ax.plot(ds.time.values, ds.flux.values, label=label, **kw)
    ax.set_ylabel("flux [balls/s]")
    ax.set_xlabel("time since release [s]")


# --------------------------------------------------------------------------- a_b axes
# The impulses of a_b (impacts: tens of g for a few ms) would set the axis and hide the
# tension of order -0.1 g that the paper is about. The main axis is therefore fitted to the
# non-impulsive part, and the clipped samples are marked at its edge.

#: Tukey's fence: a sample further than this many interquartile ranges outside the quartiles
#: of a_b counts as impulsive (and is clipped from the main axis, marked at its edge)
IMPULSE_FENCE = 1.5
#: [g] the smallest interquartile range the fence uses: a series that is flat for most of
#: its time (free flight at a_b = 0) still keeps what is of the order of the weight (1 g
#: while resting on the wall) and loses only the impacts
MIN_SPREAD = 1.0


#: [g] the main a_b axis always shows at least this range: a pull of -0.1 g and the weight
AB_ALWAYS = (-0.25, 1.0)


def robust_limits(*series, fence: float = IMPULSE_FENCE, min_spread: float = MIN_SPREAD,
                  always: tuple[float, float] = AB_ALWAYS) -> tuple[float, float]:
    """y-limits of the non-impulsive part of ``series`` (arrays of a_b [g]): the range of the
    samples inside Tukey's fence (quartiles -/+ ``fence`` interquartile ranges, the range
    at least ``min_spread``), widened to include ``always`` and padded by 8 %."""
    y = np.concatenate([np.asarray(s, float).ravel() for s in series])
    y = y[np.isfinite(y)]
    if y.size == 0:
        return always
    q25, q75 = np.percentile(y, [25, 75])
    w = max(q75 - q25, min_spread)
    kept = y[(y >= q25 - fence * w) & (y <= q75 + fence * w)]
    lo, hi = min(float(kept.min()), always[0]), max(float(kept.max()), always[1])
    pad = 0.08 * (hi - lo)
    return lo - pad, hi + pad


def mark_clipped(ax, x, y, lo: float, hi: float, color=None, label_prefix: str = "") -> int:
    """Triangles at the edge of [lo, hi] where ``y`` leaves it, one legend entry naming the
    extreme values; returns the number of clipped samples."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    above, below = y > hi, y < lo
    n = int(above.sum() + below.sum())
    if n == 0:
        return 0
    ext = []
    if above.any():
        ext.append(f"up to {np.nanmax(y):+.3g} g")
    if below.any():
        ext.append(f"down to {np.nanmin(y):+.3g} g")
    label = f"{label_prefix}off the axis: " + ", ".join(ext)
    if above.any():
        ax.plot(x[above], np.full(above.sum(), hi), "^", color=color, ms=5, clip_on=False, label=label)
        label = None
    if below.any():
        ax.plot(x[below], np.full(below.sum(), lo), "v", color=color, ms=5, clip_on=False, label=label)
    return n


def ab_panels(fig, series, x_label: str, summary: dict | None = None, xlim=None):
    """The a_b figure body: a small full-range axis on top, the main axis below fitted to the
    non-impulsive part (``robust_limits``) with the clipped samples marked, the a_b = 0 line,
    the minimum of the visible a_b, and take-off / landing lines from ``summary`` (none
    where the summary has none: a NaN take-off draws no line). ``series``: (x, y, label,
    plot kwargs) per line. Returns (full-range axis, main axis)."""
    full, ax = fig.subplots(2, 1, sharex=True, gridspec_kw=dict(height_ratios=[1, 2.6]))
    lo, hi = robust_limits(*(s[1] for s in series))
    for i, (x, y, label, kw) in enumerate(series):
        line, = ax.plot(x, y, label=label, **kw)
        full.plot(x, y, color=line.get_color(), lw=0.8)
        mark_clipped(ax, x, y, lo, hi, color=line.get_color())
    ax.set_ylim(lo, hi)
    ax.axhline(0.0, color="k", lw=0.6, label="$a_b$ = 0: free flight (below: tension)")
    full.axhline(0.0, color="k", lw=0.5)
    x0, y0 = np.asarray(series[0][0], float), np.asarray(series[0][1], float)
    vis = np.isfinite(y0) & (y0 >= lo) & (y0 <= hi)
    if vis.any() and np.nanmin(y0[vis]) < 0:
        k = np.flatnonzero(vis)[np.argmin(y0[vis])]
        ax.plot([x0[k]], [y0[k]], "o", mfc="none", color="C3", ms=7,
                label=f"minimum on this axis: {y0[k]:+.3f} g")
    if summary:
        mark_events(ax, summary.get("takeoff_phase"), summary.get("landing_phase"), color="0.35",
                    label="take-off / landing")
        mark_events(full, summary.get("takeoff_phase"), summary.get("landing_phase"), color="0.35")
    if xlim is not None:
        ax.set_xlim(*xlim)
    full.set_ylabel("$a_b$ [g]")
    full.set_title("full range", fontsize=9, loc="left")
    ax.set_ylabel("$a_b$ [g], impulses clipped")
    ax.set_xlabel(x_label)
    ax.grid(alpha=0.25)
    add_legend(ax, loc="best")
    return full, ax


# --------------------------------------------------------------------------- vibrated flux

#: [D] height above the plate of the line of the vibrated flux figure (the plate region of
#: granflow.compare's plate-emptying figure)
PLATE_LINE_DIAMETERS = 1.0


def number_below(ds, height_mm: float) -> np.ndarray:
    """Number of balls below ``height_mm`` in the plate frame, per time: the integral of nu
    over the cells (their overlap with [0, height]) times the cell width over the area of a
    ball (pi D^2 / 4)."""
    z = ds.z.values
    dz = float(np.median(np.diff(z))) if z.size > 1 else 1.0
    w = np.clip(np.minimum(z + dz / 2, height_mm) - np.maximum(z - dz / 2, 0.0), 0.0, None)
    D = float(ds.attrs["diameter_mm"])
    area = float(ds.attrs["cell_width_mm"]) / (np.pi * D * D / 4)
    return np.nansum(ds.nu.values * w[None, :], axis=1) * area


def plate_flux(ds, height_mm: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(phase, number below the line, upward number flux through it [1/s]) over one cycle:
    the flux is -d/dt of the number below (mass conservation), positive as the layer leaves."""
    cyc = one_cycle(ds)
    o = np.argsort(cyc.phase.values, kind="stable")
    ph = cyc.phase.values[o]
    n = number_below(cyc, height_mm)[o]
    t = ph / float(ds.attrs["frequency"])
    return ph, n, -np.gradient(n, t)


def _run_label(ds) -> str:
    return f"{ds.attrs.get('source', 'continuum')} {ds.attrs.get('bc', '')}".strip()


def spacetime_figure_run(ds, flux_height: float | None = None):
    """The space-time figure of one run: vibrated continuum runs get all cycles (lab frame)
    and the last cycle (plate frame), the others one panel."""
    plt = pyplot()
    vib = _is_vibrated(ds)
    two = vib and ds.attrs.get("source") != "particles"
    fig, axes = plt.subplots(1, 2 if two else 1, figsize=(11.5 if two else 6.8, 4.3), squeeze=False,
                             constrained_layout=True)
    label = _run_label(ds)
    if two:
        m = spacetime(ds, axes[0, 0], frame="lab", title=f"{label}: all cycles (lab frame)", use_phase=False)
        spacetime(one_cycle(ds), axes[0, 1], frame="boundary", title="last cycle, plate frame",
                  use_phase=True, flux_height=flux_height)
    else:
        m = spacetime(one_cycle(ds) if vib else ds, axes[0, 0], frame="boundary" if vib else None,
                      title=label, use_phase=vib or None, flux_height=flux_height)
    fig.colorbar(m, ax=axes.ravel().tolist(), label=r"$\nu$", pad=0.01, fraction=0.04)
    return fig


def ab_figure_run(ds, summary: dict | None = None):
    """a_b of one run (vibrated: one cycle against phase; free fall: against time, with the
    centre-of-mass check of a continuum run)."""
    plt = pyplot()
    fig = plt.figure(figsize=(7.5, 5.6), constrained_layout=True)
    label = _run_label(ds)
    name = "a_b" if "a_b" in ds else "a_b_cm"
    if _is_vibrated(ds):
        x, y = cycle_series(ds, name)
        ab_panels(fig, [(x, y, f"{label}: {name}", dict(lw=1.4))], "phase of the drive cycle",
                  summary, xlim=(0, 1))
    else:
        t = ds.time.values
        series = [(t, ds[name].values, f"{label}: {name}", dict(lw=1.4))]
        if name == "a_b" and "a_b_cm" in ds:
            series.append((t, ds.a_b_cm.values, "from the centre of mass (a_b_cm)", dict(lw=0.8, alpha=0.7)))
        ab_panels(fig, series, "time since release [s]", None, xlim=(float(t[0]), float(t[-1])))
    fig.suptitle(f"{label}: force of the {'plate' if _is_vibrated(ds) else 'lid'} on the grains per unit mass",
                 fontsize=10)
    return fig


def flux_figure_run(ds, summary: dict | None = None, height_mm: float | None = None):
    """Free fall: the number flux through the flux line from just before the release on (the
    axes fit that window), with t50 and t90 of ``summary``. Vibrated: the upward number flux
    through a line ``height_mm`` above the plate over one cycle (from the number below it),
    and that number, with take-off and landing of ``summary``."""
    plt = pyplot()
    label = _run_label(ds)
    if _is_vibrated(ds):
        fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7.5, 5.6), sharex=True, constrained_layout=True,
                                      gridspec_kw=dict(height_ratios=[3, 2]))
        ph, n, j = plate_flux(ds, height_mm)
        ax.plot(ph, j, lw=1.4, label=f"{label}: upward number flux")
        ax.axhline(0.0, color="k", lw=0.6, label="zero flux")
        ax2.plot(ph, n, lw=1.4, color="C2", label="balls below the line")
        if summary:
            for a in (ax, ax2):
                mark_events(a, summary.get("takeoff_phase"), summary.get("landing_phase"), color="0.35",
                            label="take-off / landing")
        ax.set_ylabel("flux [balls/s]")
        ax.set_title(f"{label}: flux through the line {height_mm:.3g} mm above the plate (last cycle)", fontsize=10)
        ax2.set_ylabel("balls below the line")
        ax2.set_xlabel("phase of the drive cycle")
        ax2.set_xlim(0, 1)
        ax2.set_ylim(bottom=0)
        add_legend(ax, loc="best")
        add_legend(ax2, loc="best")
        return fig
    fig, ax = plt.subplots(figsize=(7.5, 4.2), constrained_layout=True)
    t = ds.time.values
    lo, hi = max(-0.01, float(t[0])), float(t[-1])
    d = ds.sel(time=slice(lo, hi))  # only the window shown, so that the y axis fits it
    flux_series(d, ax, label=f"{label}: flux through the flux line", lw=1.4)
    if summary:
        for k, ls in (("t50", "--"), ("t90", ":")):
            v = summary.get(k)
            if v is not None and np.isfinite(v):
                ax.axvline(v, color="0.35", ls=ls, lw=1.0, label=f"{k}: {1e3 * v:.1f} ms")
    ax.set_xlim(lo, hi)
    ax.set_title(f"{label}: number flux through the flux line (downward positive)", fontsize=10)
    add_legend(ax, loc="best")
    return fig


def plot_run(ds, out_dir: str | Path, stem: str = "run", summary: dict | None = None) -> list[Path]:
    """The standard figures of one run or fields file: space-time nu, a_b, and flux (free
    fall: through the flux line; vibrated: through a line ``PLATE_LINE_DIAMETERS`` D above
    the plate). ``summary``: ``granflow.analysis.summarize`` of ``ds`` (take-off, landing,
    t50, t90 lines); None draws none."""
    plt = pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    h = PLATE_LINE_DIAMETERS * float(ds.attrs.get("diameter_mm", 3.175)) if _is_vibrated(ds) else None
    figs = [("spacetime", spacetime_figure_run(ds, flux_height=h)), ("a_b", ab_figure_run(ds, summary))]
    if "flux" in ds or _is_vibrated(ds):
        figs.append(("flux", flux_figure_run(ds, summary, height_mm=h)))
    paths = []
    for name, fig in figs:
        p = out / f"{stem}-{name}.png"
        write_figure(fig, p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


def plot_file(path: str | Path, out_dir: str | Path | None = None, summarize=None) -> list[Path]:
    """``granflow plot``: figures of a run/fields file, or of a sweep's combined file.
    ``summarize``: ``granflow.analysis.summarize`` (the caller passes it: plotting and
    analysis are independent modules of one layer); its take-off, landing, t50 and t90 are
    drawn."""
    import xarray as xr

    from .errors import InputError

    path = Path(path)
    try:
        ds = labels_as_index(xr.load_dataset(path, engine="h5netcdf"))
    except FileNotFoundError:
        raise InputError(f"file '{path}' not found") from None
    except (OSError, ValueError) as exc:
        raise InputError(f"file '{path}' is not a readable NetCDF file ({exc})") from None
    out = Path(out_dir) if out_dir is not None else path.parent
    if ds.attrs.get("kind") == "sweep":
        return plot_sweep(ds, out, path.stem)
    if "nu" not in ds:
        raise InputError(f"file '{path}' has no variable 'nu': not a granflow run or fields file")
    return plot_run(ds, out, path.stem, summary=summarize(ds) if summarize is not None else None)


# --------------------------------------------------------------------------- sweeps
# Figures of a sweep's combined file (``granflow plot DIR/sweep.nc``).

SWEEP_GAMMA = "vibration.gamma"


def _sweep_reference(ds, gammas: np.ndarray) -> np.ndarray | None:
    """Completely inelastic bouncing-ball flight fraction for the sweep's drive (the base
    config's frequency, sampling and smoothing; Gamma from the axis)."""
    from .config import RunConfig
    from .observables import bouncing_ball_flight
    from .drive import drive_from_config

    try:
        base = RunConfig.model_validate_json(ds.attrs["base_config"])
    except Exception:  # noqa: BLE001 - no base config: no reference curve
        return None
    if base.scenario != "vibrated" or base.vibration.trajectory_csv:
        return None
    out = []
    for g in gammas:
        cfg = base.model_copy(deep=True)
        cfg.vibration.gamma = float(g)
        drive = drive_from_config(cfg)
        out.append(bouncing_ball_flight(float(g), drive, cfg.vibration.frequency,
                                        g=cfg.cell.g)["flight_fraction"])
    return np.asarray(out)


def plot_sweep(ds, out_dir: str | Path, stem: str) -> list[Path]:
    """Flight fraction vs Gamma per combination of the other swept keys (+ the completely
    inelastic bouncing ball); without a Gamma axis, each summary vs the first swept key."""
    plt = pyplot()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    dims = json.loads(ds.attrs.get("swept_keys", "[]")) or list(ds.flight_fraction.dims)
    x = SWEEP_GAMMA if SWEEP_GAMMA in dims else next((d for d in dims if ds[d].dtype.kind in "iuf"), dims[0])
    others = [d for d in dims if d != x]
    var = "flight_fraction"
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    xs = ds[x].values
    combos = list(itertools.product(*(range(ds.sizes[d]) for d in others))) if others else [()]
    styles = itertools.cycle(["o-", "s--", "^-.", "v:", "D-", "x--"])
    for c in combos[:12]:
        sel = {d: i for d, i in zip(others, c)}
        y = ds[var].isel(sel).values
        label = ", ".join(f"{d.split('.')[-1]}={ds[d].values[i]}" for d, i in sel.items()) or var
        ax.plot(xs, y, next(styles), label=label)
    if x == SWEEP_GAMMA:
        gg = np.linspace(float(np.min(xs)), float(np.max(xs)), 25) if len(xs) > 1 else xs
        ref = _sweep_reference(ds, gg)
        if ref is not None:
            ax.plot(gg, ref, "k-", lw=1.0, alpha=0.7, label="inelastic bouncing ball")
        ax.set_xlabel(r"$\Gamma$")
    else:
        ax.set_xlabel(x)
    ax.set_ylabel("flight fraction of the cycle")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"sweep: flight fraction vs {'Γ' if x == SWEEP_GAMMA else x}")
    fig.tight_layout()
    path = out_dir / f"{stem}-flight-fraction.png"
    write_figure(fig, path, dpi=130)
    plt.close(fig)
    return [path]


# --------------------------------------------------------------------------- paper figures
# Building blocks of the reproduce figures (granflow.compare.figures composes them).


def mark_events(ax, takeoff: float, landing: float, color=None, ls: str = ":", label: str | None = None):
    """Vertical lines at a take-off and a landing phase (skips NaN; landing wraps into [0, 1))."""
    drawn = False
    for x in (takeoff, landing):
        if x is not None and np.isfinite(x):
            ax.axvline(float(x) % 1.0 if x > 1.0 else float(x), color=color, ls=ls, lw=1.0,
                       label=None if drawn else label)
            drawn = True


def one_cycle(ds):
    """One drive cycle with ``phase`` in [0, 1]: a phase-binned particle field as it is, a
    continuum run's last cycle with its phase measured from the start of that cycle."""
    if ds.attrs.get("source") == "particles" and "phase" in ds.coords:
        return ds
    cyc = last_cycle(ds)
    f = float(ds.attrs["frequency"])
    t = cyc.time.values
    return cyc.assign_coords(phase=("time", (t - np.floor(t[0] * f + 1e-9) / f) * f))


def cycle_series(ds, name: str):
    """(phase in [0, 1], values) of one cycle: a phase-binned particle field or the
    continuum's last cycle (phase measured from the start of that cycle), sorted by phase."""
    ds = one_cycle(ds)
    x = ds.phase.values
    y = ds[name].values
    o = np.argsort(x, kind="stable")
    return x[o], y[o]


def plate_cycles(ax, traces, frequency: float, drive=None, diameter: float | None = None,
                 max_cycles: int | None = None, skip_cycles: int = 0):
    """Plate position of many cycles overlaid against the phase (the paper's plate figure).

    ``traces``: (time [s], z_plate [mm]) per run; each is cut into drive cycles (the first
    ``skip_cycles`` of each run left out). ``drive``: a PlateDrive whose true and sampled
    positions are drawn over one cycle. ``diameter``: draws a horizontal line of one ball
    diameter, at the height of one diameter. Returns the number of cycles drawn.
    """
    n = 0
    for t, z in traces:
        k = np.floor(t * frequency + 1e-9).astype(int)
        for c in np.unique(k):
            if c < skip_cycles:
                continue
            m = k == c
            if m.sum() < 3:
                continue
            if max_cycles is not None and n >= max_cycles:
                break
            ax.plot(t[m] * frequency - c, z[m], color="0.3", lw=0.5, alpha=0.35,
                    label="DEM plate, all cycles" if n == 0 else None)
            n += 1
    if drive is not None:
        ph = np.linspace(0.0, 1.0, 801)
        ax.plot(ph, drive.true_position(ph / frequency), color="C3", lw=1.2, ls="--", label="drive (true)")
    if diameter is not None:
        ax.hlines(diameter, 0.62, 0.98, color="C0", lw=2.5, label=f"one ball diameter ({diameter:g} mm)")
    ax.set_xlabel("phase of the drive cycle")
    ax.set_ylabel("plate position $z_p$ [mm]")
    ax.set_xlim(0, 1)
    return n
