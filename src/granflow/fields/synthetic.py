"""Synthetic tracks with known answers, for tests, benchmarks and demos (no DEM needed).

* :func:`hex_packing`: a triangular packing of N balls in rows of 17 (the paper's cell).
* :func:`freefall_tracks`: a packed layer at rest against the lid, released at t = 0 and
  falling ballistically (rigidly); per-frame lid force.
* :func:`vibrated_tracks`: a rigid packed layer as a completely inelastic ball on the
  half-sine plate (takes off when the plate decelerates faster than g, lands when it meets
  the plate); per-frame plate force and the true take-off/landing phases.

Lengths mm, times s, forces N.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..drive import half_sine
from ..observables import inelastic_ball
from ..packing import balls_per_hex_row, hex_lattice
from ..signal import second_difference
from ..tracks import TracksMeta
from ..units import G_SI, STEEL_DENSITY, amplitude_mm, ball_mass


def hex_packing(n: int, diameter: float, width: float, per_row: int = 17, z0: float | None = None,
                jitter: float = 0.0, seed: int = 0) -> np.ndarray:
    """(n, 2) centres (x, z) [mm] of a triangular packing filled from the bottom row (centres
    at z0, default R) up, ``per_row`` balls a row (fewer if the ``width`` [mm] holds fewer)."""
    z0 = 0.5 * diameter if z0 is None else z0
    p = hex_lattice(n, min(per_row, balls_per_hex_row(width / diameter))) * diameter
    p[:, 1] += z0
    if jitter:
        p = p + np.random.default_rng(seed).normal(0.0, jitter, p.shape)
    return p


def _table(pos_of_frame, n_frames: int) -> pd.DataFrame:
    rows = []
    for f in range(n_frames):
        p = pos_of_frame(f)
        rows.append(pd.DataFrame({"frame": f, "particle": np.arange(len(p)), "x": p[:, 0], "z": p[:, 1]}))
    return pd.concat(rows, ignore_index=True)


def freefall_tracks(n: int = 117, diameter: float = 3.175, frame_rate: float = 840.0,
                    t_before: float = 0.01, t_after: float = 0.08, g: float = G_SI,
                    noise: float = 0.0, seed: int = 0):
    """(tracks, frames, meta) of a rigid layer released from the lid at t = 0."""
    W, H = 17.5 * diameter, 20.0 * diameter
    p0 = hex_packing(n, diameter, W)
    p0[:, 1] += (H - 0.5 * diameter) - p0[:, 1].max()  # top row touches the lid
    nb = int(round(t_before * frame_rate))
    nf = nb + int(round(t_after * frame_rate)) + 1
    t = (np.arange(nf) - nb) / frame_rate
    drop = np.where(t > 0, 0.5 * g * 1e3 * t**2, 0.0)
    rng = np.random.default_rng(seed)

    def pos(f):
        p = p0.copy()
        p[:, 1] -= drop[f]
        return p + (rng.normal(0.0, noise, p.shape) if noise else 0.0)

    tracks = _table(pos, nf)
    m = ball_mass(diameter * 1e-3, STEEL_DENSITY)
    frames = pd.DataFrame({"frame": np.arange(nf), "time": t,
                           "fz_lid": np.where(t < 0, 0.0, 0.0)})  # plunger holds, lid idle
    meta = TracksMeta(frame_rate=frame_rate, diameter=diameter, cell_width=W, cell_height=H,
                      scenario="freefall", release_frame=nb, extra={"ball_mass": m, "engine": "synthetic"})
    return tracks, frames, meta


def _bouncing_layer(t: np.ndarray, amp: float, freq: float, g_mm: float, sub: int = 200):
    """Layer base height [mm] of a completely inelastic ball on z_b = A max(0, sin wt)."""
    w = 2 * math.pi * freq
    dt = (t[1] - t[0]) / sub
    ts = t[0] + np.arange((len(t) - 1) * sub + 1) * dt
    zp = half_sine(ts, amp, freq)
    vp = np.where(np.sin(w * ts) > 0, amp * w * np.cos(w * ts), 0.0)
    ap = np.where(np.sin(w * ts) > 0, -amp * w * w * np.sin(w * ts), 0.0)
    z, events = inelastic_ball(ts, zp, vp, ap, g_mm)
    return z[::sub], events


def vibrated_tracks(n: int = 85, diameter: float = 3.175, frame_rate: float = 840.0,
                    frequency: float = 10.0, gamma: float = 3.0, cycles: int = 3, g: float = G_SI,
                    noise: float = 0.0, seed: int = 0):
    """(tracks, frames, meta, events) of a rigid layer bouncing on the half-sine plate.

    ``events``: DataFrame(cycle, takeoff_phase, landing_phase) of the true motion.
    """
    W, H = 17.5 * diameter, 20.0 * diameter
    g_mm = g * 1e3
    amp = amplitude_mm(gamma, frequency, g)
    nf = int(round(cycles * frame_rate / frequency))
    t = np.arange(nf) / frame_rate
    zl, ev = _bouncing_layer(t, amp, frequency, g_mm)
    zb = half_sine(t, amp, frequency)
    p0 = hex_packing(n, diameter, W)
    rng = np.random.default_rng(seed)

    def pos(f):
        p = p0.copy()
        p[:, 1] += zl[f]
        return p + (rng.normal(0.0, noise, p.shape) if noise else 0.0)

    tracks = _table(pos, nf)
    m = ball_mass(diameter * 1e-3, STEEL_DENSITY)
    a = second_difference(zl, 1.0 / frame_rate)
    contact = np.abs(zl - zb) < 1e-9
    fz = np.where(contact, n * m * (a * 1e-3 + g), 0.0)
    frames = pd.DataFrame({"frame": np.arange(nf), "time": t, "z_plate": zb,
                           "fz_plate": fz, "fz_floor": 0.0, "fz_lid": 0.0})
    meta = TracksMeta(frame_rate=frame_rate, diameter=diameter, cell_width=W, cell_height=H,
                      scenario="vibrated", frequency=frequency, gamma=gamma,
                      extra={"ball_mass": m, "engine": "synthetic"})
    rows = []
    per = 1.0 / frequency
    for t1, t2 in ev:
        c = math.floor(t1 / per)
        rows.append((c, t1 / per - c, t2 / per - c))
    return tracks, frames, meta, pd.DataFrame(rows, columns=["cycle", "takeoff_phase", "landing_phase"])
