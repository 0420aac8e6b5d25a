"""The paper's two experiments as continuum set-ups (SPEC §6).

A ``Setup`` says what the solver needs (initial state, body force g_eff(t), time span) and
how to read the result (frame, reference wall, flux line, plate motion). Internal units
(sigma = m = g = 1, t0 = sqrt(sigma/g)) inside; seconds only in ``output_times``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..config import RunConfig
from ..continuum.grid import StaggeredGrid, State
from ..drive import PlateDrive, drive_from_config


@dataclass
class Setup:
    """A scenario ready to run. Times in t0 units unless named ``_s``."""

    name: str
    frame: str  # "lab" or "boundary"
    reference_wall: str  # "top" (lid) or "bottom" (plate)
    initial: State
    body_force: Callable[[float], tuple[float, float]]
    t_start: float
    t_end: float
    t_zero: float  # solver time that is output time zero
    output_dt: float
    flux_face: int | None  # z-face index of the flux line (None: no line)
    drive: PlateDrive | None = None
    period: float | None = None  # t0
    t_max: float | None = None  # the run may be extended up to here (t0) until periodic
    min_cycles: int = 0  # cycles always run before the periodicity check (vibrated)
    periodic_tolerance: float = 0.0
    max_period: int = 1  # longest period [cycles] the periodicity check looks for
    patience_cycles: int = 0  # not periodic by then: go on only while converging (0: to t_max)

    @property
    def normal_sign(self) -> float:
        """n.z of the reference wall's inward normal (+1 plate, -1 lid)."""
        return 1.0 if self.reference_wall == "bottom" else -1.0


def initial_layer(cfg: RunConfig, grid: StaggeredGrid, bottom: bool) -> State:
    """A uniform layer of N balls at nu = 0.6, T = 0.1 g sigma, against the bottom or lid."""
    mass = cfg.cell.n_balls / cfg.cell.width  # column mass per unit width [m/sigma]
    if mass / (4 * 0.6 / math.pi) > 0.9 * grid.height:
        from ..errors import GranflowError

        raise GranflowError(
            f"cell.n_balls = {cfg.cell.n_balls} does not fit a cell {cfg.cell.height} D tall "
            f"(allowed: up to {int(0.9 * grid.height * 4 * 0.6 / math.pi * cfg.cell.width)})"
        )
    return State.uniform_layer(grid, mass, nu_layer=0.6, T=0.1, bottom=bottom)


def freefall_setup(cfg: RunConfig, grid: StaggeredGrid) -> Setup:
    """Lab frame: g up packs against the lid, |g| ramps to 0, then g flips down (t = 0)."""
    t0 = cfg.cell.t0
    ff = cfg.freefall
    pack, ramp, fall = ff.pack_time / t0, ff.ramp_time / t0, ff.fall_time / t0

    def body_force(t: float) -> tuple[float, float]:
        # t measured from the flip (t_zero = 0)
        if t >= 0.0:
            return 0.0, -1.0
        if t >= -ramp:
            return 0.0, -t / ramp if ramp > 0 else 0.0
        return 0.0, 1.0

    line_z = cfg.cell.height - ff.flux_line_depth
    face = int(round(line_z / grid.dz))
    if not 0 < face < grid.nz:
        from ..errors import GranflowError

        raise GranflowError(
            f"freefall.flux_line_depth = {ff.flux_line_depth}: allowed: > 0 and < {cfg.cell.height} [D]"
        )
    return Setup("freefall", "lab", "top", initial_layer(cfg, grid, bottom=False), body_force,
                 -(pack + ramp), fall, 0.0, 1.0 / (ff.output_rate * t0), face)


def vibrated_setup(cfg: RunConfig, grid: StaggeredGrid) -> Setup:
    """Plate frame: body force -(g + a_p(t)) with a_p from the sampled plate position."""
    t0 = cfg.cell.t0
    drive = drive_from_config(cfg)
    g_mm = cfg.cell.g * 1e3
    period = 1.0 / cfg.vibration.frequency / t0
    vib = cfg.vibration
    t_end = vib.cycles * period
    # a 1-cycle run is a smoke run: the periodicity check needs two cycles, so it is
    # neither extended nor checked (reported with period_cycles = 0)
    max_cycles = max(vib.max_cycles, vib.cycles) if vib.cycles >= 2 else vib.cycles
    if drive.period is None:  # a measured trajectory: extend only as far as it reaches
        max_cycles = max(min(max_cycles, int(drive.duration / t0 / period + 1e-9)), vib.cycles)
    if drive.period is None and drive.duration / t0 < t_end:
        from ..errors import GranflowError

        raise GranflowError(
            f"vibration.cycles = {cfg.vibration.cycles}: the trajectory CSV covers "
            f"{drive.duration:.4g} s, allowed: up to {int(drive.duration * cfg.vibration.frequency)} cycles"
        )

    def body_force(t: float) -> tuple[float, float]:
        return 0.0, -(1.0 + float(drive.acceleration(t * t0)) / g_mm)

    return Setup("vibrated", "boundary", "bottom", initial_layer(cfg, grid, bottom=True), body_force,
                 0.0, t_end, 0.0, 1.0 / (cfg.vibration.output_rate * t0), None, drive, period,
                 t_max=max_cycles * period, min_cycles=vib.cycles,
                 periodic_tolerance=vib.periodic_tolerance, max_period=vib.max_period,
                 patience_cycles=vib.patience_cycles)


def make_setup(cfg: RunConfig, grid: StaggeredGrid) -> Setup:
    return freefall_setup(cfg, grid) if cfg.scenario == "freefall" else vibrated_setup(cfg, grid)


def output_times(setup: Setup) -> np.ndarray:
    """Solver times of the output frames (t0), from t_start to t_end inclusive (to t_max,
    where the run may be extended until periodic; it stops at the first periodic cycle)."""
    t_last = setup.t_end if setup.t_max is None else max(setup.t_end, setup.t_max)
    n = int(math.floor((t_last - setup.t_start) / setup.output_dt + 1e-9))
    return setup.t_start + np.arange(n + 1) * setup.output_dt
