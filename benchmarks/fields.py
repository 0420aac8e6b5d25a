"""Benchmark of the analysis: frames/s per core (N = 117, D/20, Voronoi + raster + average)
and the tracking accuracy on synthetic frames. Run: python benchmarks/fields.py"""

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


def tracking_rms(n_frames: int = 24) -> float:
    tr, _, _ = freefall_tracks(n=117, t_before=0.0, t_after=(n_frames - 1) / 840.0)
    rng = np.random.default_rng(1)
    tr[["x", "z"]] += rng.uniform(-0.15, 0.15, (len(tr), 2))
    tr["z"] -= 10.0
    cal = Calibration.for_cell()
    found = track_frames(render_frames(tr, cal, (416, 366), D, seed=2), cal, D)
    return float(np.sqrt(np.mean(match_error(tr, found, 0.5 * D) ** 2)) / D)


if __name__ == "__main__":
    fps = frames_per_second()
    print(f"fields: {fps:.0f} frames/s per core (N = 117, D/20, Voronoi + raster + 2 D average)")
    print(f"tracking: {tracking_rms() * 100:.3f} % of D rms (20 px/D, 8 bit, noise; target 0.2 %)")
