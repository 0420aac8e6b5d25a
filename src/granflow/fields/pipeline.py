"""Tracks -> nu(z, t), flux, a_b: the analysis pipeline of SPEC §7-§8.

One repeat is reduced to additive per-bin sums (:func:`repeat_sums`); repeats combine by
adding (:func:`combine`), so they run in parallel processes. Per frame:

1. modified Voronoi raster (:func:`~granflow.fields.voronoi.raster_frame`), mask M = F ∩ container;
2. mask-preserving 2 D top-hat average (:func:`~granflow.fields.average.masked_average`);
3. horizontal average over the cell width (linear, so it commutes with the bin mean);

then bin means over frames and repeats: vibrated by drive phase, free fall by time since
release. Frames: free fall in the lab frame (z from the floor, attr ``frame="lab"``);
vibrated in the plate frame (z from the boundary max(0, z_plate), ``frame="boundary"``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Callable

import numpy as np
import pandas as pd

from ..atomic import CF_CONVENTIONS
from ..observables import flight_events
from ..units import G_SI, variable_attrs
from . import average as avg
from .io import Repeat
from .kinematics import a_b_from_cm, a_b_from_forces, line_crossings, track_velocities
from .voronoi import PixelGrid, close_pairs, raster_frame


@dataclass
class Settings:
    """Analysis parameters (defaults: the paper's; see ``granflow.config.Analysis``)."""

    pixels_per_diameter: int = 20
    average_diameters: float = 2.0  # D, width of the top-hat
    phase_bins: int = 40
    time_bin: float | None = None  # s; None: one frame
    smoothing: float = 5e-3  # s, top-hat for a_b
    takeoff_threshold: float = 0.05  # g
    landing_threshold: float = 0.25  # g
    flux_line_depth: float = 5.0  # D below the lid
    keep_2d: bool = False
    g: float = G_SI  # m/s^2

    @classmethod
    def from_config(cls, cfg, **kw) -> "Settings":
        a = cfg.analysis
        return cls(a.pixels_per_diameter, a.average_diameters, a.phase_bins, kw.pop("time_bin", None),
                   a.smoothing, a.takeoff_threshold, a.landing_threshold,
                   cfg.freefall.flux_line_depth, g=cfg.cell.g, **kw)


def _grid(meta, s: Settings) -> PixelGrid:
    return PixelGrid.covering(meta.cell_width, meta.cell_height, meta.diameter / s.pixels_per_diameter)


def _frame_bins(rep: Repeat, s: Settings):
    """(bin index per frame, number of bins, first bin k0, frame interval dt)."""
    t = rep.frames["time"].to_numpy(float)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1.0 / rep.meta.frame_rate
    if rep.meta.scenario == "vibrated":
        return avg.phase_bin(t, rep.meta.frequency, s.phase_bins), s.phase_bins, 0, dt
    k = avg.time_bin(t, s.time_bin or 1.0 / rep.meta.frame_rate)
    k0 = int(k.min())
    return k - k0, int(k.max()) - k0 + 1, k0, dt


def _cm_series(rep: Repeat) -> tuple[np.ndarray, np.ndarray]:
    """Uniformly resampled lab-frame z_cm [mm] on consecutive frames, and those frames.

    Frames with fewer particles than the most common count (dropped rows) are left out
    and filled by linear interpolation, so a missing ball does not fake an acceleration.
    """
    g = rep.tracks.groupby("frame")["z"]
    n = g.size()
    zc = g.mean()
    full = n == n.mode().iloc[0]
    frames = np.arange(int(n.index.min()), int(n.index.max()) + 1)
    z = np.interp(frames, zc.index[full].to_numpy(float), zc[full].to_numpy(float))
    return frames, z


def repeat_sums(rep: Repeat, s: Settings, progress: Callable[[int], None] | None = None) -> dict:
    """Reduce one repeat to per-bin sums (see module doc). Pure given the inputs."""
    meta = rep.meta
    D = meta.diameter
    grid = _grid(meta, s)
    size = avg.kernel_size(s.average_diameters * D, grid.h)
    vib = meta.scenario == "vibrated"
    ft = rep.frames
    b, nb, k0, dt = _frame_bins(rep, s)
    zb = np.maximum(ft["z_plate"].to_numpy(float), 0.0) if vib else np.zeros(len(ft))
    # free fall: the plunger (if recorded) is the container's lower edge, lab frame kept
    zlow = (np.maximum(np.nan_to_num(ft["z_plate"].to_numpy(float), nan=0.0), 0.0)
            if (not vib and "z_plate" in ft) else np.zeros(len(ft)))

    tr = rep.tracks
    fr = tr["frame"].to_numpy()
    bounds = np.searchsorted(fr, ft.index.to_numpy())
    bounds = np.r_[bounds, len(fr)]
    xs, zs = tr["x"].to_numpy(float), tr["z"].to_numpy(float)

    nu_sum = np.zeros((nb, grid.nz))
    nu2d = np.zeros((nb, grid.nz, grid.nx), np.float32) if s.keep_2d else None
    scratch: dict = {}
    for f in range(len(ft)):
        sl = slice(bounds[f], bounds[f + 1])
        pts = np.column_stack([xs[sl], zs[sl] - zb[f]])
        container = (0.0, meta.cell_width, zlow[f], meta.cell_height - zb[f])
        nu, label, _ = raster_frame(pts, D, grid, container, close_pairs(pts, D), scratch)
        sm = avg.masked_average(nu, label >= 0, size)
        nu_sum[b[f]] += avg.horizontal_average(sm, grid.h, meta.cell_width)
        if nu2d is not None:
            nu2d[b[f]] += sm
        if progress is not None:
            progress(1)
    counts = np.bincount(b, minlength=nb).astype(float)

    out = dict(scenario=meta.scenario, nb=nb, k0=k0, dt=dt, counts=counts, nu=nu_sum, nu2d=nu2d,
               grid=asdict(grid), source=rep.source, n_frames=len(ft),
               n_particles=int(tr["particle"].nunique()), dropped=dict(rep.dropped))

    # flux through the flux line (in the dataset's frame)
    z_line = meta.cell_height - s.flux_line_depth * D
    tof = ft["time"]
    if vib:
        tr = tr.assign(zrel=tr["z"].to_numpy() - tr["frame"].map(pd.Series(zb, index=ft.index)).to_numpy())
        tc, sign = line_crossings(tr, tof, z_line, "zrel")
        cb = avg.phase_bin(tc, meta.frequency, nb)
    else:
        tc, sign = line_crossings(tr, tof, z_line)
        cb = avg.time_bin(tc, s.time_bin or 1.0 / meta.frame_rate) - k0
    ok = (cb >= 0) & (cb < nb)
    out["crossings"] = np.bincount(cb[ok], weights=sign[ok], minlength=nb)
    out["flux_line_z"] = z_line

    # a_b from the centre of mass (lab frame), per frame, then binned
    normal = 1.0 if vib else -1.0
    frames_u, zcm = _cm_series(rep)
    abcm_u = a_b_from_cm(zcm, dt, normal, s.smoothing, s.g)
    abcm = np.interp(ft.index.to_numpy(float), frames_u.astype(float), abcm_u)
    out["a_b_cm"] = np.bincount(b, weights=abcm, minlength=nb)

    ab = None
    mass = meta.extra.get("ball_mass", meta.extra.get("ball_mass_kg"))
    cols = ["fz_plate", "fz_floor"] if vib else ["fz_lid"]
    have = [c for c in cols if c in ft and np.isfinite(ft[c].to_numpy(float)).any()]
    if mass and (("fz_plate" in have) if vib else have):
        fz = sum(np.nan_to_num(ft[c].to_numpy(float)) for c in have)
        ab = a_b_from_forces(fz, out["n_particles"] * float(mass), normal, s.g)
        out["a_b"] = np.bincount(b, weights=ab, minlength=nb)
    if vib:
        out["z_plate"] = np.bincount(b, weights=zb, minlength=nb)
        t = ft["time"].to_numpy(float)
        if ab is not None:
            ev = flight_events(t, ab, 1.0 / meta.frequency, s.smoothing, s.takeoff_threshold,
                               s.landing_threshold)
            out["events_source"] = "wall force"
        else:  # a_b_cm is already smoothed
            ev = flight_events(t, abcm, 1.0 / meta.frequency, 0.0, s.takeoff_threshold,
                               s.landing_threshold)
            out["events_source"] = "centre of mass"
        out["events"] = ev
    return out


def combine(parts: list[dict], s: Settings, meta) -> "xarray.Dataset":  # noqa: F821
    """Add the repeats' sums and build the output Dataset (contract: docs/analysis.md)."""
    import xarray as xr

    vib = meta.scenario == "vibrated"
    grid = PixelGrid(**parts[0]["grid"])
    if vib:
        nb, k0 = s.phase_bins, 0
    else:
        k0 = min(p["k0"] for p in parts)
        nb = max(p["k0"] + p["nb"] for p in parts) - k0

    def total(key, shape_tail=()):
        acc = None
        for p in parts:
            if p.get(key) is None:
                return None
            off = p["k0"] - k0
            if acc is None:
                acc = np.zeros((nb,) + tuple(shape_tail), p[key].dtype if key == "nu2d" else float)
            acc[off:off + p["nb"]] += p[key]
        return acc

    counts = total("counts")
    nu = avg.safe_divide(total("nu", (grid.nz,)), counts)
    dt = float(np.median([p["dt"] for p in parts]))
    with np.errstate(invalid="ignore", divide="ignore"):
        flux = np.where(counts > 0, total("crossings") / (counts * dt), np.nan)
    if vib:
        phase, time = avg.phase_bin_centres(nb, meta.frequency)
    else:
        tb = s.time_bin or 1.0 / meta.frame_rate
        time = (np.arange(nb) + k0) * tb

    gd = dict(g=float(s.g), diameter_mm=float(meta.diameter))  # a_b is in units of this g

    def var(dims, data, units, long_name, **extra):
        return (dims, data, variable_attrs(units, long_name, **extra))

    data = {
        "nu": var(("time", "z"), nu, "1", "horizontally averaged volume fraction"),
        "flux": var(("time",), flux, "1/s",
                    "number flux through the flux line, whole cell, downward positive"),
        "a_b_cm": var(("time",), avg.safe_divide(total("a_b_cm"), counts), "g",
                      "reference-wall acceleration of the grains from the centre of mass", **gd),
        "n_samples": var(("time",), counts.astype(np.int64), "1", "frames averaged in the bin"),
    }
    ab = total("a_b")
    if ab is not None:
        data["a_b"] = var(("time",), avg.safe_divide(ab, counts), "g",
                          "reference-wall force on the grains per unit weight, along its inward normal", **gd)
    if vib:
        data["z_plate"] = var(("time",), avg.safe_divide(total("z_plate"), counts), "mm",
                              "boundary (plate) position, lab frame")
    n2 = total("nu2d", (grid.nz, grid.nx))
    coords = {
        "time": ("time", time, dict(units="s", axis="T", long_name=(
            "time within the drive cycle (bin centre)" if vib else "time since release"))),
        "z": ("z", grid.z, dict(units="mm", axis="Z", positive="up", long_name=(
            "height above the plate" if vib else "height above the container floor"))),
    }
    if n2 is not None:
        data["nu2d"] = var(("time", "z", "x"), avg.safe_divide(n2, counts).astype(np.float32), "1",
                           "mask-preserving averaged volume fraction")
        coords["x"] = ("x", grid.x, dict(units="mm", axis="X", long_name="distance from the left wall"))
    if vib:
        coords["phase"] = ("time", phase, dict(units="1", long_name="drive phase (0: plunger emerges)"))
        evs = []
        for r, p in enumerate(parts):
            ev = p.get("events")
            if ev is not None and len(ev):
                evs.append(ev.assign(repeat=r))
        if evs:
            ev = pd.concat(evs, ignore_index=True)
            for c, ln in (("takeoff_phase", "take-off phase"), ("landing_phase", "landing phase"),
                          ("flight_fraction", "flight time per period")):
                data[c] = var(("cycle",), ev[c].to_numpy(float), "1", ln,
                              source=parts[0].get("events_source", ""))
            coords["cycle"] = ("cycle", np.arange(len(ev)), dict(units="1", long_name="cycle (all repeats)"))
            coords["repeat"] = ("cycle", ev["repeat"].to_numpy(), dict(units="1", long_name="repeat index"))
            coords["cycle_in_repeat"] = ("cycle", ev["cycle"].to_numpy(np.int64),
                                         dict(units="1", long_name="drive cycle within the repeat"))
    ds = xr.Dataset(data, coords=coords)
    dropped: dict[str, int] = {}
    for p in parts:
        for k, v in p["dropped"].items():
            dropped[k] = dropped.get(k, 0) + v
    from .. import __version__ as version  # noqa: PLC0415
    ds.attrs = dict(
        title=f"granflow particle fields: {meta.scenario}",
        history=f"granflow {version}: modified-Voronoi fields of {len(parts)} track file(s)",
        scenario=meta.scenario, source="particles", frame="boundary" if vib else "lab",
        n_repeats=len(parts), n_frames=int(sum(p["n_frames"] for p in parts)),
        n_particles=int(parts[0]["n_particles"]), diameter_mm=float(meta.diameter),
        cell_width_mm=float(meta.cell_width), cell_height_mm=float(meta.cell_height),
        flux_line_z=float(parts[0]["flux_line_z"]), flux_line_z_units="mm",
        pixel_size_mm=float(grid.h), average_kernel=f"square top-hat {s.average_diameters:g} D",
        frame_rate=float(meta.frame_rate), granflow_version=str(version),
        dropped_rows=", ".join(f"{k}: {v}" for k, v in dropped.items()) or "none",
        Conventions=CF_CONVENTIONS,
    )
    if vib:
        ds.attrs.update(frequency=float(meta.frequency), phase_bins=int(nb))
        if meta.gamma is not None:
            ds.attrs["gamma"] = float(meta.gamma)
    else:
        ds.attrs["time_bin"] = float(s.time_bin or 1.0 / meta.frame_rate)
    return ds


def fields_from_repeats(repeats: list[Repeat], s: Settings | None = None,
                        progress: Callable[[int], None] | None = None):
    """In-memory pipeline over validated repeats (same metadata) -> Dataset."""
    s = s or Settings()
    if not repeats:
        from ..errors import InputError
        raise InputError("no tracks given")
    parts = [repeat_sums(with_velocities(r), s, progress) for r in repeats]
    return combine(parts, s, repeats[0].meta)


def with_velocities(rep: Repeat) -> Repeat:
    """The repeat with ``vx``, ``vz`` from finite differences where they are missing."""
    if "vx" in rep.tracks and "vz" in rep.tracks:
        return rep
    rep.tracks = track_velocities(rep.tracks, rep.frames["time"])
    return rep
