"""The three sources of a wide-cell study, each reduced to the same record: time [s],
nu(t, z, x) and the vertical mass flux nu w(t, z, x) [mm/s] in the plate frame on bins of
1 D, and the plate force per unit weight (t).

* continuum (``bc`` "new" or "old"): the builder's solver and set-up, with a seeded
  relative x-perturbation of the initial layer (``PERTURBATION``, mass kept to round-off:
  a uniform layer in a periodic cell would stay uniform for ever) and a
  :class:`FieldRecorder` observer for the 2 D fields; side walls (``grid.x_boundary =
  "walls"``) when the config schema has that key, periodic x otherwise.
* particles: one LAMMPS repeat (``granflow.particles.run_one``), velocities by finite
  differences along the tracks, maps by :func:`granflow.fields.maps.track_maps`.
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
from dataclasses import dataclass

import numpy as np

from ..config import RunConfig
from ..fields.maps import block_mean
from ..scenarios.observers import BaseObserver

#: rms relative x-perturbation of the continuum's initial layer (seeded, zero mean)
PERTURBATION = 0.01


@dataclass
class SourceRecord:
    """One run of one source on the study's bins (plate frame, lengths in D)."""

    source: str  # "particles", "new", "old"
    t: np.ndarray  # s
    x: np.ndarray  # D, bin centres
    z: np.ndarray  # D, bin centres
    nu: np.ndarray  # (t, z, x)
    flux: np.ndarray  # (t, z, x) nu w [mm/s]
    force: np.ndarray  # (t,) plate force on the grains per unit weight [g]
    wall_seconds: float
    x_boundary: str
    note: str = ""


def has_x_boundary_key() -> bool:
    """Whether the config schema has ``grid.x_boundary`` (side walls in the continuum)."""
    from ..config.schema import GridSettings

    return "x_boundary" in GridSettings.model_fields


class FieldRecorder(BaseObserver):
    """Records nu(z, x) and the mass flux nu w(z, x) at cell centres at every output frame."""

    def __init__(self):
        self.t: list[float] = []
        self.nu: list[np.ndarray] = []
        self.flux: list[np.ndarray] = []

    def handle(self, state, frame: int) -> None:
        rho = state.rho
        self.t.append(float(state.t))
        self.nu.append((math.pi / 4.0 * rho).T.copy())
        self.flux.append((math.pi / 8.0 * rho * (state.w[:, 1:] + state.w[:, :-1])).T.copy())


def perturb_layer(rho: np.ndarray, amplitude: float, seed: int) -> None:
    """Multiply each column of ``rho`` (nx, nz) by 1 + amplitude r_i (r seeded, zero mean,
    unit rms), in place; the total mass is unchanged to round-off."""
    r = np.random.default_rng(seed).normal(0.0, 1.0, rho.shape[0])
    r = (r - r.mean()) / (r.std() or 1.0)
    rho *= (1.0 + amplitude * r)[:, None]


def run_continuum(cfg: RunConfig, seed: int = 0) -> SourceRecord:
    """The continuum run of ``cfg`` (its ``bc``) with the 2 D recorder, on 1 D bins."""
    from ..scenarios.runner import prepare, run

    solver, setup = prepare(cfg)
    perturb_layer(setup.initial.rho, PERTURBATION, seed)
    setup = dataclasses.replace(setup, t_max=None)  # a fixed number of cycles, no periodicity check
    rec = FieldRecorder()
    t0 = _time.perf_counter()
    ds, _ = run(cfg, prepared=(solver, setup), observers=[rec])
    wall = _time.perf_counter() - t0
    D = cfg.cell.diameter_mm
    # 1 D bins, or the grid's own cells where it is coarser than 1 D (no upsampling)
    nxb = min(int(round(cfg.cell.width)), cfg.grid.nx)
    nzb = min(int(round(cfg.cell.height)), cfg.grid.nz)
    nu = block_mean(np.asarray(rec.nu), nzb, nxb)
    flux = block_mean(np.asarray(rec.flux), nzb, nxb) * D / cfg.cell.t0  # mm/s
    n = min(len(rec.t), ds.sizes["time"])
    xb = getattr(cfg.grid, "x_boundary", "periodic")
    return SourceRecord(cfg.bc, ds["time"].values[:n], (np.arange(nxb) + 0.5) * cfg.cell.width / nxb,
                        (np.arange(nzb) + 0.5) * cfg.cell.height / nzb, nu[:n], flux[:n],
                        ds["force_bottom"].values[:n], wall, xb)


def run_particles(cfg: RunConfig, seed_repeat: int = 0) -> SourceRecord:
    """One DEM repeat of ``cfg`` reduced to maps on 1 D bins (side walls always)."""
    from ..fields.kinematics import track_velocities
    from ..fields.maps import MapGrid, track_maps
    from ..particles import run_one

    t0 = _time.perf_counter()
    tracks, frames, meta = run_one(cfg, seed_repeat)
    D = cfg.cell.diameter_mm
    tracks = track_velocities(tracks, frames["time"])
    mg = MapGrid.of(cfg.cell.width * D, cfg.cell.height * D, D, 1.0)
    t, maps = track_maps(tracks, frames, D, mg, pixels_per_diameter=4, average_diameters=1.0)
    wall = _time.perf_counter() - t0
    from ..particles.geometry import Cell

    mass = Cell.from_config(cfg).mass * cfg.cell.n_balls
    fz = np.nan_to_num(frames["fz_plate"].to_numpy(float)) if "fz_plate" in frames else np.zeros(len(t))
    force = fz / (mass * cfg.cell.g) if mass > 0 else np.full(len(t), np.nan)
    return SourceRecord("particles", t, mg.x / D, mg.z / D, maps[:, 0], maps[:, 2], force, wall, "walls",
                        note=f"{meta.extra.get('steps', 0)} steps of {meta.extra.get('timestep_s', 0):.3g} s")
