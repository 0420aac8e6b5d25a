"""Two-dimensional fields of wide cells: nu(x, z, phase) and T(x, z, phase) from particles.

The same modified-Voronoi raster and mask-preserving average as the column pipeline
(:func:`granflow.fields.voronoi.raster_frame`, :func:`granflow.fields.average.cell_averages`,
called through their public interfaces), but nothing is averaged over x: each frame's
smoothed images are block-averaged onto bins of ``bin_diameters`` D (in x and z, the
plate frame: z from the plate), and frames are folded over any period, so that a
subharmonic (f/2) pattern, which cancels in a fold over the drive period, survives in a
fold over 2/f. Temperatures come from the same mass-weighted channels as the column
pipeline (:func:`granflow.fields.pipeline.velocity_fields`, ``two_d=True``).

Lengths in mm, velocities in mm/s, times in s (the tracks' units). Pure numerics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import average as avg
from .pipeline import VELOCITY_CHANNELS, velocity_fields
from .voronoi import PixelGrid, close_pairs, raster_frame


@dataclass(frozen=True)
class MapGrid:
    """Bins of the maps: ``nx`` x ``nz`` bins of side ``bin`` [mm] from (0, 0) (plate frame)."""

    width: float  # mm
    height: float  # mm
    bin: float  # mm
    nx: int
    nz: int

    @classmethod
    def of(cls, width: float, height: float, diameter: float, bin_diameters: float = 1.0) -> "MapGrid":
        b = bin_diameters * diameter
        return cls(width, height, b, max(1, int(round(width / b))), max(1, int(round(height / b))))

    @property
    def x(self) -> np.ndarray:
        return (np.arange(self.nx) + 0.5) * self.width / self.nx

    @property
    def z(self) -> np.ndarray:
        return (np.arange(self.nz) + 0.5) * self.height / self.nz


def block_mean(img: np.ndarray, ny: int, nx: int) -> np.ndarray:
    """Mean of (..., rows, cols) over ny x nx nearly equal blocks (every pixel counted once)."""
    r = np.linspace(0, img.shape[-2], ny + 1).round().astype(int)
    c = np.linspace(0, img.shape[-1], nx + 1).round().astype(int)
    rows = np.add.reduceat(img, r[:-1], axis=-2) / np.diff(r)[:, None]
    return np.add.reduceat(rows, c[:-1], axis=-1) / np.diff(c)[None, :]


def frame_map(points: np.ndarray, diameter: float, mg: MapGrid, velocities: np.ndarray | None = None,
              z_floor: float = 0.0, pixels_per_diameter: int = 6, average_diameters: float = 1.0,
              scratch: dict | None = None) -> np.ndarray:
    """The five channels (VELOCITY_CHANNELS: nu, nu vx, nu vz, nu vx^2, nu vz^2) of one frame
    on the bins of ``mg``, shape (5, nz, nx).

    ``points`` (N, 2) centres (x, z) [mm] in the plate frame, ``velocities`` (N, 2) [mm/s]
    (None: the velocity channels are zero). The container is [0, width] x [z_floor, height].
    The raster has ``pixels_per_diameter`` pixels per D, the top-hat is ``average_diameters``
    D wide (mask preserving, zero outside the footprint), and the bin value is the mean
    over its pixels (empty pixels count as nu = 0).
    """
    sc = scratch if scratch is not None else {}
    npx = max(mg.nx, int(round(mg.width * pixels_per_diameter / diameter)))
    hp = mg.width / npx  # pixels tile the width exactly
    grid = PixelGrid(0.0, 0.0, hp, npx, max(mg.nz, int(round(mg.height / hp))))
    pts = np.ascontiguousarray(points, float)
    out = np.zeros((len(VELOCITY_CHANNELS), mg.nz, mg.nx))
    if len(pts) == 0:
        return out
    container = (0.0, mg.width, z_floor, mg.height)
    _, label, area = raster_frame(pts, diameter, grid, container, close_pairs(pts, diameter),
                                  sc.setdefault("raster", {}), fill=False)
    with np.errstate(divide="ignore"):
        nu_c = np.where(area > 0, 0.25 * math.pi * diameter**2 / np.maximum(area, 1e-300), 0.0)
    if velocities is None:
        vx = vz = np.zeros(len(pts))
    else:
        v = np.nan_to_num(np.asarray(velocities, float))
        vx, vz = v[:, 0], v[:, 1]
    vals = np.vstack([nu_c, nu_c * vx, nu_c * vz, nu_c * vx * vx, nu_c * vz * vz])
    size = avg.kernel_size(average_diameters * diameter, grid.h)
    sm = avg.cell_averages(label, vals, size, sc.setdefault("avg", {}))
    return block_mean(sm, mg.nz, mg.nx)


def track_maps(tracks, frames, diameter: float, mg: MapGrid, plate_frame: bool = True,
               every: int = 1, **kw) -> tuple[np.ndarray, np.ndarray]:
    """(times [s], maps (n_frames, 5, nz, nx)) of a tracks table (SPEC §10 columns frame,
    x, z [, vx, vz]) and its frames table (index frame; time, z_plate), every ``every``-th
    frame. ``plate_frame``: z and vz relative to the plate max(0, z_plate)."""
    if "frame" in frames.columns:  # the DEM's frames table carries frame as a column
        frames = frames.set_index("frame")
    ft = frames.iloc[::every]
    t = ft["time"].to_numpy(float)
    zb = (np.maximum(np.nan_to_num(ft["z_plate"].to_numpy(float)), 0.0)
          if (plate_frame and "z_plate" in ft) else np.zeros(len(ft)))
    vb = np.gradient(zb, t) if len(t) > 1 else np.zeros(len(ft))
    if plate_frame and every > 1 and "z_plate" in frames:  # the plate speed from all frames
        zall = np.maximum(np.nan_to_num(frames["z_plate"].to_numpy(float)), 0.0)
        vb = np.interp(t, frames["time"].to_numpy(float),
                       np.gradient(zall, frames["time"].to_numpy(float)))
    groups = tracks.groupby("frame")
    has_v = "vx" in tracks and "vz" in tracks
    sc: dict = {}
    out = np.zeros((len(ft), len(VELOCITY_CHANNELS), mg.nz, mg.nx))
    for k, f in enumerate(ft.index):
        if f not in groups.groups:
            continue
        g = groups.get_group(f)
        pts = np.column_stack([g["x"].to_numpy(float), g["z"].to_numpy(float) - zb[k]])
        vel = (np.column_stack([g["vx"].to_numpy(float), g["vz"].to_numpy(float) - vb[k]])
               if has_v else None)
        out[k] = frame_map(pts, diameter, mg, vel, 0.0, scratch=sc, **kw)
    return t, out


def fold(times: np.ndarray, maps: np.ndarray, period: float, nbins: int,
         t_start: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Sums (nbins, ...) and counts (nbins,) of ``maps`` folded over ``period`` [s]: bin
    k holds the frames with phase ((t - t_start)/period mod 1) in [k/nbins, (k+1)/nbins);
    frames before ``t_start`` are left out."""
    times = np.asarray(times, float)
    keep = times >= t_start - 1e-12
    b = avg.phase_bin(times[keep] - t_start, 1.0 / period, nbins)
    return avg.bin_mean(b, maps[keep], nbins)


def nu_T_maps(sums: np.ndarray, counts: np.ndarray, gD: float) -> dict[str, np.ndarray]:
    """nu, u, w [mm/s], T [g D] (bins, nz, nx) from folded channel sums (see :func:`fold`);
    ``gD`` = g D in (mm/s)^2. NaN where a bin has no frames (nu) or no mass (velocities)."""
    nu = avg.safe_divide(sums[:, 0], counts)
    v = velocity_fields(sums, counts, gD, two_d=True)
    return {"nu": nu, "u": v["u"][1], "w": v["w"][1], "T": v["T"][1]}
