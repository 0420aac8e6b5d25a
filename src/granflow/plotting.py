"""Figures from run datasets (continuum and particles alike: same names, dims, units).

Plain functions: each takes datasets and a matplotlib Axes (or makes a figure) and draws.
``plot_run(ds, out_dir)`` writes the standard PNGs of one run (``granflow plot``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

NU_MAX = 0.85


def _mpl():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def last_cycle(ds):
    """The last full drive cycle of a vibrated run (all of a phase-binned dataset)."""
    if "frequency" not in ds.attrs or ds.attrs.get("source") == "particles":
        return ds
    f = float(ds.attrs["frequency"])
    t = ds.time.values
    t_end = t[-1]
    start = np.floor(t_end * f + 1e-9) / f - 1.0 / f
    sel = (t >= start - 1e-9) & (t <= start + 1.0 / f + 1e-9)
    return ds.isel(time=np.nonzero(sel)[0])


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
    plt = _mpl()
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
    fig.savefig(p, dpi=110)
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
    fig.savefig(p, dpi=110)
    plt.close(fig)
    paths.append(p)
    if not vib and "flux" in ds:
        fig, ax = plt.subplots(figsize=(7, 4))
        flux_series(ds, ax, label=label)
        ax.set_xlim(-0.01, float(ds.time.values[-1]))
        p = out / f"{stem}-flux.png"
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


def plot_file(path: str | Path, out_dir: str | Path | None = None) -> list[Path]:
    """``granflow plot``: figures of a run/fields file, or of a sweep's combined file."""
    import xarray as xr

    from .errors import InputError

    path = Path(path)
    try:
        ds = xr.load_dataset(path, engine="h5netcdf")
    except FileNotFoundError:
        raise InputError(f"file '{path}' not found") from None
    except (OSError, ValueError) as exc:
        raise InputError(f"file '{path}' is not a readable NetCDF file ({exc})") from None
    out = Path(out_dir) if out_dir is not None else path.parent
    if ds.attrs.get("kind") == "sweep":
        from .sweep.plots import plot_sweep

        return plot_sweep(ds, out, path.stem)
    if "nu" not in ds:
        raise InputError(f"file '{path}' has no variable 'nu': not a granflow run or fields file")
    return plot_run(ds, out, path.stem)
