"""Camera step (SPEC §8): synthetic frames from tracks, calibration, and trackpy tracking.

Lab-like rendering (default 20 px per D, 840 frames/s, 8 bit): each steel ball appears as
a dim body disk (soft edge) with a bright, blurred specular highlight at its centre — the
look of chrome balls under diffuse front lighting; then optical blur (Gaussian, sigma
0.7 px), shot + read noise, and quantisation. The highlight is what trackpy locates: its
profile is a Gaussian of sigma 0.12 D (2.4 px), so a mask of diameter ~0.55 D (11 px)
holds it without touching a neighbour's highlight even in contact (20 px apart).

Image convention: row 0 at the top; the calibration maps pixel (col, row) to lab (x, z) mm
with z up: x = (col - origin_col) * mm_per_pixel, z = (origin_row - row) * mm_per_pixel.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..atomic import json_text
from ..errors import InputError
from ..tracks import TracksMeta, write_tracks


@dataclass(frozen=True)
class Calibration:
    """Pixel <-> lab mapping: mm per pixel, the pixel position of the lab origin, z up."""

    mm_per_pixel: float
    origin_col: float  # pixel column of x = 0 (left wall)
    origin_row: float  # pixel row of z = 0 (container floor)
    z_up: bool = True

    def to_lab(self, col, row):
        """Pixel (col, row) -> lab (x, z) [mm]."""
        x = (np.asarray(col, float) - self.origin_col) * self.mm_per_pixel
        dz = (self.origin_row - np.asarray(row, float)) if self.z_up else (np.asarray(row, float) - self.origin_row)
        return x, dz * self.mm_per_pixel

    def to_pixel(self, x, z):
        """Lab (x, z) [mm] -> pixel (col, row)."""
        col = np.asarray(x, float) / self.mm_per_pixel + self.origin_col
        dz = np.asarray(z, float) / self.mm_per_pixel
        return col, (self.origin_row - dz) if self.z_up else (self.origin_row + dz)

    def to_json(self) -> str:
        return json_text(asdict(self))

    @classmethod
    def for_cell(cls, diameter: float = 3.175, cell_height: float = 20 * 3.175,
                 pixels_per_diameter: float = 20.0, margin_px: int = 8) -> "Calibration":
        """The lab-like default: ``pixels_per_diameter`` px per D, the cell inside a margin."""
        mpp = diameter / pixels_per_diameter
        return cls(mpp, margin_px - 0.5, margin_px - 0.5 + cell_height / mpp)

    @classmethod
    def parse(cls, text: str) -> "Calibration":
        """A JSON file path, or 'mm_per_pixel=..,origin_col=..,origin_row=..[,z_up=..]'."""
        p = Path(text)
        try:
            if p.suffix == ".json" or p.exists():
                if not p.exists():
                    raise InputError(f"calibration file '{p}' not found")
                d = json.loads(p.read_text())
            else:
                d = {}
                for item in text.split(","):
                    if "=" not in item:
                        raise InputError(f"calibration '{text}': expected key=value items "
                                         "(mm_per_pixel, origin_col, origin_row, z_up)")
                    k, v = item.split("=", 1)
                    k, v = k.strip(), v.strip()
                    d[k] = v.lower() in ("1", "true", "yes") if k == "z_up" else float(v)
            cal = cls(**d)
        except InputError:
            raise
        except (TypeError, ValueError) as exc:
            raise InputError(f"calibration '{text}': {exc}") from None
        if not (cal.mm_per_pixel > 0 and math.isfinite(cal.mm_per_pixel)):
            raise InputError(f"calibration mm_per_pixel = {cal.mm_per_pixel!r}: must be > 0")
        return cal


def render_frame(x_mm: np.ndarray, z_mm: np.ndarray, cal: Calibration, shape: tuple[int, int],
                 diameter: float = 3.175, rng: np.random.Generator | None = None,
                 peak: float = 170.0, body: float = 30.0, background: float = 12.0, edge: float = 1.5,
                 blur: float = 0.7, read_noise: float = 1.5, gain: float = 0.05) -> np.ndarray:
    """One 8-bit frame (rows, cols) of balls at lab positions [mm]."""
    from scipy import ndimage

    rng = rng or np.random.default_rng()
    img = np.full(shape, background, float)
    c, r = cal.to_pixel(x_mm, z_mm)
    Rp = 0.5 * diameter / cal.mm_per_pixel
    sig = 0.12 * diameter / cal.mm_per_pixel
    reach = int(math.ceil(Rp + 2))
    off = np.arange(-reach, reach + 1)
    for ci, ri in zip(c, r):
        c0, r0 = int(round(ci)), int(round(ri))
        cc, rr = c0 + off, r0 + off
        okc, okr = (cc >= 0) & (cc < shape[1]), (rr >= 0) & (rr < shape[0])
        if not okc.any() or not okr.any():
            continue
        cc, rr = cc[okc], rr[okr]
        dx = cc[None, :] - ci
        dz = rr[:, None] - ri
        d2 = dx * dx + dz * dz
        d = np.sqrt(d2)
        disk = 0.5 * (1.0 - np.tanh((d - Rp + 1.5) / edge))
        spot = np.exp(-0.5 * d2 / sig**2)
        patch = body * disk * (1.0 - 0.4 * (d / Rp) ** 2).clip(0) + peak * spot
        sub = img[np.ix_(rr, cc)]
        img[np.ix_(rr, cc)] = np.maximum(sub, background + patch)
    if blur > 0:
        img = ndimage.gaussian_filter(img, blur)
    img = img + rng.normal(0.0, 1.0, shape) * np.sqrt(read_noise**2 + gain * np.maximum(img, 0))
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


def render_frames(tracks: pd.DataFrame, cal: Calibration, shape: tuple[int, int],
                  diameter: float = 3.175, seed: int = 0, **kw) -> np.ndarray:
    """Frames (n, rows, cols) uint8 for every frame of a tracks table (x, z in mm)."""
    rng = np.random.default_rng(seed)
    frames = np.unique(tracks["frame"].to_numpy())
    out = np.empty((len(frames),) + tuple(shape), np.uint8)
    for k, (f, g) in enumerate(tracks.groupby("frame", sort=True)):
        out[k] = render_frame(g["x"].to_numpy(), g["z"].to_numpy(), cal, shape, diameter, rng, **kw)
    return out


def locate_params(diameter: float, cal: Calibration) -> dict:
    """trackpy parameters for our rendering/lab optics: odd mask ~0.55 D, minmass, separation."""
    dpx = diameter / cal.mm_per_pixel
    m = int(round(0.55 * dpx))
    m += 1 - m % 2
    return dict(diameter=max(m, 5), minmass=0.3 * 200.0 * 2 * math.pi * (0.12 * dpx) ** 2,
                separation=0.7 * dpx, preprocess=True)


def track_frames(frames, cal: Calibration, diameter: float = 3.175, frame_rate: float = 840.0,
                 search_range: float | None = None, memory: int = 3, out: str | Path | None = None,
                 **locate_kw) -> pd.DataFrame:
    """Locate (trackpy.batch, subpixel) and link (trackpy.link) balls in frames -> tracks.

    ``frames``: array (n, rows, cols) or a sequence of 2D images. Returns the tracks table
    (frame, particle, x, z [mm, lab]) and writes it with :func:`granflow.tracks.write_tracks`
    when ``out`` is given. ``search_range`` [mm] defaults to 0.6 D.
    """
    import trackpy as tp  # heavy import, only here

    tp.quiet()
    kw = locate_params(diameter, cal)
    kw.update(locate_kw)
    f = tp.batch(np.asarray(frames), processes=1, **kw)
    if len(f) == 0:
        raise InputError("no balls found in the frames (check the calibration and minmass)")
    sr = (search_range or 0.6 * diameter) / cal.mm_per_pixel
    linked = tp.link(f, sr, memory=memory, adaptive_stop=0.5, adaptive_step=0.9)
    x, z = cal.to_lab(linked["x"].to_numpy(), linked["y"].to_numpy())
    tracks = pd.DataFrame({"frame": linked["frame"].to_numpy(np.int64),
                           "particle": linked["particle"].to_numpy(np.int64), "x": x, "z": z,
                           "mass": linked["mass"].to_numpy(float)})
    tracks = tracks.sort_values(["frame", "particle"]).reset_index(drop=True)
    if out is not None:
        meta = TracksMeta(frame_rate=frame_rate, diameter=diameter,
                          extra={"calibration": asdict(cal), "source": "trackpy"})
        write_tracks(out, tracks, meta)
    return tracks


def read_frames(paths: list[str | Path]) -> np.ndarray:
    """Read image files (one frame each, or multi-page stacks) into (n, rows, cols)."""
    import imageio.v3 as iio

    imgs = []
    for p in paths:
        if not Path(p).exists():
            raise InputError(f"frame file '{p}' not found")
        try:
            a = np.asarray(iio.imread(p))
        except Exception as exc:  # noqa: BLE001
            raise InputError(f"frame file '{p}' cannot be read: {type(exc).__name__}") from None
        if a.ndim == 3 and a.shape[-1] in (3, 4):
            a = a[..., :3].mean(axis=-1)
        imgs.extend(a if a.ndim == 3 else [a])
    shapes = {im.shape for im in imgs}
    if len(shapes) != 1:
        raise InputError(f"frames have different sizes: {sorted(shapes)}")
    return np.stack(imgs)


def match_error(truth: pd.DataFrame, found: pd.DataFrame, max_dist: float) -> np.ndarray:
    """Per-ball distance [mm] from each true position to the nearest found one, same frame."""
    from scipy.spatial import cKDTree

    errs = []
    for f, g in truth.groupby("frame"):
        h = found[found["frame"] == f]
        if len(h) == 0:
            errs.append(np.full(len(g), np.inf))
            continue
        d, _ = cKDTree(h[["x", "z"]].to_numpy()).query(g[["x", "z"]].to_numpy(), distance_upper_bound=max_dist)
        errs.append(d)
    return np.concatenate(errs)


def cli_track(frame_paths, calibration: str, out, diameter: float = 3.175,
              frame_rate: float = 840.0) -> None:
    """Body of ``granflow track``."""
    cal = Calibration.parse(calibration)
    if not diameter > 0 or not frame_rate > 0:
        raise InputError("--diameter and --frame-rate must be > 0")
    if Path(out).suffix not in (".parquet", ".csv"):
        raise InputError(f"--out '{out}': use a .parquet or .csv name")
    tracks = track_frames(read_frames(frame_paths), cal, diameter, frame_rate, out=out)
    print(f"wrote '{out}': {tracks['particle'].nunique()} tracks over {tracks['frame'].nunique()} frames")
