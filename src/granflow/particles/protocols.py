"""The two experiments as particle runs: free fall from the lid, and the vibrated layer.

Each protocol builds the initial state from a seeded generator, runs a
:class:`~granflow.particles.simulation.CellSimulation` and returns a
:class:`~granflow.particles.simulation.Recording` plus a :class:`RunInfo`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import ConfigError, RunConfig
from ..drive import drive_from_config
from .contact import ContactModel, automatic_timestep, reference_speed
from .geometry import (Cell, check_positions, hex_packing_against_lid, loose_layer_on_floor,
                       read_initial_state)
from .plunger import DrivenPlate, WithdrawingPlunger
from .simulation import CellSimulation, Recording, frame_plan, record


@dataclass(frozen=True)
class RunInfo:
    """What a run used: time step [s], reference impact speed [m/s], release frame (free fall)."""

    dt: float
    n_half: int
    impact_speed: float
    release_frame: int | None
    predicted_overlap: float  # m, elastic Hertz peak overlap at impact_speed


def _initial(cfg: RunConfig, cell: Cell, generated: np.ndarray, rng: np.random.Generator,
             floor: float) -> tuple[np.ndarray, np.ndarray]:
    xz = read_initial_state(cfg.dem.initial_state) if cfg.dem.initial_state else generated
    check_positions(xz, cell, floor=floor)
    v = rng.normal(0.0, cfg.dem.jitter_velocity * 1e-3, xz.shape)
    return xz, v


def _info(cfg: RunConfig, cell: Cell, speed: float, release_frame: int | None) -> RunInfo:
    n_half, dt = frame_plan(cfg.dem.frame_rate, automatic_timestep(cfg, cell, speed))
    overlap = ContactModel.from_config(cfg).peak_overlap(cell, speed)
    return RunInfo(dt, n_half, speed, release_frame, overlap)


@dataclass(frozen=True)
class Setup:
    """Everything a run needs before LAMMPS starts (built and validated without LAMMPS)."""

    cell: Cell
    xz: np.ndarray  # m, initial centres
    v: np.ndarray  # m/s, initial velocities
    path: object  # plunger trajectory with .position(t) [m]
    floor: bool  # a fixed floor wall under the plunger
    times: np.ndarray  # s, frame times
    t_start: float  # s, lab time at which LAMMPS starts
    info: RunInfo


def prepare_free_fall(cfg: RunConfig, rng: np.random.Generator) -> Setup:
    """Hexagonal packing held against the lid by the plunger, released at t = 0.

    The plunger holds the layer for ``dem.hold_time`` (recorded with t < 0), then
    withdraws as z0 - (a/2) t^2 with a = ``dem.withdraw_accel`` g. Frames run to
    ``dem.fall_time`` after release; the release is a frame (``release_frame``).
    """
    cell = Cell.from_config(cfg)
    packing = hex_packing_against_lid(cell, cfg.dem.jitter_position, rng)
    xz, v = _initial(cfg, cell, packing, rng, floor=0.0)
    z0 = float(np.min(xz[:, 1])) - cell.radius  # plunger touches the lowest ball
    if z0 < 0.0:
        raise ConfigError(f"free fall: the lowest ball (z = {(z0 + cell.radius) * 1e3:.4g} mm) "
                          f"leaves no room for the plunger above the floor")
    path = WithdrawingPlunger(z0, cfg.dem.withdraw_accel * cell.g)
    fr = cfg.dem.frame_rate
    n_hold = int(round(cfg.dem.hold_time * fr))
    n_fall = int(round(cfg.dem.fall_time * fr))
    times = np.arange(-n_hold, n_fall + 1) / fr
    info = _info(cfg, cell, reference_speed(cfg, cell), n_hold)
    return Setup(cell, xz, v, path, True, times, times[0] - 0.5 / fr, info)


def prepare_vibrated(cfg: RunConfig, rng: np.random.Generator) -> Setup:
    """A layer settled on the plate at rest, then driven by :class:`PlateDrive`.

    The plate is the floor under the whole layer (no separate floor wall): it rests at
    z = 0 while settling (``dem.settle_time``, unrecorded) and follows max(0, drive
    position) from t = 0 for ``dem.cycles`` cycles; frames cover the drive, t = 0 is the
    drive start.
    """
    cell = Cell.from_config(cfg)
    plate = DrivenPlate(drive_from_config(cfg))
    f = cfg.vibration.frequency
    duration = cfg.dem.cycles / f
    top = plate.max_height(duration)
    if top + cell.diameter > cell.height:
        raise ConfigError(
            f"the plate drive reaches z = {top * 1e3:.4g} mm: it leaves no room for a ball under "
            f"the lid at {cell.height * 1e3:.4g} mm (reduce vibration.gamma or raise cell.height)"
        )
    if plate.drive.period is None:
        plate.drive.true_position(np.array([duration]))  # a measured trace must cover the run
    rest = float(plate.position(np.array([-1.0]))[0])  # 0, or A for the sine
    layer = loose_layer_on_floor(cell, rest, cfg.dem.jitter_position, rng)
    xz, v = _initial(cfg, cell, layer, rng, floor=rest)
    fr = cfg.dem.frame_rate
    times = np.arange(int(round(duration * fr)) + 1) / fr
    info = _info(cfg, cell, reference_speed(cfg, cell, plate.max_speed()), None)
    n_settle = int(math.ceil(cfg.dem.settle_time * fr))  # whole frames of settling
    return Setup(cell, xz, v, plate, False, times, times[0] - 0.5 / fr - n_settle / fr, info)


PREPARE = {"freefall": prepare_free_fall, "vibrated": prepare_vibrated}


def prepare(cfg: RunConfig, rng: np.random.Generator | None = None) -> Setup:
    """The validated setup of ``cfg.scenario`` (raises ConfigError on an impossible config)."""
    return PREPARE[cfg.scenario](cfg, rng if rng is not None else np.random.default_rng(0))


def run_protocol(cfg: RunConfig, rng: np.random.Generator, diagnostics: bool = False
                 ) -> tuple[Recording, RunInfo]:
    """Run the protocol named by ``cfg.scenario`` and sample it at the camera rate."""
    s = prepare(cfg, rng)
    with CellSimulation(s.cell, ContactModel.from_config(cfg), s.xz, s.v, s.path, floor=s.floor,
                        n_half=s.info.n_half, dt=s.info.dt, t_start=s.t_start,
                        skin=cfg.dem.neighbor_skin, glass_drag=cfg.dem.glass_drag,
                        diagnostics=diagnostics) as sim:
        rec = record(sim, s.times)
    return rec, s.info
