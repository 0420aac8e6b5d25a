"""Observers of a continuum run: what happens around the stepping (py-pde's trackers).

``scenarios.runner.run`` advances the solver frame by frame and calls every observer in a
list, in list order, through one small protocol (``Observer``):

- ``start(run)`` once before stepping; an observer may move ``run.frame`` on (the
  checkpoint does, when it resumes);
- ``step(state, dt, report)`` after every accepted solver step [dt in t0];
- ``handle(state, frame)`` when output frame ``frame`` (index into ``run.times``) is
  reached; frame 0 is the initial state and is skipped on resume;
- ``finish(state, error)`` once at the end, also when the run fails (``error`` is then the
  exception, else None).

Observers here: ``Recorder`` (the output frames), ``Checkpoint`` (periodic checkpoint and
resume), ``ProgressBar`` (a rich bar via ``granflow.progress.progress_bar``) and
``ProgressCallback`` (calls ``update(done_s, total_s)``). An observer that saves another's
state (the checkpoint saves the recorder) goes after it in the list.
"""

from __future__ import annotations

import contextlib
import math
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Protocol

import numpy as np

from ..atomic import atomic_write
from ..continuum.grid import State
from ..continuum.solver import NET_GROUPS, NET_NAMES, ContinuumSolver, StepReport
from ..errors import GranflowError, SolverError
from ..progress import progress_bar
from .setups import Setup


@dataclass
class RunContext:
    """What observers see of a run: solver, set-up, output times [t0], the state being
    advanced, ``t0`` [s] (the time unit), ``frame``, the next frame to compute, and
    ``wall_seconds``, the solver wall time so far (across resumes: kept in the checkpoint)."""

    solver: ContinuumSolver
    setup: Setup
    times: np.ndarray
    state: State
    t0: float
    frame: int = 0
    wall_seconds: float = 0.0
    stop: bool = False  # set by an observer (the periodicity check) to end the run here


class Observer(Protocol):
    """The protocol ``run`` calls (see the module docstring for when)."""

    def start(self, run: RunContext) -> None: ...

    def step(self, state: State, dt: float, report: StepReport) -> None: ...

    def handle(self, state: State, frame: int) -> None: ...

    def finish(self, state: State, error: BaseException | None) -> None: ...


class BaseObserver:
    """No-op implementation of every hook of ``Observer``; subclasses override some."""

    def start(self, run: RunContext) -> None:
        pass

    def step(self, state: State, dt: float, report: StepReport) -> None:
        pass

    def handle(self, state: State, frame: int) -> None:
        pass

    def finish(self, state: State, error: BaseException | None) -> None:
        pass


_SERIES = ("force_bottom", "force_top", "contact_bottom", "contact_top", "g_eff", "mass", "z_cm",
           "mass_above", "floor_energy", "nu_max", "limiter_nu_max", "muscl_nu_max",
           "force_left", "force_right", "contact_left", "contact_right")


class Recorder(BaseObserver):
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
        self._acc = np.zeros(6)  # impulse bottom, top, contact b, contact t, time, g_eff
        self._side = np.zeros(4)  # side walls: impulse left, right, contact left, right
        self._floor = 0.0
        # safety-net activations per frame (solver.NET_NAMES order) and their interval maxima
        self.nets = np.zeros((n_frames, len(NET_NAMES)))
        self._nets = np.zeros(len(NET_NAMES))
        self._numax = np.zeros(3)  # nu_max, limiter_nu_max, muscl_nu_max over the interval
        self.mass0 = solver.mass(setup.initial)
        self._load()

    def step(self, state: State, dt: float, r: StepReport) -> None:
        # per step: Python floats (the arrays _acc, _side, _numax are written from them at
        # each frame, ``sync``); the same additions in the same order as on the arrays
        a = self._accl
        a[0] += r.force_bot * dt
        a[1] += r.force_top * dt
        a[2] += r.frac_bot * dt
        a[3] += r.frac_top * dt
        a[4] += dt
        # the step used g_eff(t_new): the solver's report carries it (else evaluate it)
        gz = r.gz
        a[5] += (self.setup.body_force(state.t)[1] if gz != gz else gz) * dt
        if r.force_left or r.force_right or r.frac_left or r.frac_right:  # side walls
            sd = self._sidel
            sd[0] += r.force_left * dt
            sd[1] += r.force_right * dt
            sd[2] += r.frac_left * dt
            sd[3] += r.frac_right * dt
        self._floor += r.floor_energy
        self._nets += r.nets
        m = self._numaxl
        if r.nu_max > m[0]:
            m[0] = r.nu_max
        if r.limiter_nu > m[1]:
            m[1] = r.limiter_nu
        if r.muscl_nu > m[2]:
            m[2] = r.muscl_nu

    def sync(self) -> None:
        """Write the per-step accumulators (Python floats) into the arrays ``_acc``,
        ``_side``, ``_numax`` (what ``record`` and a checkpoint read)."""
        self._acc[:] = self._accl
        self._side[:] = self._sidel
        self._numax[:] = self._numaxl

    def _load(self) -> None:
        """The per-step accumulators from the arrays (after ``restore``)."""
        self._accl = self._acc.tolist()
        self._sidel = self._side.tolist()
        self._numaxl = self._numax.tolist()

    on_step = step  # the solver's on_step signature

    def handle(self, state: State, frame: int) -> None:
        self.record(state)

    def record(self, state: State) -> None:
        """Append one frame of ``state`` (frame index ``self.n``)."""
        self.sync()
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
            ser["g_eff"][j] = a[5] / a[4]
            sd = self._side
            ser["force_left"][j] = sd[0] / a[4] / M
            ser["force_right"][j] = sd[1] / a[4] / M
            ser["contact_left"][j] = sd[2] / a[4]
            ser["contact_right"][j] = sd[3] / a[4]
        else:  # first frame: instantaneous values of the last step
            r = s.report
            ser["force_bottom"][j] = r.S_bot.sum() * g.dx / M
            ser["force_top"][j] = r.S_top.sum() * g.dx / M
            ser["contact_bottom"][j] = r.contact_bot.mean()
            ser["contact_top"][j] = r.contact_top.mean()
            ser["g_eff"][j] = self.setup.body_force(state.t)[1]
            ser["force_left"][j] = r.side[0].sum() * g.dz / M if g.x_walls else 0.0
            ser["force_right"][j] = r.side[1].sum() * g.dz / M if g.x_walls else 0.0
            ser["contact_left"][j] = r.side[2].mean() if g.x_walls else 0.0
            ser["contact_right"][j] = r.side[3].mean() if g.x_walls else 0.0
        ser["floor_energy"][j] = self._floor
        self.nets[j] = self._nets
        ser["nu_max"][j] = self._numax[0] if a[4] > 0 else math.pi / 4.0 * float(state.rho.max())
        ser["limiter_nu_max"][j], ser["muscl_nu_max"][j] = self._numax[1], self._numax[2]
        ser["mass"][j] = M / self.mass0
        ser["z_cm"][j] = s.centre_of_mass(state)
        if self.setup.flux_face is not None:
            ser["mass_above"][j] = state.rho[:, self.setup.flux_face:].sum() * g.cell_area
        a[:] = 0.0
        self._side[:] = 0.0
        self._nets[:] = 0.0
        self._numax[:] = 0.0
        self._load()
        self.n += 1

    # checkpoint support
    def arrays(self) -> dict[str, np.ndarray]:
        """The recorder's state as named arrays (for a checkpoint)."""
        self.sync()
        d = {"rec_nu": self.nu, "rec_w": self.w, "rec_T": self.T, "rec_acc": self._acc,
             "rec_floor": np.array([self._floor]), "rec_n": np.array([self.n]),
             "rec_nets": self.nets, "rec_nets_acc": self._nets, "rec_numax": self._numax,
             "rec_side": self._side}
        d.update({f"ser_{k}": v for k, v in self.series.items()})
        return d

    def restore(self, d) -> None:
        """Inverse of ``arrays``."""
        self.nu[:] = d["rec_nu"]
        self.w[:] = d["rec_w"]
        self.T[:] = d["rec_T"]
        self._acc[:] = d["rec_acc"]
        self._floor = float(d["rec_floor"][0])
        self.nets[:], self._nets[:], self._numax[:] = d["rec_nets"], d["rec_nets_acc"], d["rec_numax"]
        self.n = int(d["rec_n"][0])
        if "rec_side" in d:  # side walls (checkpoints before them have none)
            self._side[:] = d["rec_side"]
        for k in self.series:
            if f"ser_{k}" in d:
                self.series[k][:] = d[f"ser_{k}"]
        self._load()


def save_checkpoint(path: Path, state: State, solver: ContinuumSolver, rec: Recorder,
                    frame: int, config_key: str = "", wall_seconds: float = 0.0) -> None:
    """Write the fields, the solver's controller state, the recorder and ``frame`` (the
    next frame to compute) to ``path`` (.npz, atomically)."""
    def put(tmp: Path) -> None:  # to a file object: savez would append .npz to a name
        with open(tmp, "wb") as fh:
            np.savez(fh, rho=state.rho, u=state.u, w=state.w, T=state.T, t=np.array([state.t]),
                     solver=solver.controller_state(),
                     frame=np.array([frame]), config=np.array(config_key),
                     wall_seconds=np.array([wall_seconds]), **rec.arrays())

    atomic_write(path, put)  # no half-written checkpoint left behind (e.g. disk full)


def load_checkpoint(path: Path, state: State, solver: ContinuumSolver, rec: Recorder,
                    config_key: str = "") -> int:
    """Restore state, solver and recorder from ``path``; returns the next frame to compute.
    A checkpoint of another config, or an unreadable one, is a one-line GranflowError."""
    try:
        d = np.load(path)
        if "config" in d.files and config_key and str(d["config"]) != config_key:
            raise GranflowError(f"checkpoint '{path}' was written by a different configuration; "
                                "delete it or run without --resume")
        state.rho, state.u, state.w, state.T = (d["rho"].copy(), d["u"].copy(), d["w"].copy(),
                                                d["T"].copy())
        state.t = float(d["t"][0])
        # the stability limit of the next step as the uninterrupted run has it (not recomputed)
        solver.restore_controller_state(d["solver"])
        rec.restore(d)
        return int(d["frame"][0])
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        # numpy's own texts talk of pickles and zip members: say what is wrong instead
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else \
            "damaged or not a granflow checkpoint"
        raise GranflowError(f"checkpoint '{path}' is unreadable ({why}); delete it to start afresh") from None


class Checkpoint(BaseObserver):
    """Checkpoint to ``path`` every ``interval`` seconds of wall time (after a frame) and
    when the solver fails; with ``resume`` and an existing file, ``start`` continues from it.

    ``config_key`` identifies the config a checkpoint belongs to (a mismatch refuses to
    resume). The checkpoint holds ``recorder``'s state, so it goes after it in the list.
    The file is left in place at the end (the caller removes it once the output is written).
    """

    def __init__(self, path: Path, recorder: Recorder, interval: float, config_key: str = "",
                 resume: bool = False):
        self.path, self.recorder, self.interval = Path(path), recorder, interval
        self.config_key, self.resume = config_key, resume
        self._run: RunContext | None = None
        self._last = 0.0

    def start(self, run: RunContext) -> None:
        self._run = run
        if self.resume and self.path.exists():
            run.frame = load_checkpoint(self.path, run.state, run.solver, self.recorder,
                                        self.config_key)
            with np.load(self.path) as d:  # solver time of the runs before (older files: 0)
                run.wall_seconds = float(d["wall_seconds"][0]) if "wall_seconds" in d.files else 0.0
        self._last = time.monotonic()

    def handle(self, state: State, frame: int) -> None:
        if frame > 0 and time.monotonic() - self._last > self.interval:
            self._save(state, frame + 1)
            self._last = time.monotonic()

    def finish(self, state: State, error: BaseException | None) -> None:
        if isinstance(error, SolverError):  # the last good state, to look at or resume
            self._save(state, self.recorder.n)

    def _save(self, state: State, frame: int) -> None:
        save_checkpoint(self.path, state, self._run.solver, self.recorder, frame, self.config_key,
                        self._run.wall_seconds)


@dataclass(frozen=True)
class Budgets:
    """Safety-net budgets as fractions of cell-steps (activations / (steps x sub-steps per
    step x cells); a step of extrap2 is 3 Euler sub-steps, each of which counts): past
    ``*_warn`` a warning, past ``*_fail`` a SolverError. ``net``: the nets that move mass,
    energy or momentum (group "net" of ``kernels.NETS``); ``fringe``: the positivity
    limiter and the dropped T MUSCL correction. Vacuum nets and the friction stick are
    counted but not budgeted. ``order_fallback_warn``: a fraction of the cell-*steps*
    (extrap2's cells that kept their first-order result, counted once per step, not per
    sub-step; past it a warning, never an error)."""

    net_warn: float = 1e-5
    net_fail: float = 1e-3
    fringe_warn: float = 1e-2
    fringe_fail: float = 0.2
    order_fallback_warn: float = 0.1


_ORDER_FALLBACK = NET_NAMES.index("order_fallback")


class NetBudget(BaseObserver):
    """Totals of every safety net over the run, checked against ``Budgets``.

    ``handle`` raises SolverError as soon as a net's running total passes its fail budget
    (after the first 100 steps, so one early activation is not a fraction); ``finish``
    collects the nets past their warn budget (``warnings``: one line each), which
    ``run`` prints on stderr and writes to the dataset (attribute ``net_warnings``)."""

    def __init__(self, budgets: Budgets, n_cells: int, substeps: int = 1):
        # substeps: Euler sub-steps per step (ContinuumSolver.substeps_per_step; 3 for extrap2):
        # the kernel's counters of a step are summed over its sub-steps, so the fractions are
        # activations per cell and sub-step
        self.budgets, self.n_cells, self.substeps = budgets, n_cells, max(int(substeps), 1)
        self.totals = np.zeros(len(NET_NAMES))
        self.steps = 0
        self.warnings: list[str] = []

    def _limits(self, group: str) -> tuple[float, float] | None:
        b = self.budgets
        return {"net": (b.net_warn, b.net_fail), "fringe": (b.fringe_warn, b.fringe_fail)}.get(group)

    def start(self, run: RunContext) -> None:
        self._run = run

    def step(self, state: State, dt: float, report: StepReport) -> None:
        self.totals += report.nets
        self.steps += 1

    def fractions(self) -> np.ndarray:
        """Activations per cell-step of every net so far (per cell and Euler sub-step: the
        counters of an extrap2 step sum its 3 sub-steps)."""
        return self.totals / max(self.steps * self.substeps * self.n_cells, 1)

    def handle(self, state: State, frame: int) -> None:
        if self.steps < 100:
            return
        for name, group, f in zip(NET_NAMES, NET_GROUPS, self.fractions()):
            lim = self._limits(group)
            if lim is not None and f > lim[1]:
                t_s = (state.t - self._run.setup.t_zero) * self._run.t0
                raise SolverError(
                    f"safety net '{name}' acted in {f:.3g} of the cell-steps by t = {t_s:.5f} s, "
                    f"past its budget solver.{group}_budget_fail = {lim[1]:g}")

    def finish(self, state: State, error: BaseException | None) -> None:
        for name, group, f, tot in zip(NET_NAMES, NET_GROUPS, self.fractions(), self.totals):
            lim = self._limits(group)
            if lim is not None and f > lim[0]:
                self.warnings.append(f"safety net '{name}' acted {int(tot)} times ({f:.3g} of the "
                                     f"cell-steps), past solver.{group}_budget_warn = {lim[0]:g}")
        # second order in time: a fraction of the cell-steps (one count per cell and step,
        # not per sub-step), extrap2 only
        n_fb = float(self.totals[_ORDER_FALLBACK])
        cell_steps = self.steps * self.n_cells
        if self.substeps > 1 and cell_steps > 0 and n_fb > self.budgets.order_fallback_warn * cell_steps:
            self.warnings.append(
                f"second order in time lost in {int(n_fb)} of {cell_steps} cell-steps "
                f"({n_fb / cell_steps:.3g}; order_fallback: a wall contact switch in the cell's "
                f"column or row, or a correction limited to keep the state one the model has), "
                f"past solver.order_fallback_warn = {self.budgets.order_fallback_warn:g}")


def _last_cycle_and_lagged(nu: np.ndarray, n: int, per: float, lag: int) -> tuple[np.ndarray, np.ndarray]:
    """The last cycle of ``nu`` (frames n - per .. n-1) and the same phases ``lag`` cycles
    back; ``per`` = frames per cycle (may be fractional: the lagged profile is interpolated
    linearly between frames)."""
    m = int(round(per))
    j = np.arange(n - m, n)
    x = j - lag * per
    lo = np.floor(x).astype(int)
    fr = (x - lo)[:, None]
    return nu[j], (1.0 - fr) * nu[lo] + fr * nu[np.minimum(lo + 1, n - 1)]


def cycle_change(nu: np.ndarray, n: int, per: float, lag: int) -> float:
    """max |nu(t) - nu(t - lag T)| over the last cycle (frames n - per .. n-1) and z, relative
    to the range of nu over the run so far; ``per`` = frames per cycle (may be fractional:
    the lagged profile is interpolated linearly between frames)."""
    now, lagged = _last_cycle_and_lagged(nu, n, per, lag)
    rng = max(float(nu[:n].max() - nu[:n].min()), 1e-12)
    return float(np.abs(now - lagged).max() / rng)


def mass_change(nu: np.ndarray, n: int, per: float, lag: int) -> float:
    """max |M(z, t) - M(z, t - lag T)| over the last cycle (frames n - per .. n-1) and z,
    relative to the column's mass; M(z, t) = the mass below z (cumulative sum of nu over the
    cells, uniform cells). The fraction of the layer's mass that has moved past some height
    (the Kolmogorov-Smirnov distance of the two mass distributions): a sharp front that
    shifts by a fraction of a cell changes nu there by a large part of its range, but moves
    little mass. ``per`` as in ``cycle_change``."""
    now, lagged = _last_cycle_and_lagged(nu, n, per, lag)
    m = now.shape[0]
    M_now = np.cumsum(now.reshape(m, -1), axis=1)
    M_then = np.cumsum(lagged.reshape(m, -1), axis=1)
    total = max(float(M_now[:, -1].mean()), 1e-300)
    return float(np.abs(M_now - M_then).max() / total)


#: the measures of the cycle-to-cycle change (``Periodicity.measure``)
CHANGE_MEASURES = {"nu": cycle_change, "mass": mass_change}


class Periodicity(BaseObserver):
    """Ends a vibrated run at the first periodic cycle at or after ``setup.min_cycles``.

    At each cycle end n it compares the last cycle of nu(z) with the one k cycles back,
    k = 1 .. ``setup.max_period`` (``cycle_change``, relative to the range of nu):

    - the tolerance is ``setup.periodic_tolerance``;
    - period k (the smallest such k): the change at lag k within tolerance at ``CONFIRM``
      x k = 2k successive cycle ends (each cycle repeats the one k back: the last 3k cycles
      are three copies of one period), the last copy also within tolerance of the first
      (lag 2k: a slow drift of up to the tolerance per period, which adds up, is not taken
      for periodic; ``span_change``), while the change at every shorter lag j < k stays
      put: within 10 % of its value k and 20 % of its value 2k cycles earlier (same place in the period,
      ``steady``). A decaying alternation, which converges to a shorter period, is so not
      taken for period k.

    Patience: a run not periodic after ``setup.patience_cycles`` goes on (up to
    ``setup.t_max``) only while it converges (``converging``: the change at some lag falls over
    two successive windows and the slower of the two rates brings it within tolerance by
    ``t_max``); otherwise it stops there with the error.

    The measure of the change is ``cycle_change`` (max |delta nu| over the range of nu). A run
    that is not periodic by that measure when patience runs out (not converging) or at
    ``setup.t_max`` is checked once more by ``mass_change`` (the fraction of the mass that
    moved), with the same tolerance and rules: a state whose phases repeat but whose sharp
    fronts (the free surface against vacuum) shift by a fraction of a cell from cycle to cycle
    keeps a nu change of a few per cent for ever (measured: N = 102, Gamma = 3, f = 5 Hz, new
    wall: 2-5 %, at the free surface, while take-off and landing repeat to 2e-4 cycle and the
    mass change is 0.1-0.4 %). Such a run is reported periodic with ``periodic_measure`` =
    "mass" (else "nu") and its nu change at the period's lag (``periodicity_change_nu``).

    Not periodic by ``setup.t_max``: SolverError (one line). ``result`` holds cycles_used,
    period_cycles (1..max_period, or 0 when fewer than 2 cycles were run),
    periodicity_change (lag 1), periodicity_change_2 (lag 2), periodicity_change_period (lag
    k, the largest over the last 2k cycle ends) and period_first_cycle (index of the first
    cycle of the reported period in the dataset's ``cycle`` coordinate)."""

    #: a shorter lag's change must stay within this fraction of itself over one period
    STEADY = 0.1
    #: period k: the lag-k change within tolerance at CONFIRM * k successive cycle ends, so
    #: a chaotic run passing close to an unstable period-k orbit is not taken for period k
    CONFIRM = 2

    def __init__(self, recorder: Recorder):
        self.rec = recorder
        self.result: dict = {}
        self._done = 0
        self._cache: dict[tuple[str, int, int], float] = {}
        self._converging: dict = {}

    def start(self, run: RunContext) -> None:
        self._run = run
        s = run.setup
        self.per = s.period / s.output_dt  # frames per cycle
        self.max_period = max(int(getattr(s, "max_period", 2)), 1)
        self._done = int(math.floor((run.times[run.frame - 1] - s.t_start) / s.period + 1e-6)) \
            if run.frame > 0 else 0

    def _frames_at(self, c: int) -> int:
        """Frames recorded when cycle ``c`` ends (frame 0 is the initial state)."""
        return int(math.ceil(c * self.per - 1e-6)) + 1

    def change(self, c: int, lag: int, measure: str = "nu") -> float:
        """The change of the cycle ending at cycle end ``c`` against the one ``lag`` back, by
        ``measure`` (a key of CHANGE_MEASURES)."""
        key = (measure, c, lag)
        if key not in self._cache:
            f = CHANGE_MEASURES[measure]
            self._cache[key] = f(self.rec.nu, self._frames_at(c), self.per, lag) \
                if c > lag else math.inf
        return self._cache[key]

    def lag_change(self, n: int, k: int, measure: str = "nu") -> float:
        """The largest lag-k change over the ``CONFIRM * k`` cycle ends up to ``n`` (what
        must be within tolerance for period k; inf if the run is too short to tell)."""
        seen = self.CONFIRM * k
        if n - seen + 1 <= k:  # the earliest of those cycle ends needs k cycles before it
            return math.inf
        return max(self.change(n - i, k, measure) for i in range(seen))

    def span_change(self, n: int, k: int, measure: str = "nu") -> float:
        """The largest change of the last k cycles (each cycle of the last copy of a period-k
        state) against the cycles (CONFIRM * k) back: the first of the CONFIRM + 1 copies the
        period-k check claims (inf if the run is too short)."""
        lag = self.CONFIRM * k
        if n - k + 1 <= lag:
            return math.inf
        return max(self.change(n - i, lag, measure) for i in range(k))

    def period(self, n: int, tol: float, measure: str = "nu") -> int:
        """The smallest period k <= max_period the cycles up to cycle end ``n`` show, else 0."""
        for k in range(1, self.max_period + 1):
            if self.lag_change(n, k, measure) <= tol and self.span_change(n, k, measure) <= tol \
                    and all(self.steady(n, j, k, measure) for j in range(1, k)):
                return k
        return 0

    def steady(self, n: int, j: int, k: int, measure: str = "nu") -> bool:
        """True if the lag-j change at cycle end ``n`` is within i x ``STEADY`` of itself i
        periods (of k cycles) back, i = 1 .. ``CONFIRM``: a steady period-k alternation (a
        slow drift of up to ``STEADY`` per period passes). One period back is not enough: a
        decaying alternation with cycle-to-cycle noise matches itself one period back now and
        then (the default new-wall run: lag-1 change 1.57 % and 1.63 % two cycles apart while
        it decays, 2.20 % two cycles before)."""
        c = self.change(n, j, measure)
        return all(abs(c - self.change(n - i * k, j, measure)) <= i * self.STEADY * c
                   for i in range(1, self.CONFIRM + 1))

    def converging(self, n: int, tol: float, last_cycle: int) -> tuple[int, float] | None:
        """(lag j, projected cycle end) if the run is converging at cycle end ``n``, else None.

        For each lag j whose change is above tolerance: L0, L1, L2 = ``lag_change`` over the
        windows of 2j cycle ends ending at n, n - 2j, n - 4j. Converging at lag j: L0 < L1 < L2
        (falling over two successive windows) and the slower of the two rates, rho per cycle,
        reaches the tolerance by ``last_cycle``: n + ln(tol / L0) / ln(rho) <= last_cycle. A
        geometrically decaying transient (e.g. an alternation decaying to period 1) passes; a
        change that wanders (noise, chaos) or decays too slowly to make it does not. The lag
        with the earliest projected end is returned."""
        best = None
        for j in range(1, self.max_period + 1):
            w = self.CONFIRM * j
            L = [self.lag_change(n - i * w, j) for i in range(3)]
            if not all(math.isfinite(x) and x > 0.0 for x in L) or L[0] <= tol:
                continue
            if not L[0] < L[1] < L[2]:
                continue
            rho = max(L[0] / L[1], L[1] / L[2]) ** (1.0 / w)
            end = n + math.log(tol / L[0]) / math.log(rho)
            if end <= last_cycle and (best is None or end < best[1]):
                best = (j, end)
        return best

    def _report_period(self, cycles: int, k: int, measure: str = "nu") -> None:
        """Period k found at cycle end ``cycles`` by ``measure``: into ``result``."""
        self.result.update(period_cycles=k, period_first_cycle=cycles - k,
                           periodicity_change_period=self.lag_change(cycles, k, measure),
                           periodic_measure=measure)

    def _periodic_by_mass(self, cycles: int, tol: float) -> bool:
        """The second look (class docstring): periodic by ``mass_change``? Then the result
        carries the mass measure's changes and the nu change at the period's lag k, the
        largest over the 2k cycle ends checked (``periodicity_change_nu``); else the result
        is left as it was (for the error)."""
        k = self.period(cycles, tol, "mass")
        if not k:
            return False
        self.result.update(periodicity_change=self.change(cycles, 1, "mass"),
                           periodicity_change_2=self.change(cycles, 2, "mass"),
                           periodicity_change_nu=self.lag_change(cycles, k))
        self._report_period(cycles, k, "mass")
        return True

    def _not_periodic(self, cycles: int, tol: float, why: str) -> SolverError:
        lags = range(1, self.max_period + 1)
        best = min(lags, key=lambda j: self.lag_change(cycles, j))
        lb = self.lag_change(cycles, best)
        if lb <= tol:  # within tolerance, refused: a shorter lag still changes from period to period
            short = [j for j in range(1, best) if not self.steady(cycles, j, best)]
            j = short[0] if short else 1
            what = (f"the change of nu from {best} cycle(s) back is {100 * lb:.3g} % of its range "
                    f"(within vibration.periodic_tolerance = {100 * tol:g} %), but the change from "
                    f"{j} cycle(s) back was " + ", ".join(
                        f"{100 * self.change(cycles - i * best, j):.3g} %"
                        for i in range(self.CONFIRM, -1, -1)) +
                    f" at the same place of the last {self.CONFIRM + 1} periods (not steady: "
                    f"a decaying alternation, or noise)")
        else:
            what = (f"the change of nu from {best} cycle(s) back over the last {self.CONFIRM * best} "
                    f"cycle ends is {100 * lb:.3g} % of its range at best (lag 1: "
                    f"{100 * self.lag_change(cycles, 1):.3g} %), above vibration.periodic_tolerance = "
                    f"{100 * tol:g} %")
        return SolverError(
            f"vibrated run not periodic after {cycles} cycles{why}: {what} (periods "
            f"1..vibration.max_period = {self.max_period} checked); raise vibration.max_cycles "
            f"(a measured trajectory CSV must also cover the cycles)")

    def handle(self, state: State, frame: int) -> None:
        run, s = self._run, self._run.setup
        cycles = int(math.floor((run.times[frame] - s.t_start) / s.period + 1e-6))
        if cycles == self._done:
            return
        self._done = cycles
        last = frame == run.times.size - 1
        tol = s.periodic_tolerance
        if cycles < max(s.min_cycles, 2):
            if last:
                self.result = {"cycles_used": cycles, "period_cycles": 0}
            return
        p1 = self.change(cycles, 1)
        self.result = {"cycles_used": cycles, "periodicity_change": p1,
                       "periodicity_change_2": self.change(cycles, 2), **self._converging}
        k = self.period(cycles, tol)
        if k:
            self._report_period(cycles, k)
            run.stop = True
        elif last:
            if self._periodic_by_mass(cycles, tol):
                run.stop = True
                return
            raise self._not_periodic(cycles, tol, "")
        else:
            patience = int(getattr(s, "patience_cycles", 0) or 0)
            if patience and cycles >= patience:
                last_cycle = int(math.floor((run.times[-1] - s.t_start) / s.period + 1e-6))
                conv = self.converging(cycles, tol, last_cycle)
                if conv is None:
                    if self._periodic_by_mass(cycles, tol):
                        run.stop = True
                        return
                    raise self._not_periodic(
                        cycles, tol, f" and not converging (vibration.patience_cycles = {patience}: "
                        f"no lag whose change falls steadily enough to be within tolerance by "
                        f"vibration.max_cycles = {last_cycle})")
                if not self._converging:  # the cycle end, lag and projection of the first grant
                    self._converging = {"converging_from_cycle": cycles, "converging_lag": conv[0],
                                        "converging_projected_cycles": conv[1]}
                self.result.update(self._converging)


class ProgressCallback(BaseObserver):
    """Calls ``update(done, total)`` [simulated seconds] after every computed frame."""

    def __init__(self, update: Callable[[float, float], None]):
        self.update = update
        self._run: RunContext | None = None

    def start(self, run: RunContext) -> None:
        self._run = run

    def handle(self, state: State, frame: int) -> None:
        if frame > 0:
            r = self._run
            t_start = r.setup.t_start
            # a vibrated run may go on past t_end until periodic: the total grows with it
            done = r.times[frame] - t_start
            self.update(done * r.t0, max(r.setup.t_end - t_start, done) * r.t0)


class ProgressBar(ProgressCallback):
    """A rich progress bar of simulated seconds (``granflow.progress.progress_bar``),
    drawn from ``start`` to ``finish``; nothing when not ``enabled``."""

    def __init__(self, description: str, enabled: bool = True):
        super().__init__(lambda done, total: None)
        self.description, self.enabled = description, enabled
        self._stack = contextlib.ExitStack()

    def start(self, run: RunContext) -> None:
        super().start(run)
        self.update = self._stack.enter_context(
            progress_bar(self.description, unit="s simulated", enabled=self.enabled))

    def finish(self, state: State, error: BaseException | None) -> None:
        self._stack.close()
