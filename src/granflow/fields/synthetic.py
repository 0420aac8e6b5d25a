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

from ..tracks import TracksMeta

STEEL = 7900.0  # kg/m^3


def ball_mass(diameter_mm: float, density: float = STEEL) -> float:
    """Mass [kg] of a ball of diameter [mm]."""
    return density * math.pi / 6.0 * (diameter_mm * 1e-3) ** 3


def hex_packing(n: int, diameter: float, width: float, per_row: int = 17, z0: float | None = None,
                jitter: float = 0.0, seed: int = 0) -> np.ndarray:
    """(n, 2) centres (x, z) [mm] of a triangular packing, bottom row centred at z0 (R)."""
    R = 0.5 * diameter
    z0 = R if z0 is None else z0
    pts = []
    r = 0
    while len(pts) < n:
        off = R if r % 2 == 0 else 2 * R
        for i in range(per_row):
            x = off + i * diameter
            if x <= width - R + 1e-9 and len(pts) < n:
                pts.append((x, z0 + r * diameter * math.sqrt(3) / 2))
        r += 1
    p = np.array(pts)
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
                    t_before: float = 0.01, t_after: float = 0.08, g: float = 9.81,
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
    m = ball_mass(diameter)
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
    zp = amp * np.maximum(0.0, np.sin(w * ts))
    vp = np.where(np.sin(w * ts) > 0, amp * w * np.cos(w * ts), 0.0)
    ap = np.where(np.sin(w * ts) > 0, -amp * w * w * np.sin(w * ts), 0.0)
    z = np.empty_like(ts)
    on, t_off, z_off, v_off = True, 0.0, zp[0], vp[0]
    events = []
    for i in range(ts.size):
        if on:
            zl = zp[i]
            if ap[i] < -g_mm:
                on, t_off, z_off, v_off = False, ts[i], zp[i], vp[i]
                events.append(["off", ts[i]])
        else:
            tau = ts[i] - t_off
            zl = z_off + v_off * tau - 0.5 * g_mm * tau * tau  # exact ballistic flight
            if zl <= zp[i]:
                on, zl = True, zp[i]
                events.append(["on", ts[i]])
        z[i] = zl
    return z[::sub], events


def vibrated_tracks(n: int = 85, diameter: float = 3.175, frame_rate: float = 840.0,
                    frequency: float = 10.0, gamma: float = 3.0, cycles: int = 3, g: float = 9.81,
                    noise: float = 0.0, seed: int = 0):
    """(tracks, frames, meta, events) of a rigid layer bouncing on the half-sine plate.

    ``events``: DataFrame(cycle, takeoff_phase, landing_phase) of the true motion.
    """
    W, H = 17.5 * diameter, 20.0 * diameter
    g_mm = g * 1e3
    amp = gamma * g / (2 * math.pi * frequency) ** 2 * 1e3
    nf = int(round(cycles * frame_rate / frequency))
    t = np.arange(nf) / frame_rate
    zl, ev = _bouncing_layer(t, amp, frequency, g_mm)
    zb = amp * np.maximum(0.0, np.sin(2 * math.pi * frequency * t))
    p0 = hex_packing(n, diameter, W)
    rng = np.random.default_rng(seed)

    def pos(f):
        p = p0.copy()
        p[:, 1] += zl[f]
        return p + (rng.normal(0.0, noise, p.shape) if noise else 0.0)

    tracks = _table(pos, nf)
    m = ball_mass(diameter)
    a = np.zeros(nf)
    a[1:-1] = (zl[2:] - 2 * zl[1:-1] + zl[:-2]) * frame_rate**2
    contact = np.abs(zl - zb) < 1e-9
    fz = np.where(contact, n * m * (a * 1e-3 + g), 0.0)
    frames = pd.DataFrame({"frame": np.arange(nf), "time": t, "z_plate": zb,
                           "fz_plate": fz, "fz_floor": 0.0, "fz_lid": 0.0})
    meta = TracksMeta(frame_rate=frame_rate, diameter=diameter, cell_width=W, cell_height=H,
                      scenario="vibrated", frequency=frequency, gamma=gamma,
                      extra={"ball_mass": m, "engine": "synthetic"})
    rows = []
    per = 1.0 / frequency
    for (k1, t1), (k2, t2) in zip(ev[:-1], ev[1:]):
        if k1 == "off" and k2 == "on":
            c = math.floor(t1 / per)
            rows.append((c, t1 / per - c, t2 / per - c))
    return tracks, frames, meta, pd.DataFrame(rows, columns=["cycle", "takeoff_phase", "landing_phase"])
