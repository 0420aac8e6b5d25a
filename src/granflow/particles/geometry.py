"""Cell geometry and initial ball positions. Lengths in metres unless a name says ``_mm``.

Lab frame (SPEC §10): x from the left wall, z up from the container floor. In LAMMPS
(``dimension 2``) the lab z is the simulation y axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import ConfigError, RunConfig
from ..packing import ROW_SPACING, balls_per_hex_row, hex_lattice
from ..units import ball_mass
LOOSE_SPACING = 1.05  # lattice spacing of the pre-settling layer [D]
OVERLAP_TOLERANCE = 1e-6  # allowed overlap in a user-given initial state [D]


@dataclass(frozen=True)
class Cell:
    """The cell in SI: ball diameter, width, height [m], ball mass [kg], gravity [m/s^2]."""

    diameter: float
    width: float
    height: float
    n_balls: int
    mass: float
    g: float

    @classmethod
    def from_config(cls, cfg: RunConfig) -> "Cell":
        d = cfg.cell.diameter_mm * 1e-3
        if cfg.cell.width < 1.0 or cfg.cell.height < 1.0:
            raise ConfigError("cell.width and cell.height must exceed one ball diameter")
        mass = ball_mass(d, cfg.dem.density)  # a real (3D) steel sphere
        return cls(d, cfg.cell.width * d, cfg.cell.height * d, cfg.cell.n_balls, mass, cfg.cell.g)

    @property
    def radius(self) -> float:
        return 0.5 * self.diameter


def hex_packing_against_lid(cell: Cell, jitter: float, rng: np.random.Generator) -> np.ndarray:
    """Centres (x, z) [m] of a hexagonal packing whose top row touches the lid.

    Rows of ``balls_per_hex_row`` balls, alternately shifted by D/2; a partial row (N not a
    multiple of the row size) is the bottom one, centred. ``jitter`` [D] is the rms vertical
    displacement; the row spacing is widened by 3 jitter so no two balls overlap.
    """
    d, n = cell.diameter, cell.n_balls
    w_d, h_d = cell.width / d, cell.height / d
    per_row = balls_per_hex_row(w_d)
    if per_row < 1:
        raise ConfigError(f"invalid value cell.width = {w_d}: a hexagonal row needs at least 1.5 D")
    rows = math.ceil(n / per_row)
    spacing = ROW_SPACING + 3.0 * jitter
    packing_height = (rows - 1) * spacing + 1.0 + 3.0 * jitter
    if packing_height > h_d:
        n_max = per_row * (int((h_d - 1.0 - 3.0 * jitter) / spacing) + 1)
        raise ConfigError(
            f"invalid value cell.n_balls = {n}: a hexagonal packing of {rows} rows does not fit "
            f"a {h_d:g} D tall cell; allowed: <= {n_max}"
        )
    xz = hex_lattice(n, per_row, spacing, centre_partial=True)
    xz[:, 1] = h_d - 0.5 - 1.5 * jitter - xz[:, 1]  # row 0 at the top
    if jitter > 0:
        xz[:, 1] += np.clip(rng.normal(0.0, jitter, len(xz)), -1.5 * jitter, 1.5 * jitter)
    return xz * d


def loose_layer_on_floor(cell: Cell, floor: float, jitter: float,
                         rng: np.random.Generator) -> np.ndarray:
    """Centres (x, z) [m] of a loose square lattice (spacing 1.05 D) resting above ``floor``.

    The layer then settles under gravity. ``jitter`` [D] is the rms random displacement,
    clipped so that balls never overlap.
    """
    d, n = cell.diameter, cell.n_balls
    w_d = cell.width / d
    per_row = int(math.floor((w_d - 1.0) / LOOSE_SPACING + 1e-9)) + 1
    rows = math.ceil(n / per_row)
    top = floor / d + 0.5 + (rows - 1) * LOOSE_SPACING + 0.5
    if top > cell.height / d:
        n_max = per_row * int((cell.height / d - floor / d - 1.0) / LOOSE_SPACING + 1)
        raise ConfigError(
            f"invalid value cell.n_balls = {n}: the layer ({rows} rows) does not fit the cell "
            f"above the plate; allowed: <= {n_max}"
        )
    gap = (w_d - 1.0 - (per_row - 1) * LOOSE_SPACING) / 2.0
    pts = [(0.5 + gap + i * LOOSE_SPACING, floor / d + 0.5 + 0.01 + r * LOOSE_SPACING)
           for r in range(rows) for i in range(min(per_row, n - r * per_row))]
    xz = np.asarray(pts, float)
    if jitter > 0:
        lim = 0.45 * (LOOSE_SPACING - 1.0)
        xz += np.clip(rng.normal(0.0, jitter, xz.shape), -lim, lim)
        xz[:, 0] = np.clip(xz[:, 0], 0.5, w_d - 0.5)
    return xz * d


def read_initial_state(path: str | Path) -> np.ndarray:
    """Ball centres from a CSV with columns x [mm], z [mm] (a header line allowed) -> [m]."""
    p = Path(path)
    try:
        raw = np.genfromtxt(p, delimiter=",", dtype=float, skip_header=0)
    except OSError:
        raise ConfigError(f"dem.initial_state = '{p}': file not found") from None
    raw = np.atleast_2d(raw)
    if raw.size and np.isnan(raw[0]).all():
        raw = raw[1:]  # header
    if raw.ndim != 2 or raw.shape[1] < 2 or not np.isfinite(raw[:, :2]).all():
        raise ConfigError(f"dem.initial_state = '{p}': needs rows of 'x_mm, z_mm' numbers")
    return raw[:, :2] * 1e-3


def check_positions(xz: np.ndarray, cell: Cell, floor: float = 0.0,
                    tolerance: float = OVERLAP_TOLERANCE) -> None:
    """Raise ConfigError unless the N centres [m] lie inside the cell and do not overlap."""
    d = cell.diameter
    if len(xz) != cell.n_balls:
        raise ConfigError(f"initial state has {len(xz)} balls, cell.n_balls = {cell.n_balls}")
    tol = tolerance * d
    x, z = xz[:, 0], xz[:, 1]
    out = (x < cell.radius - tol) | (x > cell.width - cell.radius + tol) | \
          (z < floor + cell.radius - tol) | (z > cell.height - cell.radius + tol)
    if out.any():
        i = int(np.argmax(out))
        raise ConfigError(
            f"ball {i} at x = {x[i] * 1e3:.4g} mm, z = {z[i] * 1e3:.4g} mm is outside the cell "
            f"({cell.width * 1e3:.4g} x {cell.height * 1e3:.4g} mm, ball radius {cell.radius * 1e3:.4g} mm)"
        )
    if len(xz) > 1:
        diff = xz[:, None, :] - xz[None, :, :]
        dist = np.sqrt((diff**2).sum(-1))
        np.fill_diagonal(dist, np.inf)
        i, j = np.unravel_index(np.argmin(dist), dist.shape)
        if dist[i, j] < d - tol:
            raise ConfigError(
                f"balls {min(i, j)} and {max(i, j)} overlap by {(d - dist[i, j]) / d:.3g} D "
                f"(centres {dist[i, j] * 1e3:.4g} mm apart, diameter {d * 1e3:.4g} mm)"
            )
