"""The three sources of a wide-cell study, each reduced to the same record: time [s],
nu(t, z, x) and the vertical mass flux nu w(t, z, x) [mm/s] in the plate frame on bins of
1 D, the plate force per unit weight (t), and the five velocity channels of
:data:`granflow.fields.pipeline.VELOCITY_CHANNELS` (nu, nu u, nu w, nu u^2, nu w^2 with
velocities in mm/s) per frame, from which :func:`granflow.fields.maps.nu_T_maps` gives
T(x, z, phase) the same way for every source (the continuum's second moments are
nu (u^2 + T) and nu (w^2 + T): its T is isotropic).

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
    channels: np.ndarray | None = None  # (t, 5, z, x) VELOCITY_CHANNELS sums, mm/s (None: not recorded)


def has_x_boundary_key() -> bool:
    """Whether the config schema has ``grid.x_boundary`` (side walls in the continuum)."""
    from ..config.schema import GridSettings

    return "x_boundary" in GridSettings.model_fields


def cell_centre_u(u: np.ndarray, nx: int) -> np.ndarray:
    """u at cell centres (nx, nz) from x-faces: (nx, nz) periodic (face i left of cell i)
    or (nx + 1, nz) between side walls."""
    if u.shape[0] == nx + 1:
        return 0.5 * (u[:-1] + u[1:])
    return 0.5 * (u + np.roll(u, -1, axis=0))


class FieldRecorder(BaseObserver):
    """Records nu(z, x), the mass flux nu w(z, x) and the five velocity channels (solver
    units) at cell centres at every output frame."""

    def __init__(self):
        self.t: list[float] = []
        self.nu: list[np.ndarray] = []
        self.flux: list[np.ndarray] = []
        self.channels: list[np.ndarray] = []

    def handle(self, state, frame: int) -> None:
        rho = state.rho
        nu = math.pi / 4.0 * rho
        w = 0.5 * (state.w[:, 1:] + state.w[:, :-1])
        u = cell_centre_u(state.u, rho.shape[0])
        self.t.append(float(state.t))
        self.nu.append(nu.T.copy())
        self.flux.append((nu * w).T.copy())
        self.channels.append(np.stack([nu, nu * u, nu * w, nu * (u * u + state.T),
                                       nu * (w * w + state.T)]).transpose(0, 2, 1).astype(np.float32))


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
    v0 = D / cfg.cell.t0  # mm/s per solver velocity unit
    flux = block_mean(np.asarray(rec.flux), nzb, nxb) * v0  # mm/s
    ch = block_mean(np.asarray(rec.channels, float), nzb, nxb)
    ch *= np.array([1.0, v0, v0, v0 * v0, v0 * v0])[None, :, None, None]
    n = min(len(rec.t), ds.sizes["time"])
    xb = getattr(cfg.grid, "x_boundary", "periodic")
    return SourceRecord(cfg.bc, ds["time"].values[:n], (np.arange(nxb) + 0.5) * cfg.cell.width / nxb,
                        (np.arange(nzb) + 0.5) * cfg.cell.height / nzb, nu[:n], flux[:n],
                        ds["force_bottom"].values[:n], wall, xb, channels=ch[:n])


def run_particles(cfg: RunConfig, seed_repeat: int = 0) -> SourceRecord:
    """One DEM repeat of ``cfg`` reduced to maps on 1 D bins (side walls always)."""
    from ..particles import run_one

    t0 = _time.perf_counter()
    tracks, frames, meta = run_one(cfg, seed_repeat)
    return particles_record(cfg, tracks, frames, meta, t0)


def particles_record(cfg: RunConfig, tracks, frames, meta, t0: float | None = None) -> SourceRecord:
    """A DEM repeat's (tracks, frames, meta) reduced to the study's record (``t0``: the
    perf_counter at the run's start, for its wall seconds; None: the reduction only)."""
    from ..fields.kinematics import track_velocities
    from ..fields.maps import MapGrid, track_maps

    t0 = _time.perf_counter() if t0 is None else t0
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
                        note=f"{meta.extra.get('steps', 0)} steps of {meta.extra.get('timestep_s', 0):.3g} s",
                        channels=maps)
