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


def spacetime(ds, ax, frame: str | None = None, vmax: float = NU_MAX, title: str | None = None,
              use_phase: bool | None = None):
    """Space-time plot of nu(z, t). Vibrated runs: ``frame='lab'`` shifts by z_plate and
    draws the plate; ``frame='boundary'`` (default) plots height above the plate."""
    t = ds.time.values
    z = ds.z.values
    nu = ds.nu.values
    xlab = "time [s]"
    if use_phase is None:
        use_phase = "phase" in ds.coords and ds.attrs.get("scenario") == "vibrated"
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
    if frame == "lab" and "z_plate" in ds:
        zp = ds.z_plate.values
        if use_phase and ds.attrs.get("source") == "particles":
            zp = zp[np.argsort(ds.phase.values, kind="stable")]
        Z = z[None, :] + zp[:, None]
        X = np.broadcast_to(x[:, None], Z.shape)
        m = ax.pcolormesh(X, Z, nu, vmin=0, vmax=vmax, cmap="viridis", shading="gouraud")
        ax.plot(x, zp, color="w", lw=1.5, label="plate")
        ax.set_ylabel("z (lab) [mm]")
    else:
        m = ax.pcolormesh(x, z, nu.T, vmin=0, vmax=vmax, cmap="viridis", shading="nearest")
        ax.set_ylabel("z above the plate [mm]" if ds.attrs.get("frame") == "boundary" else "z [mm]")
        if ds.attrs.get("frame") == "boundary":
            ax.axhline(0.0, color="w", lw=2)
    if "cell_height_mm" in ds.attrs and ds.attrs.get("scenario") == "freefall":
        ax.axhline(float(ds.attrs["cell_height_mm"]), color="r", lw=2, label="lid")
    if "flux_line_z" in ds.attrs:
        ax.axhline(float(ds.attrs["flux_line_z"]), color="w", ls="--", lw=1, label="flux line")
    ax.set_xlabel(xlab)
    if title:
        ax.set_title(title)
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


def plot_run(ds, out_dir: str | Path, stem: str = "run") -> list[Path]:
    """The standard figures of one run: space-time nu, a_b, and flux (free fall)."""
    plt = pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    vib = ds.attrs.get("scenario") == "vibrated"
    label = f"{ds.attrs.get('source', 'continuum')} {ds.attrs.get('bc', '')}".strip()
    fig, axes = plt.subplots(1, 2 if vib and ds.attrs.get("source") != "particles" else 1,
                             figsize=(12 if vib else 7, 4.5), squeeze=False)
    if vib and ds.attrs.get("source") != "particles":
        m = spacetime(ds, axes[0, 0], frame="lab", title=f"{label}: all cycles (lab frame)", use_phase=False)
        spacetime(last_cycle(ds), axes[0, 1], frame="boundary", title="last cycle, plate frame")
    else:
        m = spacetime(ds, axes[0, 0], frame="boundary" if vib else None, title=label)
    fig.colorbar(m, ax=axes.ravel().tolist(), label=r"$\nu$")
    p = out / f"{stem}-spacetime.png"
    write_figure(fig, p, dpi=110)
    plt.close(fig)
    paths.append(p)
    fig, ax = plt.subplots(figsize=(7, 4))
    if vib:
        ab_series(last_cycle(ds), ax, label=label, use_phase=True)
        for c in ("takeoff_phase", "landing_phase"):
            if c in ds and np.isfinite(ds[c].values[-1]):
                ax.axvline(float(ds[c].values[-1]) % 1.0, color="gray", ls=":")
    else:
        ab_series(ds, ax, label=label)
        if "a_b_cm" in ds:
            ax.plot(ds.time.values, ds.a_b_cm.values, lw=0.8, alpha=0.6, label="from centre of mass")
    ax.legend()
    p = out / f"{stem}-a_b.png"
    fig.tight_layout()
    write_figure(fig, p, dpi=110)
    plt.close(fig)
    paths.append(p)
    if not vib and "flux" in ds:
        fig, ax = plt.subplots(figsize=(7, 4))
        flux_series(ds, ax, label=label)
        ax.set_xlim(-0.01, float(ds.time.values[-1]))
        p = out / f"{stem}-flux.png"
        fig.tight_layout()
        write_figure(fig, p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


def plot_file(path: str | Path, out_dir: str | Path | None = None) -> list[Path]:
    """``granflow plot``: figures of a run/fields file, or of a sweep's combined file."""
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
    return plot_run(ds, out, path.stem)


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
