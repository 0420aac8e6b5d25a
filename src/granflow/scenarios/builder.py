"""Map a resolved ``RunConfig`` to the continuum solver's plain-number inputs.

The continuum package takes numbers in internal units (sigma = m = g = 1, times in
t0 = sqrt(sigma/g)) and knows nothing of the config; this module is the one place that
reads the cell, grid, material, wall, solver and bc sections for it.
"""

from __future__ import annotations

from ..config import RunConfig
from ..continuum.grid import StaggeredGrid
from ..continuum.solver import ContinuumSolver, Model, Numerics
from ..continuum.walls import JenkinsWall, NormalCondition, normal_condition


def grid_of(cfg: RunConfig) -> StaggeredGrid:
    """The staggered grid: ``grid.nx`` x ``grid.nz`` cells over the cell [D = sigma], x
    periodic or between side walls (``grid.x_boundary``)."""
    return StaggeredGrid(cfg.grid.nx, cfg.grid.nz, cfg.cell.width, cfg.cell.height,
                         x_walls=cfg.grid.x_boundary == "walls")


def model_of(cfg: RunConfig) -> Model:
    """The kinetic-theory parameters (material section) and the Jenkins wall (wall section)."""
    m = cfg.material
    return Model(e0=m.e0, T0=m.T0, e_exponent=m.e_exponent, nu0=m.nu0, nu_vacuum=m.nu_vacuum,
                 nu_f=m.nu_f, nu_c=m.nu_c, nu_jam=m.jam_nu, K_jam=m.jam_stiffness,
                 stress_bound=m.stress_bound,
                 wall=JenkinsWall(cfg.wall.e_w, cfg.wall.mu_w, cfg.wall.energy_constant))


def numerics_of(cfg: RunConfig) -> Numerics:
    """The time-stepping parameters, seconds converted to t0."""
    s = cfg.solver
    t0 = cfg.cell.t0
    return Numerics(cfl=s.cfl, accel_c=s.accel_c, dt_min=s.dt_min / t0, dt_max=s.dt_max / t0,
                    T_floor=s.T_floor, nu_max=s.nu_max, time_scheme=s.time_scheme,
                    threads=s.threads, x_uniform_fast_path=s.x_uniform_fast_path,
                    density_limiter=s.density_limiter, wall_face_density=s.wall_face_density,
                    x_implicit=s.x_implicit)


def walls_of(cfg: RunConfig) -> tuple[NormalCondition, NormalCondition]:
    """(bottom, top) normal-velocity conditions: both ``bc`` ("old" / "new")."""
    bc = normal_condition(cfg.bc)
    return bc, bc


def build_solver(cfg: RunConfig) -> ContinuumSolver:
    """The continuum solver of a resolved config (validates, e.g. nu_max < nu_c); the side
    walls (``grid.x_boundary = "walls"``) take the run's ``bc`` as the floor and lid do."""
    bottom, top = walls_of(cfg)
    return ContinuumSolver(grid_of(cfg), model_of(cfg), numerics_of(cfg), bottom, top,
                           side=normal_condition(cfg.bc))
