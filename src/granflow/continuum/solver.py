"""Time integration: adaptive IMEX steps with retry, wall diagnostics, body force g_eff(t).

``ContinuumSolver`` owns the numerical parameters and advances a ``State``; what happens
around it (scenario forcing, recording, output) belongs to ``granflow.scenarios``.
Internal units: sigma = m = g = 1; times in t0 = sqrt(sigma/g).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numba
import numpy as np
from numba import njit

from ..errors import SolverError
from . import closures as C
from .grid import StaggeredGrid, State
from .kernels import (
    INFO_AMAX, INFO_CAP, INFO_CELL, INFO_COLUMN, INFO_DT_STABLE, INFO_FLOOR_COUNT,
    INFO_FLOOR_ENERGY, INFO_FORCE_BOT, INFO_FORCE_TOP, INFO_FRAC_BOT, INFO_FRAC_TOP,
    INFO_CAP_PASSES, INFO_LIMITER, INFO_LIMITER_NU, INFO_MUSCL_NU, INFO_NU_MAX, INFO_SIZE, NETS, OK, DENSE, CAP_NOT_CONVERGED,
    INFO_FORCE_LEFT, INFO_FORCE_RIGHT, INFO_FRAC_LEFT, INFO_FRAC_RIGHT, extrap_step,
    extrap_step_parallel, imex_step,
    INFO_EMPTY, INFO_INERTIA_FLOOR, INFO_REST, INFO_FRICTION_CAP, INFO_LIMITER_DENSE,
    INFO_NEG_DENSITY, INFO_T_RHS_CLIP, INFO_MUSCL_DROP, INFO_MUSCL_DROP_U, INFO_MUSCL_DROP_W,
    INFO_X_UPWIND_IMPLICIT, INFO_VACUUM_SPEED, INFO_STRESS_BOUND, INFO_VACUUM_T, INFO_ORDER_FALLBACK, LIMITERS,
    imex_step_parallel, stable_dt,
)
from .walls import JenkinsWall, NormalCondition

BodyForce = Callable[[float], tuple[float, float]]

_CAUSES = {1: "negative density", 2: "negative temperature", 3: "non-finite value"}


def _first_bad_cell(state: State) -> tuple[int, int, str] | None:
    """(column, cell, cause) of the first non-finite or non-positive value of the state."""
    checks = (("non-finite value", ~np.isfinite(state.rho) | ~np.isfinite(state.T)
               | ~np.isfinite(state.w[:, :-1]) | ~np.isfinite(state.u[:state.rho.shape[0]])),
              ("negative density", state.rho < 0), ("negative temperature", state.T <= 0))
    for cause, mask in checks:
        if mask.any():
            i, k = np.argwhere(mask)[0]
            return int(i), int(k), cause
    return None


# glibc's malloc serves blocks above its mmap threshold (128 kB at start, raised
# dynamically up to 32 MB only as such blocks are freed) with fresh mappings, and returns
# a freed top of the heap to the system. A kernel step allocates its scratch arrays (about
# 10 MB at 128 x 161, numba's allocator is malloc) and frees them at its end, so the next
# step page-faults all of it in again: 4.7 ms against 0.2 ms for the same arrays kept in the
# heap (/tmp probe, 8 MB), about a quarter of a wide Euler step (docs/decisions.md, "Wide-cell
# cost and the new wall's robustness"). The two thresholds below keep blocks up to 64 MB in
# the heap and freed memory there for the next step.
_MMAP_THRESHOLD = 64 << 20  # bytes
_TRIM_THRESHOLD = 256 << 20  # bytes
_heap_kept: bool | None = None


def keep_scratch_in_heap() -> bool:
    """Ask glibc (once per process) to keep the kernels' scratch memory in the heap between
    steps (``mallopt`` M_MMAP_THRESHOLD and M_TRIM_THRESHOLD). True if it took; False where
    the C library has no ``mallopt`` (not glibc): steps are then slower, not different."""
    global _heap_kept
    if _heap_kept is None:
        _heap_kept = False
        try:
            import ctypes
            libc = ctypes.CDLL(None)
            m_trim, m_mmap = -1, -3  # glibc's malloc.h
            _heap_kept = bool(libc.mallopt(m_mmap, _MMAP_THRESHOLD)) and bool(libc.mallopt(m_trim, _TRIM_THRESHOLD))
        except (OSError, AttributeError):
            pass
    return _heap_kept


@dataclass
class Numerics:
    """Numerical parameters in internal units."""

    cfl: float = 0.4
    accel_c: float = 0.25
    dt_min: float = 1e-7
    dt_max: float = 0.011
    growth: float = 1.25
    rho_floor: float = 1e-10
    T_floor: float = 1e-8
    nu_max: float = 0.8195
    threads: int = 1  # numba threads of the kernels (0: all cores); results do not depend on it
    time_scheme: str = "euler"  # "euler" (IMEX Euler, order 1) | "extrap2" (order 2); config default extrap2
    density_limiter: str = "superbee"  # face density of the mass flux: kernels.LIMITERS
    wall_face_density: str = "upwind"  # at a wall-adjacent face: "upwind" (donor) | "mean"
    x_uniform_fast_path: bool = True  # step x-uniform states on one column (same result)
    x_implicit: bool = True  # x-pressure, x-viscous, x-conduction implicit per row (docs/continuum.md)


TIME_SCHEMES = ("euler", "extrap2")


@dataclass
class Model:
    """Physical parameters of the kinetic theory (internal units)."""

    e0: float = 0.7
    T0: float = 1.0
    e_exponent: float = 0.1
    nu0: float = 5.89e-3
    nu_vacuum: float = 1e-3
    nu_f: float = 0.69
    nu_c: float = 0.82
    nu_jam: float = 0.78
    K_jam: float = 100.0
    stress_bound: bool = False  # mu <= (p + p_jam) / |S| (realizability; kernels.STRESS_BOUND)
    wall: JenkinsWall = field(default_factory=JenkinsWall)


def pack_params(grid: StaggeredGrid, model: Model, num: Numerics, side_mode: int = -1) -> np.ndarray:
    """The flat float64 parameter vector the kernels read (layout in closures.P_*);
    ``side_mode``: the side walls' normal mode (grid.x_walls), -1 for periodic x."""
    par = np.zeros(C.N_PARAMS)
    par[C.P_DX] = grid.dx
    par[C.P_DZ] = grid.dz
    par[C.P_E0] = model.e0
    par[C.P_T0] = model.T0
    par[C.P_EX] = model.e_exponent
    par[C.P_NU0] = model.nu0
    par[C.P_NUF] = model.nu_f
    par[C.P_NUC] = model.nu_c
    par[C.P_GF] = C.g_at_freezing(model.nu_f)
    par[C.P_EW] = model.wall.e_w
    par[C.P_MUW] = model.wall.mu_w
    par[C.P_CW] = model.wall.C
    par[C.P_NUJ] = model.nu_jam
    par[C.P_KJ] = model.K_jam
    par[C.P_NUMAX] = num.nu_max
    par[C.P_TFLOOR] = num.T_floor
    par[C.P_RHOFLOOR] = num.rho_floor
    par[C.P_NUV] = model.nu_vacuum
    par[C.P_CFL] = num.cfl
    par[C.P_XWALL] = float(side_mode) if grid.x_walls else -1.0
    par[C.P_RLIM] = float(LIMITERS[num.density_limiter])
    par[C.P_WALLUP] = 1.0 if num.wall_face_density == "upwind" else 0.0
    par[C.P_XIMP] = 1.0 if num.x_implicit else 0.0
    par[C.P_SBOUND] = 1.0 if model.stress_bound else 0.0
    return par


@dataclass
class StepReport:
    """Wall diagnostics of the last accepted step (per column) and counters."""

    S_bot: np.ndarray
    S_top: np.ndarray
    contact_bot: np.ndarray
    contact_top: np.ndarray
    amax: float = 0.0
    limiter: float = 0.0  # positivity-limiter activations (cells)
    cap: float = 0.0  # dense-cap activations (cells)
    floor_count: float = 0.0
    floor_energy: float = 0.0
    force_bot: float = 0.0  # sum over columns of S dx [m g]
    force_top: float = 0.0
    frac_bot: float = 1.0  # fraction of columns in contact
    frac_top: float = 1.0
    force_left: float = 0.0  # side walls (x_boundary "walls"): sum over rows of S dz [m g]
    force_right: float = 0.0
    frac_left: float = 0.0  # fraction of rows in contact (0 when x is periodic)
    frac_right: float = 0.0
    side: np.ndarray = field(default_factory=lambda: np.zeros((4, 1)))  # per row, kernels.SIDE_*
    nu_max: float = 0.0  # max nu of the new state (cells) [1]
    limiter_nu: float = 0.0  # densest cell the positivity limiter acted in [1] (0: none)
    muscl_nu: float = 0.0  # densest cell whose T MUSCL correction was dropped [1] (0: none)
    nets: np.ndarray = field(default_factory=lambda: np.zeros(len(NETS)))  # activations, NETS order
    gz: float = math.nan  # body force along z at the step's end [g] (what the step used)


def resolve_threads(threads: int) -> int:
    """The numba thread count of ``solver.threads``: 0 = all cores numba may use, else
    ``threads`` (at most numba's maximum). Any count gives bit-identical results."""
    if threads < 0:
        raise SolverError(f"solver.threads = {threads}: must be >= 0 (0: all cores)")
    top = numba.config.NUMBA_NUM_THREADS
    return top if threads == 0 else min(int(threads), top)


_NO_FLUXES = np.zeros((0, 0))  # imex_step's flux accumulators, unused by euler (acc = 0)
# info slots that count cells or faces (scaled by nx when a step is taken on one column);
# the others are extrema, flags, totals over the width or per-step values
_COUNT_SLOTS = np.array([INFO_LIMITER, INFO_FLOOR_COUNT, INFO_CAP, INFO_EMPTY,
                         INFO_INERTIA_FLOOR, INFO_REST, INFO_FRICTION_CAP, INFO_LIMITER_DENSE,
                         INFO_NEG_DENSITY, INFO_T_RHS_CLIP, INFO_MUSCL_DROP, INFO_MUSCL_DROP_U,
                         INFO_MUSCL_DROP_W, INFO_X_UPWIND_IMPLICIT,
                         INFO_VACUUM_SPEED, INFO_STRESS_BOUND, INFO_VACUUM_T, INFO_ORDER_FALLBACK])

@njit(cache=True)
def _x_uniform_fields(rho, u, w, T):
    """u == 0 everywhere and every column of rho, w, T equal to the first (``!=``: NaN
    differs from itself, -0.0 equals 0.0); the check of ``ContinuumSolver.x_uniform``
    without numpy temporaries (early exit at the first difference)."""
    for i in range(u.shape[0]):
        for k in range(u.shape[1]):
            if u[i, k] != 0.0:
                return False
    for a in (rho, w, T):
        for i in range(1, a.shape[0]):
            for k in range(a.shape[1]):
                if a[i, k] != a[0, k]:
                    return False
    return True


@njit(cache=True)
def _broadcast_column(c_rho, c_u, c_w, c_T, rho, u, w, T, c_sb, c_st, c_cb, c_ct,
                      sb, st, cb, ct, c_info, info, count_slots, nx, ok):
    """The one-column step's outputs to the nx columns (``ContinuumSolver.try_step``):
    info always (counts of cells and faces times nx when ``ok``); fields and wall
    outputs only when ``ok``."""
    for q in range(info.shape[0]):
        info[q] = c_info[q]
    if not ok:
        return
    for i in range(rho.shape[0]):
        for k in range(rho.shape[1]):
            rho[i, k] = c_rho[0, k]
            T[i, k] = c_T[0, k]
        for k in range(w.shape[1]):
            w[i, k] = c_w[0, k]
        sb[i] = c_sb[0]
        st[i] = c_st[0]
        cb[i] = c_cb[0]
        ct[i] = c_ct[0]
    for i in range(u.shape[0]):
        for k in range(u.shape[1]):
            u[i, k] = c_u[0, k]
    for q in count_slots:
        info[q] *= nx


NET_NAMES = tuple(n for n, _, _ in NETS)
NET_GROUPS = tuple(g for _, _, g in NETS)  # "vacuum", "fringe", "net", "model" (kernels.NETS)
_NET_SLOTS = np.array([s for _, s, _ in NETS])


class ContinuumSolver:
    """Adaptive first-order IMEX integrator of the 2D kinetic-theory equations.

    ``bottom`` and ``top`` are normal-velocity conditions (``NoPenetrationWall`` or
    ``CavitationWall``); ``side`` is that of both side walls when ``grid.x_walls`` (default:
    the bottom's). The kernels run on ``numerics.threads`` numba threads (0: all cores). ``advance(state, t_end, body_force, on_step)`` steps until
    ``t_end`` exactly; ``on_step(state, dt, report)`` is called after every accepted step.
    """

    def __init__(self, grid: StaggeredGrid, model: Model, numerics: Numerics,
                 bottom: NormalCondition, top: NormalCondition, side: NormalCondition | None = None):
        keep_scratch_in_heap()
        if numerics.time_scheme not in TIME_SCHEMES:
            raise SolverError(f"solver.time_scheme = {numerics.time_scheme!r} must be one of "
                              f"{', '.join(TIME_SCHEMES)}")
        if numerics.density_limiter not in LIMITERS:
            raise SolverError(f"solver.density_limiter = {numerics.density_limiter!r} must be one of "
                              f"{', '.join(LIMITERS)}")
        if numerics.wall_face_density not in ("upwind", "mean"):
            raise SolverError(f"solver.wall_face_density = {numerics.wall_face_density!r} must be "
                              "upwind or mean")
        if not numerics.nu_max < model.nu_c:
            raise SolverError(f"solver.nu_max = {numerics.nu_max} must be below nu_c = {model.nu_c}")
        if grid.x_walls and grid.nx < 2:
            raise SolverError(f"grid.nx = {grid.nx} with side walls: at least 2 columns needed")
        self.grid, self.model, self.num = grid, model, numerics
        self.bottom, self.top = bottom, top
        self.side = (side if side is not None else bottom) if grid.x_walls else None
        self.par = pack_params(grid, model, numerics, self.side.mode if self.side is not None else -1)
        self.threads = resolve_threads(numerics.threads)
        nx, nz = grid.nx, grid.nz
        self._buf = State(np.empty((nx, nz)), np.zeros((grid.nxu, nz)), np.empty((nx, nz + 1)),
                          np.empty((nx, nz)))
        self.report = StepReport(np.zeros(nx), np.zeros(nx), np.ones(nx), np.ones(nx),
                                 side=np.zeros((4, nz)))
        self._info = np.zeros(INFO_SIZE)
        # the one-column grid of width W for x-uniform steps (x_uniform)
        self._col_par = self.par.copy()
        self._col_par[C.P_DX] = grid.dx * nx
        self._col_buf = State(np.empty((1, nz)), np.zeros((1, nz)), np.empty((1, nz + 1)),
                              np.empty((1, nz)))
        self._col_report = StepReport(np.zeros(1), np.zeros(1), np.ones(1), np.ones(1),
                                      side=np.zeros((4, nz)))
        self._col_info = np.zeros(INFO_SIZE)
        self.uniform_steps = 0  # steps taken on one column (x_uniform)
        self._z_cells = grid.z_cells  # cell-centre heights (centre_of_mass, every frame)
        self._dt_stable: float | None = None
        self.dt_last = numerics.dt_max * 0.01
        self.amax = 0.0
        self.steps = 0
        self.retries = 0

    @property
    def substeps_per_step(self) -> int:
        """Euler sub-steps (``imex_step`` calls) per accepted step: 1 (euler), 3 (extrap2).
        The safety-net counters of a step are summed over its sub-steps."""
        return 3 if self.num.time_scheme == "extrap2" else 1

    # ------------------------------------------------------------------ stepping
    def next_dt(self, state: State) -> float:
        """The step the stability limits allow now (before clipping to an output time)."""
        num = self.num
        if self._dt_stable is None:
            self._dt_stable = stable_dt(state.rho, state.u, state.w, state.T, self.par)
            if self._dt_stable < 0.0:
                self._raise_dense(state, np.unravel_index(int(np.argmax(state.rho)), state.rho.shape),
                                  float(state.rho.max()) * math.pi / 4.0)
        dt = self._dt_stable
        if self.amax > 0.0:
            dt = min(dt, num.accel_c * math.sqrt(self.grid.dz / self.amax))
        dt = min(dt, num.dt_max, self.dt_last * num.growth)
        return max(dt, num.dt_min)

    def x_uniform(self, state: State, gx: float, g_half: tuple[float, float] | None) -> bool:
        """True when this step may be taken on one column: x periodic, no x body force, no
        wall friction, u = 0, and every column of (rho, w, T) equal to the first, bit for bit. Such a state stays
        x-uniform (each column does the same arithmetic), so the step of the 1-column grid of
        width W, broadcast to the nx columns, is the step of the nx columns (to round-off:
        the x terms it skips are exact zeros). ``solver.x_uniform_fast_path`` switches it."""
        if not self.num.x_uniform_fast_path or self.grid.x_walls or self.grid.nx < 2:
            return False
        if gx != 0.0 or (g_half is not None and g_half[0] != 0.0) or self.model.wall.mu_w != 0.0:
            return False
        # one column has no x-motion (u = 0); every column equal to the first
        return bool(_x_uniform_fields(state.rho, state.u, state.w, state.T))

    def try_step(self, state: State, dt: float, gx: float, gz: float,
                 g_half: tuple[float, float] | None = None) -> int:
        """One step into the internal buffer; returns the kernel's status code.

        (gx, gz): body force at the end of the step; g_half: at its middle (the second-order
        scheme's first half step; default: the same as at the end). An x-uniform state
        (``x_uniform``) is stepped on one column and broadcast."""
        b, r = self._buf, self.report
        if self.x_uniform(state, gx, g_half):
            self.uniform_steps += 1
            c, cr = self._col_buf, self._col_report
            status = self._kernel_step(state.rho[:1], state.u[:1], state.w[:1], state.T[:1], dt,
                                       gx, gz, g_half, self._col_par, c, cr, self._col_info)
            # fields and wall outputs copied to the nx columns; cell / face counts times nx
            # (each column has them)
            _broadcast_column(c.rho, c.u, c.w, c.T, b.rho, b.u, b.w, b.T, cr.S_bot, cr.S_top,
                              cr.contact_bot, cr.contact_top, r.S_bot, r.S_top, r.contact_bot,
                              r.contact_top, self._col_info, self._info, _COUNT_SLOTS,
                              float(self.grid.nx), status == OK)
            return status
        return self._kernel_step(state.rho, state.u, state.w, state.T, dt, gx, gz, g_half,
                                 self.par, b, r, self._info)

    def _kernel_step(self, rho, u, w, T, dt, gx, gz, g_half, par, b: State, r: StepReport,
                     info) -> int:
        # nx-column steps take the parallel build on any thread count, 1 included: the serial
        # build is compiled apart and fastmath contracts/vectorises it differently (round-off
        # differences), while the parallel build's bits do not depend on the thread count
        # (no reduction crosses columns). The one-column step of an x-uniform state has
        # nothing to split: always the serial build.
        parallel = rho.shape[0] > 1
        if parallel and numba.get_num_threads() != self.threads:
            numba.set_num_threads(self.threads)
        if self.num.time_scheme == "extrap2":
            gxh, gzh = (gx, gz) if g_half is None else g_half
            ex = extrap_step_parallel if parallel else extrap_step
            return ex(rho, u, w, T, dt, gx, gz, gxh, gzh,
                      par, self.bottom.mode, self.top.mode, b.rho, b.u, b.w, b.T,
                      r.S_bot, r.S_top, r.contact_bot, r.contact_top, info, r.side)
        step = imex_step_parallel if parallel else imex_step
        return step(rho, u, w, T, dt, gx, gz, par, self.bottom.mode, self.top.mode,
                    b.rho, b.u, b.w, b.T, r.S_bot, r.S_top, r.contact_bot, r.contact_top, info,
                    r.side, _NO_FLUXES, _NO_FLUXES, 0.0)

    def step(self, state: State, body_force: BodyForce, dt_cap: float = math.inf) -> float:
        """Advance ``state`` in place by one accepted step (retrying smaller); returns dt."""
        dt = min(self.next_dt(state), dt_cap)
        while True:
            gx, gz = body_force(state.t + dt)
            g_half = body_force(state.t + 0.5 * dt) if self.num.time_scheme == "extrap2" else None
            status = self.try_step(state, dt, gx, gz, g_half)
            if status == OK:
                break
            if status == DENSE:  # the input state itself: a smaller step cannot help
                self._raise_dense(state, (int(self._info[INFO_COLUMN]), int(self._info[INFO_CELL])),
                                  float(self._info[INFO_NU_MAX]))
            if status == CAP_NOT_CONVERGED:
                raise SolverError(f"step failed at t = {state.t:.6g} t0: the dense cap did not "
                                  f"converge in {int(self._info[INFO_CAP_PASSES])} passes")
            self.retries += 1
            if dt <= self.num.dt_min * 1.0000001:
                info = self._info
                i, k, cause = int(info[INFO_COLUMN]), int(info[INFO_CELL]), _CAUSES.get(status, "unknown")
                bad = _first_bad_cell(state)  # a bad input cell is the real origin
                if bad is not None:
                    i, k, cause = bad
                raise SolverError(
                    f"step failed at t = {state.t:.6g} t0, column {i}, cell {k}: "
                    f"{cause} even at dt = {dt:.3g} t0 (solver.dt_min)"
                )
            dt = max(0.5 * dt, self.num.dt_min)
        b = self._buf
        state.rho, b.rho = b.rho, state.rho
        state.u, b.u = b.u, state.u
        state.w, b.w = b.w, state.w
        state.T, b.T = b.T, state.T
        state.t += dt
        v = self._info.tolist()  # Python floats: cheaper to read and to add up per step
        self.amax = v[INFO_AMAX]
        self._dt_stable = v[INFO_DT_STABLE]
        r = self.report
        r.amax, r.limiter, r.cap = v[INFO_AMAX], v[INFO_LIMITER], v[INFO_CAP]
        r.floor_count, r.floor_energy = v[INFO_FLOOR_COUNT], v[INFO_FLOOR_ENERGY]
        r.force_bot, r.force_top = v[INFO_FORCE_BOT], v[INFO_FORCE_TOP]
        r.frac_bot, r.frac_top = v[INFO_FRAC_BOT], v[INFO_FRAC_TOP]
        r.force_left, r.force_right = v[INFO_FORCE_LEFT], v[INFO_FORCE_RIGHT]
        r.frac_left, r.frac_right = v[INFO_FRAC_LEFT], v[INFO_FRAC_RIGHT]
        r.nu_max = v[INFO_NU_MAX]
        r.limiter_nu = v[INFO_LIMITER_NU]
        r.muscl_nu = v[INFO_MUSCL_NU]
        r.gz = gz
        np.take(self._info, _NET_SLOTS, out=r.nets)
        if dt < dt_cap * 0.999999 or dt_cap == math.inf:
            self.dt_last = dt
        self.steps += 1
        return dt

    def _raise_dense(self, state: State, cell: tuple[int, int], nu: float) -> None:
        raise SolverError(
            f"nu = {nu:.6g} >= nu_c = {self.model.nu_c} at t = {state.t:.6g} t0, column "
            f"{cell[0]}, cell {cell[1]}: the model has no state there (solver.nu_max = "
            f"{self.num.nu_max} caps the mass fluxes below it)")

    def advance(self, state: State, t_end: float, body_force: BodyForce,
                on_step: Callable[[State, float, StepReport], None] | None = None) -> None:
        """Step until ``state.t == t_end`` (the last step is shortened to land on it)."""
        while state.t < t_end - 1e-12:
            dt = self.step(state, body_force, dt_cap=t_end - state.t)
            if on_step is not None:
                on_step(state, dt, self.report)
        if abs(state.t - t_end) < 1e-9:
            state.t = t_end

    # ------------------------------------------------------------------ resumable state
    def controller_state(self) -> np.ndarray:
        """The step-size controller's state, float64 [dt_last [t0], amax [g], steps,
        retries, dt_stable [t0] (NaN before the first step)]: with the fields, what a
        resumed run needs to take exactly the steps of an uninterrupted one."""
        return np.array([self.dt_last, self.amax, self.steps, self.retries,
                         np.nan if self._dt_stable is None else self._dt_stable])

    def restore_controller_state(self, sv: np.ndarray) -> None:
        """Set the controller from ``controller_state()`` output (the stability limit of
        the next step is taken as saved, not recomputed; without it, recomputed)."""
        self.dt_last, self.amax = float(sv[0]), float(sv[1])
        self.steps, self.retries = int(sv[2]), int(sv[3])
        self._dt_stable = float(sv[4]) if sv.size > 4 and np.isfinite(sv[4]) else None

    # ------------------------------------------------------------------ diagnostics
    def mass(self, state: State) -> float:
        """Total mass per unit depth [m] (sum over the whole domain)."""
        return float(state.rho.sum() * self.grid.cell_area)

    def centre_of_mass(self, state: State) -> float:
        """Height of the centre of mass [sigma]."""
        zc = self._z_cells
        return float((state.rho * zc[None, :]).sum() / state.rho.sum())
