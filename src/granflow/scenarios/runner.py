"""Run a scenario: step the solver frame by frame, call the observers, build the dataset.

``run(cfg)`` returns an ``xarray.Dataset`` with the variables of SPEC §10; ``atomic.write_netcdf``
writes it atomically. Recording, checkpointing and progress are observers
(``scenarios.observers``) that ``run`` calls in a list. A checkpoint (``OUT.ckpt.npz``) is
written every ``solver.checkpoint_seconds`` of wall time and removed by the caller at the
end; ``resume=True`` continues from it and gives output identical to an uninterrupted run.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from pathlib import Path
from typing import Callable, Sequence

from ..config import RunConfig
from ..continuum.grid import State
from ..continuum.solver import ContinuumSolver, StepReport
from ..errors import SolverError
from ..hashing import config_hash
from .builder import build_solver
from .observers import (
    BaseObserver, Budgets, Checkpoint, NetBudget, Observer, Periodicity, ProgressCallback,
    Recorder, RunContext,
)
from .setups import Setup, make_setup, output_times

Progress = Callable[[float, float], None]  # (simulated seconds done, total)


def _config_key(cfg: RunConfig) -> str:
    """What a checkpoint must match to be resumed: the resolved config, except the
    checkpoint interval (which does not change the numbers)."""
    d = cfg.model_dump(mode="json")
    d["solver"].pop("checkpoint_seconds", None)
    return config_hash(d)


def prepare(cfg: RunConfig) -> tuple[ContinuumSolver, Setup]:
    """Build (and so validate) the solver and the scenario set-up of ``cfg``."""
    solver = build_solver(cfg)
    return solver, make_setup(cfg, solver.grid)


def run(cfg: RunConfig, progress: Progress | None = None, checkpoint: Path | None = None,
        resume: bool = False, prepared: tuple[ContinuumSolver, Setup] | None = None,
        observers: Sequence[Observer] = ()):
    """Run the continuum scenario of ``cfg``; returns (dataset, cost dict).

    The observers called, in this order: the ``Recorder`` (the dataset's frames), a
    ``ProgressCallback`` of ``progress`` if given, the extra ``observers``, and a
    ``Checkpoint`` to ``checkpoint`` if given (resuming from it with ``resume``).
    """
    from .dataset import build_dataset

    solver, setup = prepared or prepare(cfg)
    times = output_times(setup)
    state = setup.initial.copy()
    state.t = setup.t_start
    rec = Recorder(solver, setup, times.size)
    s = cfg.solver
    budget = NetBudget(Budgets(s.net_budget_warn, s.net_budget_fail, s.fringe_budget_warn,
                               s.fringe_budget_fail, s.order_fallback_warn),
                       solver.grid.nx * solver.grid.nz,
                       solver.substeps_per_step)
    obs: list[Observer] = [rec, budget]
    periodic = Periodicity(rec) if setup.period is not None and setup.t_max is not None else None
    if periodic is not None:
        obs.append(periodic)
    if progress is not None:
        obs.append(ProgressCallback(progress))
    obs.extend(observers)
    if checkpoint is not None:
        obs.append(Checkpoint(checkpoint, rec, cfg.solver.checkpoint_seconds, _config_key(cfg),
                              resume))
    ctx = RunContext(solver, setup, times, state, cfg.cell.t0)

    # per step only the observers with a step hook of their own (in list order)
    steppers = [o.step for o in obs if getattr(o.step, "__func__", None) is not BaseObserver.step]

    def on_step(st: State, dt: float, report: StepReport) -> None:
        for f in steppers:
            f(st, dt, report)

    started: list[Observer] = []
    try:
        for o in obs:
            o.start(ctx)
            started.append(o)
        if ctx.frame == 0:  # a fresh run: frame 0 is the initial state
            for o in obs:
                o.handle(state, 0)
            ctx.frame = 1
        t_sim0 = time.perf_counter()
        for j in range(ctx.frame, times.size):
            ts = time.perf_counter()
            solver.advance(state, times[j], setup.body_force, on_step)
            ctx.wall_seconds += time.perf_counter() - ts  # kept across resumes
            ctx.frame = j + 1
            for o in obs:
                o.handle(state, j)
            if ctx.stop:
                break
    except BaseException as exc:
        for o in started:
            o.finish(state, exc)
        if isinstance(exc, SolverError):
            kept = f"; last good state saved to {checkpoint}" if checkpoint else ""
            raise SolverError(f"{exc} (t = {(state.t - setup.t_zero) * ctx.t0:.5f} s{kept})") from None
        raise
    for o in obs:
        o.finish(state, None)
    cost = {"steps": solver.steps, "retries": solver.retries,
            "solver_wall_seconds": ctx.wall_seconds, "total_wall_seconds": time.perf_counter() - t_sim0}
    ds = build_dataset(cfg, setup, solver, rec, times, cost)
    if budget.warnings:
        for w in budget.warnings:
            print(f"granflow: warning: {w}", file=sys.stderr)
        ds.attrs["net_warnings"] = "; ".join(budget.warnings)
    if periodic is not None:
        res = periodic.result
        ds.attrs.update({k: v for k, v in res.items() if isinstance(v, str) or np.isfinite(v)})
        if res.get("period_cycles", 0) >= 1 and "period_first_cycle" in res:
            # each cycle of the period, in order (cycles period_first_cycle .. + k - 1): the last
            # copy, or the one before it when a flight of the last copy has not landed by the
            # end of the run (a flight longer than the rest of the run); the check confirmed the
            # last 3k cycles as copies of one period, so the copy before is the same period
            k = res["period_cycles"]
            to, la = ds.takeoff_phase.values, ds.landing_phase.values
            first = period_copy(to, la, k, res["period_first_cycle"])
            ds.attrs["period_first_cycle"] = first
            ds.attrs["period_takeoff_phase"] = to[first:first + k].copy()
            ds.attrs["period_landing_phase"] = la[first:first + k].copy()
    return ds, cost


def period_copy(takeoff: np.ndarray, landing: np.ndarray, k: int, first: int) -> int:
    """First cycle of the copy of a period-k state to report: ``first`` (the last copy), or
    ``first - k`` when a take-off in the last copy has no landing (the flight outlasts the
    run) and the copy before has all its flights complete."""
    def unlanded(f: int) -> bool:
        sl = slice(f, f + k)
        return bool(np.any(np.isfinite(takeoff[sl]) & ~np.isfinite(landing[sl])))

    if unlanded(first) and first - k >= 0 and not unlanded(first - k):
        return first - k
    return first
