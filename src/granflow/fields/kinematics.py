"""Per-particle and whole-layer kinematics from tracks (SPEC §7, §8): numerics only.

Lengths in mm, times in s, accelerations in g unless a name says otherwise.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import signal
from ..units import G_SI


def track_velocities(tracks: pd.DataFrame, time_of_frame: pd.Series) -> pd.DataFrame:
    """Add ``vx``, ``vz`` [mm/s] by finite differences along each track.

    Central differences (x[k+1] - x[k-1]) / (t[k+1] - t[k-1]) inside a track, one-sided
    at its ends (uses the real frame times, so gaps are handled); NaN for one-frame tracks.
    ``time_of_frame`` maps frame -> time [s].
    """
    df = tracks.sort_values(["particle", "frame"]).copy()
    t = df["frame"].map(time_of_frame).to_numpy(float)
    p = df["particle"].to_numpy()
    same_prev = np.r_[False, p[1:] == p[:-1]]
    same_next = np.r_[p[:-1] == p[1:], False]
    idx = np.arange(len(df))
    lo = np.where(same_prev, idx - 1, idx)
    hi = np.where(same_next, idx + 1, idx)
    dt = t[hi] - t[lo]
    for c, v in (("x", "vx"), ("z", "vz")):
        y = df[c].to_numpy(float)
        with np.errstate(invalid="ignore", divide="ignore"):
            df[v] = np.where(dt > 0, (y[hi] - y[lo]) / np.where(dt > 0, dt, 1.0), np.nan)
    return df.sort_values(["frame", "particle"]).reset_index(drop=True)


def a_b_from_cm(z_cm_mm: np.ndarray, dt: float, normal_z: float, smoothing: float = 5e-3,
                g: float = G_SI) -> np.ndarray:
    """a_b_cm = (a_CM,z + g)/g (n.z) [g] from the lab-frame centre of mass [mm].

    a_CM,z is the central second difference of z_cm, then a centred top-hat of
    ``smoothing`` s (the lab's recipe for the plate, SPEC §6). ``normal_z`` is n.z of the
    reference wall's inward normal (-1 lid, +1 plate).
    """
    a = signal.second_difference(z_cm_mm, dt) * 1e-3  # m/s^2
    a = signal.tophat(a, dt, smoothing) if smoothing > 0 else a
    return (a + g) / g * normal_z


def a_b_from_forces(force_z: np.ndarray, total_mass: float, normal_z: float,
                    g: float = G_SI) -> np.ndarray:
    """a_b = F_z (n.z) / (M g) [g] from the reference wall's force on the grains [N]."""
    return np.asarray(force_z, float) * normal_z / (total_mass * g)


def line_crossings(tracks: pd.DataFrame, time_of_frame: pd.Series, z_line: float,
                   z_column: str = "z") -> tuple[np.ndarray, np.ndarray]:
    """Crossings of the horizontal line z = ``z_line`` between consecutive frames of a track.

    Returns (time [s], sign) per crossing: sign +1 downward, -1 upward; the time is
    linearly interpolated within the frame interval. Tracks with gaps are differenced
    across the gap (a particle does not cross unseen and come back in the same gap).
    """
    df = tracks.sort_values(["particle", "frame"])
    t = df["frame"].map(time_of_frame).to_numpy(float)
    return signal.line_crossings(df["particle"].to_numpy(), t, df[z_column].to_numpy(float), z_line)
