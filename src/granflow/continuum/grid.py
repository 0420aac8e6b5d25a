"""The continuum grid and state (internal units: sigma = m = g = 1)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class StaggeredGrid:
    """A staggered 2D grid: ``nx`` columns of width ``width``, ``nz`` cells between the
    bottom wall (z = 0) and the top wall (z = height) [sigma]. x is periodic, or bounded by
    side walls at x = 0 and x = width (``x_walls``); then u has nx + 1 faces, faces 0 and
    nx being the walls."""

    nx: int
    nz: int
    width: float
    height: float
    x_walls: bool = False

    @property
    def nxu(self) -> int:
        """Number of stored x-faces of u: nx (periodic), nx + 1 (side walls)."""
        return self.nx + 1 if self.x_walls else self.nx

    @property
    def dx(self) -> float:
        return self.width / self.nx

    @property
    def dz(self) -> float:
        return self.height / self.nz

    @property
    def z_cells(self) -> np.ndarray:
        """Cell-centre heights [sigma]."""
        return (np.arange(self.nz) + 0.5) * self.dz

    @property
    def z_faces(self) -> np.ndarray:
        """z-face heights, walls included [sigma]."""
        return np.arange(self.nz + 1) * self.dz

    @property
    def x_cells(self) -> np.ndarray:
        return (np.arange(self.nx) + 0.5) * self.dx

    @property
    def cell_area(self) -> float:
        return self.dx * self.dz


@dataclass
class State:
    """Fields at one time: rho, T at cells (nx, nz); u on x-faces (nx, nz), or (nx+1, nz)
    between side walls; w on z-faces (nx, nz+1), the walls included. ``t`` is the solver time [t0]."""

    rho: np.ndarray
    u: np.ndarray
    w: np.ndarray
    T: np.ndarray
    t: float = 0.0
    extra: dict = field(default_factory=dict)

    def copy(self) -> "State":
        return State(self.rho.copy(), self.u.copy(), self.w.copy(), self.T.copy(), self.t,
                     dict(self.extra))

    @classmethod
    def uniform_layer(cls, grid: StaggeredGrid, mass: float, nu_layer: float = 0.6, T: float = 0.1,
                      bottom: bool = True, fringe: float = 1e-8) -> "State":
        """A uniform layer of the given column mass per unit width [m/sigma] at area
        fraction ``nu_layer``, against the bottom (or top) wall, a thin gas elsewhere."""
        rho_layer = 4.0 * nu_layer / np.pi
        h = mass / rho_layer
        z = grid.z_faces
        # exact cell overlap with [0, h] (or [H-h, H])
        lo, hi = (0.0, h) if bottom else (grid.height - h, grid.height)
        frac = np.clip((np.minimum(z[1:], hi) - np.maximum(z[:-1], lo)) / grid.dz, 0.0, 1.0)
        col = rho_layer * frac + fringe
        col *= mass / (col.sum() * grid.dz)
        rho = np.tile(col, (grid.nx, 1))
        return cls(rho, np.zeros((grid.nxu, grid.nz)), np.zeros((grid.nx, grid.nz + 1)),
                   np.full((grid.nx, grid.nz), float(T)))
