"""Benchmark of the analysis: frames/s per core (N = 117, D/20; the primitives on the whole
image, and the real pipeline ``repeat_sums`` with the velocity and temperature channels) and
the tracking accuracy on synthetic frames. Run: python benchmarks/fields.py"""

from __future__ import annotations

import math
import time

import numpy as np

from granflow.fields import PixelGrid, close_pairs, masked_average, raster_frame
from granflow.fields.average import horizontal_average, kernel_size
from granflow.fields.camera import Calibration, match_error, render_frames, track_frames
from granflow.fields.synthetic import freefall_tracks, hex_packing

D = 3.175


def frames_per_second(n_frames: int = 500, n: int = 117, ppd: int = 20) -> float:
    W, H = 17.5 * D, 20 * D
    grid = PixelGrid.covering(W, H, D / ppd)
    size = kernel_size(2 * D, grid.h)
    rng = np.random.default_rng(0)
    base = hex_packing(n, D, W, jitter=0.05 * D)
    base[:, 1] += 2 * D
    scratch: dict = {}
    raster_frame(base, D, grid, (0, W, 0, H), None, scratch)  # compile / warm up
    t0 = time.process_time()
    for _ in range(n_frames):
        p = base + rng.normal(0, 0.2 * D, base.shape) * [1, 0.3]
        p[:, 0] = np.clip(p[:, 0], 0, W)
        nu, label, _ = raster_frame(p, D, grid, (0, W, 0, H), close_pairs(p, D), scratch)
        horizontal_average(masked_average(nu, label >= 0, size), grid.h, W)
    return n_frames / (time.process_time() - t0)


def pipeline_frames_per_second(n_frames: int = 300, n: int = 117, ppd: int = 20) -> float:
    """Frames/s per core (CPU time) of ``fields.pipeline.repeat_sums``, the real per-frame path:
    Voronoi raster cropped to the layer's rows, nu and the velocity channels (u, w, T_x, T_z)
    filled, one mask-preserving average for all channels, horizontal average, binning."""
    import pandas as pd

    from granflow.fields import Settings, validate
    from granflow.fields.pipeline import repeat_sums
    from granflow.tracks import TracksMeta

    W, H = 17.5 * D, 20 * D
    rng = np.random.default_rng(0)
    base = hex_packing(n, D, W, jitter=0.05 * D)
    base[:, 1] += 2 * D
    rows = []
    for f in range(n_frames):
        p = base + rng.normal(0, 0.2 * D, base.shape) * [1, 0.3]
        p[:, 0] = np.clip(p[:, 0], 0, W)
        p[:, 1] = np.clip(p[:, 1], 0, H)
        rows.append(pd.DataFrame({"frame": f, "particle": np.arange(n), "x": p[:, 0], "z": p[:, 1],
                                  "vx": rng.normal(0, 50, n), "vz": rng.normal(0, 50, n)}))
    frames = pd.DataFrame({"frame": np.arange(n_frames), "time": np.arange(n_frames) / 840.0, "fz_lid": 0.0})
    meta = TracksMeta(frame_rate=840.0, diameter=D, cell_width=W, cell_height=H, scenario="freefall",
                      release_frame=0, extra={"ball_mass": 1e-4})
    rep = validate(pd.concat(rows, ignore_index=True), frames, meta)
    s = Settings(pixels_per_diameter=ppd)
    small = validate(rep.tracks[rep.tracks.frame < 3].reset_index(drop=True), frames.iloc[:3], meta)
    repeat_sums(small, s)  # compile / warm up
    t0 = time.process_time()
    repeat_sums(rep, s)
    return n_frames / (time.process_time() - t0)


def tracking_rms(n_frames: int = 24) -> float:
    tr, _, _ = freefall_tracks(n=117, t_before=0.0, t_after=(n_frames - 1) / 840.0)
    rng = np.random.default_rng(1)
    tr[["x", "z"]] += rng.uniform(-0.15, 0.15, (len(tr), 2))
    tr["z"] -= 10.0
    cal = Calibration.for_cell()
    found = track_frames(render_frames(tr, cal, (416, 366), D, seed=2), cal, D)
    return float(np.sqrt(np.mean(match_error(tr, found, 0.5 * D) ** 2)) / D)


if __name__ == "__main__":
    import os

    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    fps = frames_per_second()
    print(f"fields primitives, whole image: {fps:.0f} frames/s per core (N = 117, D/20, Voronoi + raster + "
          f"2 D average of nu)")
    fps = pipeline_frames_per_second()
    print(f"fields pipeline (repeat_sums): {fps:.0f} frames/s per core (N = 117, D/20, raster cropped to the "
          f"layer, nu + u, w, T_x, T_z, one average, binning)")
    print(f"tracking: {tracking_rms() * 100:.3f} % of D rms (20 px/D, 8 bit, noise; target 0.2 %)")
