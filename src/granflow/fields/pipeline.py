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

import json
import math

import numpy as np
import pandas as pd

from ..atomic import CF_CONVENTIONS
from ..observables import Transient, flight_events, transient_cycles
from ..units import G_SI, variable_attrs
from . import average as avg
from .io import Repeat
from .kinematics import a_b_from_cm, a_b_from_forces, line_crossings, track_velocities
from .voronoi import PixelGrid, close_pairs, raster_frame, row_window, sub_grid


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
    transient_min_cycles: int = 4  # vibrated: cycles always dropped
    transient_tolerance: float = 0.5  # D, cycle-to-cycle change of the mean CM height

    @classmethod
    def from_config(cls, cfg, **kw) -> "Settings":
        a = cfg.analysis
        return cls(a.pixels_per_diameter, a.average_diameters, a.phase_bins, kw.pop("time_bin", None),
                   a.smoothing, a.takeoff_threshold, a.landing_threshold,
                   cfg.freefall.flux_line_depth, g=cfg.cell.g,
                   transient_min_cycles=a.transient_min_cycles,
                   transient_tolerance=a.transient_tolerance, **kw)


#: channels of the velocity sums (per bin and z): mass weight, first and second moments
VELOCITY_CHANNELS = ("weight", "vx", "vz", "vx2", "vz2")


def _grid(meta, s: Settings) -> PixelGrid:
    return PixelGrid.covering(meta.cell_width, meta.cell_height, meta.diameter / s.pixels_per_diameter)


def _frame_bins(t: np.ndarray, meta, s: Settings):
    """(bin index per frame, number of bins, first bin k0) of frame times ``t``."""
    if meta.scenario == "vibrated":
        return avg.phase_bin(t, meta.frequency, s.phase_bins), s.phase_bins, 0
    k = avg.time_bin(t, s.time_bin or 1.0 / meta.frame_rate)
    k0 = int(k.min())
    return k - k0, int(k.max()) - k0 + 1, k0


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


def transient_of(rep: Repeat, s: Settings) -> Transient | None:
    """The transient rule (``observables.transient_cycles``) on a vibrated repeat's centre of
    mass; None for free fall. Tolerance ``s.transient_tolerance`` D."""
    if rep.meta.scenario != "vibrated":
        return None
    frames_u, zcm = _cm_series(rep)
    ft = rep.frames
    z = np.interp(ft.index.to_numpy(float), frames_u.astype(float), zcm)
    t = ft["time"].to_numpy(float)
    return transient_cycles(t, z, float(rep.meta.frequency), s.transient_min_cycles,
                            s.transient_tolerance * rep.meta.diameter)


def _events(t, a_b, meta, s: Settings, smoothing: float, first_cycle: int) -> pd.DataFrame:
    ev = flight_events(t, a_b, 1.0 / meta.frequency, smoothing, s.takeoff_threshold, s.landing_threshold)
    return ev[ev.cycle >= first_cycle].reset_index(drop=True)


def repeat_sums(rep: Repeat, s: Settings, progress: Callable[[int], None] | None = None) -> dict:
    """Reduce one repeat to per-bin sums (see module doc). Pure given the inputs.

    Vibrated repeats: the per-frame series (a_b, a_b_cm, events) are computed on the whole
    record, then the first cycles are dropped by the transient rule (:func:`transient_of`)
    before anything is binned or counted.
    """
    meta = rep.meta
    D = meta.diameter
    grid = _grid(meta, s)
    size = avg.kernel_size(s.average_diameters * D, grid.h)
    vib = meta.scenario == "vibrated"
    ft = rep.frames
    t_all = ft["time"].to_numpy(float)
    dt = float(np.median(np.diff(t_all))) if t_all.size > 1 else 1.0 / meta.frame_rate
    zb_all = np.maximum(ft["z_plate"].to_numpy(float), 0.0) if vib else np.zeros(len(ft))
    # free fall: the plunger (if recorded) is the container's lower edge, lab frame kept
    zlow_all = (np.maximum(np.nan_to_num(ft["z_plate"].to_numpy(float), nan=0.0), 0.0)
                if (not vib and "z_plate" in ft) else np.zeros(len(ft)))
    # boundary velocity [mm/s]: vibrated velocities are taken in the plate frame
    vb_all = np.gradient(zb_all, t_all) if (vib and t_all.size > 1) else np.zeros(len(ft))

    # per-frame a_b on the whole record (no edge effects from the transient cut)
    normal = 1.0 if vib else -1.0
    frames_u, zcm = _cm_series(rep)
    abcm_u = a_b_from_cm(zcm, dt, normal, s.smoothing, s.g)
    abcm_all = np.interp(ft.index.to_numpy(float), frames_u.astype(float), abcm_u)
    ab_all = None
    mass = meta.extra.get("ball_mass", meta.extra.get("ball_mass_kg"))
    cols = ["fz_plate", "fz_floor"] if vib else ["fz_lid"]
    have = [c for c in cols if c in ft and np.isfinite(ft[c].to_numpy(float)).any()]
    n_particles = int(rep.tracks["particle"].nunique())
    if mass and (("fz_plate" in have) if vib else have):
        fz = sum(np.nan_to_num(ft[c].to_numpy(float)) for c in have)
        ab_all = a_b_from_forces(fz, n_particles * float(mass), normal, s.g)

    tr_info = transient_of(rep, s)
    if tr_info is not None:
        t_cut = tr_info.dropped / float(meta.frequency)
        keep = t_all >= t_cut - 1e-9
        if keep.sum() < 3:
            from ..errors import InputError
            raise InputError(f"{rep.source}: fewer than 3 frames after the {tr_info.dropped} transient "
                             f"cycle(s) (analysis.transient_min_cycles = {s.transient_min_cycles}; "
                             f"the record has {tr_info.n_cycles} complete cycles)")
    else:
        t_cut, keep = -np.inf, np.ones(len(ft), bool)
    kf = np.nonzero(keep)[0]
    t = t_all[kf]
    zb, zlow, vb = zb_all[kf], zlow_all[kf], vb_all[kf]
    b, nb, k0 = _frame_bins(t, meta, s)

    tr = rep.tracks
    fr = tr["frame"].to_numpy()
    bounds = np.searchsorted(fr, ft.index.to_numpy())
    bounds = np.r_[bounds, len(fr)]
    xs, zs = tr["x"].to_numpy(float), tr["z"].to_numpy(float)
    vxs = tr["vx"].to_numpy(float) if "vx" in tr else np.full(len(tr), np.nan)
    vzs = tr["vz"].to_numpy(float) if "vz" in tr else np.full(len(tr), np.nan)

    nu_sum = np.zeros((nb, grid.nz))
    vel_sum = np.zeros((nb, len(VELOCITY_CHANNELS), grid.nz))
    nu2d = np.zeros((nb, grid.nz, grid.nx), np.float32) if s.keep_2d else None
    vel2d = np.zeros((nb, len(VELOCITY_CHANNELS), grid.nz, grid.nx), np.float32) if s.keep_2d else None
    area0 = 0.25 * math.pi * D * D
    hw = grid.h / meta.cell_width
    scratch: dict = {}
    avg_scratch: dict = {}
    for n_f, f in enumerate(kf):
        sl = slice(bounds[f], bounds[f + 1])
        pz = zs[sl] - zb[n_f]
        pts = np.column_stack([xs[sl], pz])
        if len(pts) == 0:
            continue
        i0, i1 = row_window(grid, float(pz.min()), float(pz.max()), D)
        if i1 <= i0:
            continue
        sub = sub_grid(grid, i0, i1)
        container = (0.0, meta.cell_width, zlow[n_f], meta.cell_height - zb[n_f])
        _, label, area = raster_frame(pts, D, sub, container, close_pairs(pts, D), scratch, fill=False)
        with np.errstate(divide="ignore"):
            nu_c = np.where(area > 0, area0 / np.maximum(area, 1e-300), 0.0)
        vx = vxs[sl]
        vz = vzs[sl] - vb[n_f]
        ok = np.isfinite(vx) & np.isfinite(vz)
        w = np.where(ok, nu_c, 0.0)
        vx0, vz0 = np.where(ok, vx, 0.0), np.where(ok, vz, 0.0)
        vals = [nu_c, w * vx0, w * vz0, w * vx0 * vx0, w * vz0 * vz0]
        all_ok = bool(ok.all())
        if not all_ok:
            vals.append(w)
        if nu2d is None:  # the horizontal average only: row sums without the images
            prof = avg.cell_average_profiles(label, np.vstack(vals), size, avg_scratch) * hw
        else:
            sm = avg.cell_averages(label, np.vstack(vals), size, avg_scratch)
            prof = sm.sum(axis=2) * hw  # horizontal average, per channel
        k = b[n_f]
        nu_sum[k, i0:i1] += prof[0]
        vel_sum[k, 0, i0:i1] += prof[0] if all_ok else prof[5]
        vel_sum[k, 1:, i0:i1] += prof[1:5]
        if nu2d is not None:
            nu2d[k, i0:i1] += sm[0]
            vel2d[k, 0, i0:i1] += sm[0] if all_ok else sm[5]
            vel2d[k, 1:, i0:i1] += sm[1:5]
        if progress is not None:
            progress(1)
    counts = np.bincount(b, minlength=nb).astype(float)

    out = dict(scenario=meta.scenario, nb=nb, k0=k0, dt=dt, counts=counts, nu=nu_sum, nu2d=nu2d,
               vel=vel_sum, vel2d=vel2d, grid=asdict(grid), source=rep.source, n_frames=len(kf),
               n_particles=n_particles, dropped=dict(rep.dropped), g=s.g)

    # flux through the flux line (in the dataset's frame)
    z_line = meta.cell_height - s.flux_line_depth * D
    tof = ft["time"]
    if vib:
        tr = tr.assign(zrel=tr["z"].to_numpy() - tr["frame"].map(pd.Series(zb_all, index=ft.index)).to_numpy())
        tc, sign = line_crossings(tr, tof, z_line, "zrel")
        cb = avg.phase_bin(tc, meta.frequency, nb)
    else:
        tc, sign = line_crossings(tr, tof, z_line)
        cb = avg.time_bin(tc, s.time_bin or 1.0 / meta.frame_rate) - k0
    ok = (cb >= 0) & (cb < nb) & (tc >= t_cut - 1e-9)
    out["crossings"] = np.bincount(cb[ok], weights=sign[ok], minlength=nb)
    out["flux_line_z"] = z_line

    out["a_b_cm"] = np.bincount(b, weights=abcm_all[kf], minlength=nb)
    if ab_all is not None:
        out["a_b"] = np.bincount(b, weights=ab_all[kf], minlength=nb)
    if vib:
        out["z_plate"] = np.bincount(b, weights=zb, minlength=nb)
        first = tr_info.dropped
        out["transient"] = dict(dropped=tr_info.dropped, n_cycles=tr_info.n_cycles,
                                settled=tr_info.settled, changes=list(tr_info.changes))
        # per-cycle events: from the wall force where recorded, and always from the centre of mass
        # (a_b_cm is already smoothed: no second smoothing)
        ev_cm = _events(t_all, abcm_all, meta, s, 0.0, first)
        if ab_all is not None:
            out["events"] = _events(t_all, ab_all, meta, s, s.smoothing, first)
            out["events_source"] = "wall force"
        else:
            out["events"] = ev_cm
            out["events_source"] = "centre of mass"
        out["events_cm"] = ev_cm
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
                acc = np.zeros((nb,) + tuple(shape_tail), p[key].dtype if key in ("nu2d", "vel2d") else float)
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
    vel = total("vel", (len(VELOCITY_CHANNELS), grid.nz))
    g_mm = float(parts[0].get("g", s.g)) * 1e3
    D = float(meta.diameter)
    if vel is not None:
        for name, (dims, arr, units, ln) in velocity_fields(vel, counts, g_mm * D).items():
            data[name] = var(("time",) + dims, arr, units, ln)
    if n2 is not None:
        data["nu2d"] = var(("time", "z", "x"), avg.safe_divide(n2, counts).astype(np.float32), "1",
                           "mask-preserving averaged volume fraction")
        coords["x"] = ("x", grid.x, dict(units="mm", axis="X", long_name="distance from the left wall"))
        v2 = total("vel2d", (len(VELOCITY_CHANNELS), grid.nz, grid.nx))
        if v2 is not None:
            for name, (dims, arr, units, ln) in velocity_fields(v2, counts, g_mm * D, two_d=True).items():
                if name in ("u", "w", "T"):
                    data[name + "2d"] = var(("time",) + dims, arr.astype(np.float32), units,
                                            ln + ", x-resolved")
    if vib:
        coords["phase"] = ("time", phase, dict(units="1", long_name="drive phase (0: plunger emerges)"))
        ev = _cycle_table(parts)
        if ev is not None:
            src = parts[0].get("events_source", "")
            for c, ln in (("takeoff_phase", "take-off phase"), ("landing_phase", "landing phase"),
                          ("flight_fraction", "flight time per period")):
                data[c] = var(("cycle",), ev[c].to_numpy(float), "1",
                              f"{ln} of the cycle's own a_b ({src})", source=src)
                data[c + "_cm"] = var(("cycle",), ev[c + "_cm"].to_numpy(float), "1",
                                      f"{ln} of the cycle's own a_b_cm (centre of mass)",
                                      source="centre of mass")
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
        tr = [p.get("transient") for p in parts]
        if all(x is not None for x in tr):
            ds.attrs.update(
                transient_rule=(f"drop cycles before max({s.transient_min_cycles}, the first cycle whose mean "
                                f"centre-of-mass height differs from the next cycle's by <= "
                                f"{s.transient_tolerance:g} D)"),
                transient_min_cycles=int(s.transient_min_cycles),
                transient_tolerance_D=float(s.transient_tolerance),
                transient_cycles_dropped=json.dumps([int(x["dropped"]) for x in tr]),
                analysed_cycles=json.dumps([int(x["n_cycles"] - x["dropped"]) for x in tr]),
                transient_not_settled=int(sum(not x["settled"] for x in tr)),
                extra_takeoffs=_extra_takeoffs(parts))
        if meta.gamma is not None:
            ds.attrs["gamma"] = float(meta.gamma)
    else:
        ds.attrs["time_bin"] = float(s.time_bin or 1.0 / meta.frame_rate)
    return ds


def velocity_fields(vel: np.ndarray, counts: np.ndarray, gD: float, two_d: bool = False) -> dict:
    """u, w [mm/s], T_x, T_z, T [g D] from the summed velocity channels (VELOCITY_CHANNELS).

    ``vel`` is (bins, channel, z[, x]): sums over frames of the horizontally (or not)
    averaged mass weight nu and of nu v, nu v^2 per component. Mass-weighted:
    u = S(nu vx)/S(nu); T_x = S(nu vx^2)/S(nu) - u^2 (the variance of vx about the bin's
    mean, over frames, repeats and the averaging window); T = (T_x + T_z)/2 (2 D: the energy
    per particle of the fluctuations is T). NaN where a bin has no mass.
    """
    wgt = vel[:, 0]
    with np.errstate(invalid="ignore", divide="ignore"):
        m = [np.where(wgt > 1e-12, vel[:, c] / np.where(wgt > 1e-12, wgt, 1.0), np.nan) for c in range(1, 5)]
    u, w, ex2, ez2 = m
    tx = np.maximum(ex2 - u * u, 0.0) / gD
    tz = np.maximum(ez2 - w * w, 0.0) / gD
    dims = ("z", "x") if two_d else ("z",)
    return {
        "u": (dims, u, "mm/s", "horizontal velocity (mass weighted)"),
        "w": (dims, w, "mm/s", "vertical velocity (mass weighted)"),
        "T_x": (dims, tx, "g*D", "variance of the horizontal velocity (mass weighted)"),
        "T_z": (dims, tz, "g*D", "variance of the vertical velocity (mass weighted)"),
        "T": (dims, 0.5 * (tx + tz), "g*D", "granular temperature (T_x + T_z)/2 (mass weighted)"),
    }


def _longest_per_cycle(ev: pd.DataFrame) -> pd.DataFrame:
    o = ev.assign(_f=ev["flight_fraction"].fillna(-1.0)).sort_values(["cycle", "_f"], kind="stable")
    return o.drop_duplicates("cycle", keep="last").drop(columns="_f").set_index("cycle")


def _extra_takeoffs(parts: list[dict]) -> int:
    return int(sum(len(p["events"]) - p["events"]["cycle"].nunique() for p in parts
                   if p.get("events") is not None))


def _cycle_table(parts: list[dict]) -> pd.DataFrame | None:
    """One row per (repeat, cycle with a take-off in either a_b): the force and the CM events."""
    rows = []
    keys = ["cycle", "takeoff_phase", "landing_phase", "flight_fraction"]
    for r, p in enumerate(parts):
        ev, cm = p.get("events"), p.get("events_cm")
        if ev is None:
            continue
        cm = cm if cm is not None else ev.iloc[0:0]
        if ev is cm or p.get("events_source") == "centre of mass":
            cm = ev
        # one row per cycle: its longest flight (a second take-off in one cycle is a bounce;
        # counted in the attribute extra_takeoffs)
        a, b = _longest_per_cycle(ev[keys]), _longest_per_cycle(cm[keys]).add_suffix("_cm")
        j = a.join(b, how="outer").sort_index().reset_index().assign(repeat=r)
        rows.append(j)
    if not rows:
        return None
    ev = pd.concat(rows, ignore_index=True)
    return ev if len(ev) else None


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
