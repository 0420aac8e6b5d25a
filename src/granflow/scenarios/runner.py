"""Run a scenario: step the solver frame by frame, record, checkpoint, build the dataset.

``run(cfg)`` returns an ``xarray.Dataset`` with the variables of SPEC §10; ``write_run``
writes it atomically. A checkpoint (``OUT.ckpt.npz``) is written every
``solver.checkpoint_seconds`` of wall time and removed at the end; ``resume=True``
continues from it and gives output identical to an uninterrupted run.
"""

from __future__ import annotations

import hashlib
import json
import math
import zipfile
import time
from pathlib import Path
from typing import Callable

import numpy as np

from ..config import RunConfig
from ..continuum.grid import State
from ..continuum.solver import ContinuumSolver, StepReport
from ..atomic import atomic_write
from ..atomic import write_netcdf as write_run  # noqa: F401 - the run's NetCDF writer
from ..errors import GranflowError, SolverError
from .builder import build_solver
from .setups import Setup, make_setup, output_times

Progress = Callable[[float, float], None]  # (simulated seconds done, total)

_SERIES = ("force_bottom", "force_top", "contact_bottom", "contact_top", "g_eff", "mass", "z_cm",
           "mass_above", "limiter", "cap", "floor_energy")


class Recorder:
    """Frame records: horizontally averaged profiles and wall series, interval-averaged
    wall forces (impulse over the frame interval / interval)."""

    def __init__(self, solver: ContinuumSolver, setup: Setup, n_frames: int):
        g = solver.grid
        self.solver, self.setup = solver, setup
        self.nu = np.zeros((n_frames, g.nz))
        self.w = np.zeros((n_frames, g.nz))
        self.T = np.zeros((n_frames, g.nz))
        self.series = {k: np.zeros(n_frames) for k in _SERIES}
        self.n = 0
        self._acc = np.zeros(8)  # impulse bottom, top, contact b, contact t, time, limiter, g_eff, cap
        self._floor = 0.0
        self.mass0 = solver.mass(setup.initial)

    def on_step(self, state: State, dt: float, r: StepReport) -> None:
        a = self._acc
        a[0] += r.force_bot * dt
        a[1] += r.force_top * dt
        a[2] += r.frac_bot * dt
        a[3] += r.frac_top * dt
        a[4] += dt
        a[5] += r.limiter
        a[7] += r.cap
        a[6] += self.setup.body_force(state.t)[1] * dt  # the step used g_eff(t_new)
        self._floor += r.floor_energy

    def record(self, state: State) -> None:
        s, g, j = self.solver, self.solver.grid, self.n
        rho = state.rho.mean(axis=0)
        self.nu[j] = math.pi / 4.0 * rho
        mflux_c = 0.5 * (state.rho[:, :] * (state.w[:, 1:] + state.w[:, :-1]))
        with np.errstate(invalid="ignore", divide="ignore"):
            wc = np.where(rho > 1e-12, mflux_c.mean(axis=0) / np.maximum(rho, 1e-300), 0.0)
            Tm = np.where(rho > 1e-12, (state.rho * state.T).mean(axis=0) / np.maximum(rho, 1e-300),
                          state.T.mean(axis=0))
        self.w[j] = wc
        self.T[j] = Tm
        M = s.mass(state)
        a = self._acc
        ser = self.series
        if a[4] > 0:
            ser["force_bottom"][j] = a[0] / a[4] / M
            ser["force_top"][j] = a[1] / a[4] / M
            ser["contact_bottom"][j] = a[2] / a[4]
            ser["contact_top"][j] = a[3] / a[4]
            ser["g_eff"][j] = a[6] / a[4]
        else:  # first frame: instantaneous values of the last step
            r = s.report
            ser["force_bottom"][j] = r.S_bot.sum() * g.dx / M
            ser["force_top"][j] = r.S_top.sum() * g.dx / M
            ser["contact_bottom"][j] = r.contact_bot.mean()
            ser["contact_top"][j] = r.contact_top.mean()
            ser["g_eff"][j] = self.setup.body_force(state.t)[1]
        ser["limiter"][j] = a[5]
        ser["cap"][j] = a[7]
        ser["floor_energy"][j] = self._floor
        ser["mass"][j] = M / self.mass0
        ser["z_cm"][j] = s.centre_of_mass(state)
        if self.setup.flux_face is not None:
            ser["mass_above"][j] = state.rho[:, self.setup.flux_face:].sum() * g.cell_area
        a[:] = 0.0
        self.n += 1

    # checkpoint support
    def arrays(self) -> dict[str, np.ndarray]:
        d = {"rec_nu": self.nu, "rec_w": self.w, "rec_T": self.T, "rec_acc": self._acc,
             "rec_floor": np.array([self._floor]), "rec_n": np.array([self.n])}
        d.update({f"ser_{k}": v for k, v in self.series.items()})
        return d

    def restore(self, d) -> None:
        self.nu[:] = d["rec_nu"]
        self.w[:] = d["rec_w"]
        self.T[:] = d["rec_T"]
        self._acc[:] = d["rec_acc"]
        self._floor = float(d["rec_floor"][0])
        self.n = int(d["rec_n"][0])
        for k in self.series:
            self.series[k][:] = d[f"ser_{k}"]


def _config_key(cfg: RunConfig) -> str:
    """What a checkpoint must match to be resumed: the resolved config, except the
    checkpoint interval (which does not change the numbers)."""
    d = cfg.model_dump(mode="json")
    d["solver"].pop("checkpoint_seconds", None)
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()


def _save_checkpoint(path: Path, state: State, solver: ContinuumSolver, rec: Recorder,
                     frame: int, config_key: str = "") -> None:
    def put(tmp: Path) -> None:  # to a file object: savez would append .npz to a name
        with open(tmp, "wb") as fh:
            np.savez(fh, rho=state.rho, u=state.u, w=state.w, T=state.T, t=np.array([state.t]),
                     solver=np.array([solver.dt_last, solver.amax, solver.steps, solver.retries,
                                      np.nan if solver._dt_stable is None else solver._dt_stable]),
                     frame=np.array([frame]), config=np.array(config_key), **rec.arrays())

    atomic_write(path, put)  # no half-written checkpoint left behind (e.g. disk full)


def _load_checkpoint(path: Path, state: State, solver: ContinuumSolver, rec: Recorder,
                     config_key: str = "") -> int:
    try:
        d = np.load(path)
        if "config" in d.files and config_key and str(d["config"]) != config_key:
            raise GranflowError(f"checkpoint '{path}' was written by a different configuration; "
                                "delete it or run without --resume")
        state.rho, state.u, state.w, state.T = (d["rho"].copy(), d["u"].copy(), d["w"].copy(),
                                                d["T"].copy())
        state.t = float(d["t"][0])
        sv = d["solver"]
        solver.dt_last, solver.amax = float(sv[0]), float(sv[1])
        solver.steps, solver.retries = int(sv[2]), int(sv[3])
        # the stability limit of the next step as the uninterrupted run has it (not recomputed)
        solver._dt_stable = float(sv[4]) if sv.size > 4 and np.isfinite(sv[4]) else None
        rec.restore(d)
        return int(d["frame"][0])
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise GranflowError(f"checkpoint '{path}' is unreadable ({exc}); delete it to start afresh") from None


def prepare(cfg: RunConfig) -> tuple[ContinuumSolver, Setup]:
    """Build (and so validate) the solver and the scenario set-up of ``cfg``."""
    solver = build_solver(cfg)
    return solver, make_setup(cfg, solver.grid)


def run(cfg: RunConfig, progress: Progress | None = None, checkpoint: Path | None = None,
        resume: bool = False, prepared: tuple[ContinuumSolver, Setup] | None = None):
    """Run the continuum scenario of ``cfg``; returns (dataset, cost dict)."""
    from .dataset import build_dataset

    solver, setup = prepared or prepare(cfg)
    times = output_times(setup)
    state = setup.initial.copy()
    state.t = setup.t_start
    rec = Recorder(solver, setup, times.size)
    start_frame = 0
    ckey = _config_key(cfg) if checkpoint is not None else ""
    if resume and checkpoint is not None and checkpoint.exists():
        start_frame = _load_checkpoint(checkpoint, state, solver, rec, ckey)
    else:
        rec.record(state)
        start_frame = 1
    t_sim0 = time.perf_counter()
    last_ckpt = time.monotonic()
    wall_elapsed = 0.0
    t0 = cfg.cell.t0
    total = (setup.t_end - setup.t_start) * t0
    try:
        for j in range(start_frame, times.size):
            ts = time.perf_counter()
            solver.advance(state, times[j], setup.body_force, rec.on_step)
            wall_elapsed += time.perf_counter() - ts
            rec.record(state)
            if progress is not None:
                progress((times[j] - setup.t_start) * t0, total)
            if checkpoint is not None and time.monotonic() - last_ckpt > cfg.solver.checkpoint_seconds:
                _save_checkpoint(checkpoint, state, solver, rec, j + 1, ckey)
                last_ckpt = time.monotonic()
    except SolverError as exc:
        if checkpoint is not None:
            _save_checkpoint(checkpoint, state, solver, rec, rec.n, ckey)
        raise SolverError(f"{exc} (t = {(state.t - setup.t_zero) * t0:.5f} s; last good state "
                          f"saved{' to ' + str(checkpoint) if checkpoint else ''})") from None
    cost = {"steps": solver.steps, "retries": solver.retries,
            "solver_wall_seconds": wall_elapsed, "total_wall_seconds": time.perf_counter() - t_sim0}
    ds = build_dataset(cfg, setup, solver, rec, times, cost)
    return ds, cost
