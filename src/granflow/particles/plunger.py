"""Plunger trajectories [m, s] and their piecewise-cubic hand-over to LAMMPS.

The plunger is a granular wall (a LAMMPS ``plane`` region) moved by an equal-style variable.
Python re-defines that variable before every half-frame chunk as the cubic Hermite
interpolant of the true trajectory over the chunk (end positions exact, one-sided end
velocities), so the wall follows the prescribed path to round-off for the free-fall
withdrawal (a parabola) and to ~1e-15 m for the half-sine; a velocity jump (the plunger
emerging) is kept sharp when it falls on a chunk boundary (it does for f = 10 Hz at
840 frames/s) and is otherwise spread over one half-frame (0.6 ms).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..drive import PlateDrive


@dataclass(frozen=True)
class WithdrawingPlunger:
    """Free fall: rest at ``z0`` [m] for t < 0, then z0 - a t^2 / 2 (``accel`` [m/s^2])."""

    z0: float
    accel: float

    def position(self, t):
        t = np.asarray(t, float)
        tp = np.maximum(t, 0.0)
        return self.z0 - 0.5 * self.accel * tp**2


@dataclass(frozen=True)
class DrivenPlate:
    """Vibrated: the plate of :class:`PlateDrive` as the floor under the layer [m].

    At rest on the floor (z = 0) for t < 0 (settling), then ``max(0, drive.true_position)``:
    a measured trace that dips below the floor leaves the floor as the lower boundary.
    The sine is raised by its amplitude (``drive.floor_offset``): it rests at z = A for
    t < 0 and moves as A (1 + sin 2 pi f t), touching the floor at its lowest point.
    """

    drive: PlateDrive

    def position(self, t):
        t = np.asarray(t, float)
        off = self.drive.floor_offset
        z = np.maximum(0.0, off + self.drive.true_position(np.maximum(t, 0.0))) * 1e-3
        return np.where(t < 0.0, off * 1e-3, z)

    def max_speed(self) -> float:
        """Largest plate speed [m/s] over one period (or the measured trace)."""
        span = self.drive.duration
        t = np.linspace(0.0, span, 20001)
        return float(np.max(np.abs(np.diff(self.position(t)) / np.diff(t))))

    def max_height(self, t_end: float) -> float:
        """Highest plate position [m] up to ``t_end`` [s]."""
        t = np.linspace(0.0, min(t_end, self.drive.duration), 20001)
        return float(np.max(self.position(t)))


def hermite_coefficients(path, t_a: float, t_b: float) -> tuple[float, float, float, float]:
    """(c0, c1, c2, c3) of z(t_a + u) = c0 + c1 u + c2 u^2 + c3 u^3 on [t_a, t_b] [m, s].

    Cubic Hermite through the path's end positions with one-sided end velocities, so a
    kink at a chunk boundary stays a kink.
    """
    tau = t_b - t_a
    h = 1e-3 * tau
    za, zb = (float(v) for v in path.position(np.array([t_a, t_b])))
    # one-sided second-order differences: exact for the parabola, blind to a kink outside
    va = (-3.0 * za + 4.0 * float(path.position(t_a + h)) - float(path.position(t_a + 2 * h))) / (2 * h)
    vb = (3.0 * zb - 4.0 * float(path.position(t_b - h)) + float(path.position(t_b - 2 * h))) / (2 * h)
    c2 = (3.0 * (zb - za) / tau - 2.0 * va - vb) / tau
    c3 = (2.0 * (za - zb) / tau + va + vb) / tau**2
    return za, va, c2, c3


def lammps_displacement_formula(coeffs, lammps_t_a: float, z_ref: float) -> str:
    """Equal-style variable text: plunger displacement from ``z_ref`` as a cubic in LAMMPS time."""
    c0, c1, c2, c3 = coeffs
    u = f"(time-{lammps_t_a:.17g})"
    return f"{c0 - z_ref:.17g}+{c1:.17g}*{u}+{c2:.17g}*{u}^2+{c3:.17g}*{u}^3"
