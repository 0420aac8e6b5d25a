"""Cost and size of a continuum run, estimated from the config before anything runs.

``estimate_run(cfg)`` is arithmetic on the config (no solver is built): output frames,
solver steps, memory, output and checkpoint size. ``check_budget`` refuses a run whose
estimate exceeds a ``Budget`` with one line naming the config key to change and the flag
that raises the budget. Decisions and the measurements behind the constants are in
docs/inputs.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..config import RunConfig
from ..errors import GranflowError

#: time step the solver takes in fine grids, per cell height dz [t0 per D], at cfl = 0.4.
#: Measured (docs/inputs.md): 0.107 (vibrated) and 0.125 (free fall) at nz = 641 (euler, van
#: Leer); 0.075 (vibrated, default N = 85) at nz = 321 with the superbee density limiter and
#: extrap2 (1 181 steps per cycle); the estimate uses a smaller value, so it overestimates the
#: steps rather than under.
DT_PER_DZ = 0.07
#: Euler sub-steps (imex_step calls) per step of each solver.time_scheme: the work of a step
SUBSTEPS = {"euler": 1, "extrap2": 3}
#: solver wall time per cell and step [s] on the 2-core machine of docs/inputs.md (0.15-0.22 µs measured)
SECONDS_PER_CELL_STEP = 0.25e-6
#: float64 arrays of nx x nz the solver keeps (state, closures, work arrays of the kernel)
SOLVER_ARRAYS = 40
#: output series of one frame besides the profiles (wall series, counters, observables)
SERIES_PER_FRAME = 24
#: peak memory = this many copies of the profiles (recorder, dataset, NetCDF bytes in memory)
PROFILE_COPIES = 3
MB = 1e6


@dataclass(frozen=True)
class Budget:
    """Limits a run must fit: memory and disk [MB], solver work [cell-steps]."""

    max_memory_mb: float = 2000.0
    max_disk_mb: float = 2000.0
    max_cell_steps: float = 5e9
    allow_large: bool = False  # lift every limit


@dataclass(frozen=True)
class Estimate:
    """The estimated size of one continuum run (bytes, counts; seconds of solver time)."""

    scenario: str
    duration_s: float
    frames: int
    nx: int
    nz: int
    steps: int
    drive_samples: int
    memory_bytes: float
    output_bytes: float
    checkpoint_bytes: float
    substeps: int = 1  # Euler sub-steps per step (SUBSTEPS of the time scheme)

    @property
    def cells(self) -> int:
        return self.nx * self.nz

    @property
    def cell_steps(self) -> float:
        """Work: cells x Euler sub-steps (a step of extrap2 is 3 sub-steps)."""
        return float(self.steps) * self.substeps * self.cells

    @property
    def disk_bytes(self) -> float:
        """Output and checkpoint: both exist at the end, until the checkpoint is removed."""
        return self.output_bytes + self.checkpoint_bytes

    @property
    def solver_seconds(self) -> float:
        return self.cell_steps * SECONDS_PER_CELL_STEP

    def lines(self) -> list[str]:
        """The estimate as text (``granflow run --dry-run``)."""
        return [
            f"estimate: {self.duration_s:.4g} s simulated, {self.frames} output frames, "
            f"grid {self.nx} x {self.nz}",
            f"estimate: ~{self.steps:.3g} solver steps"
            + (f" of {self.substeps} Euler sub-steps" if self.substeps > 1 else "")
            + f" ({self.cell_steps:.3g} cell-steps, "
            f"~{_duration(self.solver_seconds)} of solver time on the reference machine)",
            f"estimate: memory ~{self.memory_bytes / MB:.3g} MB (beyond the interpreter), "
            f"disk ~{self.disk_bytes / MB:.3g} MB (output {self.output_bytes / MB:.3g} MB "
            f"+ checkpoint {self.checkpoint_bytes / MB:.3g} MB)",
        ]


def _duration(s: float) -> str:
    if s < 120:
        return f"{s:.2g} s"
    if s < 7200:
        return f"{s / 60:.2g} min"
    return f"{s / 3600:.3g} h"


def _rate_key(cfg: RunConfig) -> str:
    return "vibration.output_rate" if cfg.scenario == "vibrated" else "freefall.output_rate"


def _time_key(cfg: RunConfig) -> str:
    return "vibration.max_cycles" if cfg.scenario == "vibrated" else "freefall.fall_time"


def estimate_run(cfg: RunConfig) -> Estimate:
    """Frames, steps, memory and disk of the continuum run of ``cfg`` (see module doc)."""
    t0 = cfg.cell.t0
    if cfg.scenario == "vibrated":
        v = cfg.vibration
        # the upper bound: a run that is not periodic yet goes on up to max_cycles
        # (the same rule as setups.vibrated_setup)
        cycles = max(v.max_cycles, v.cycles) if v.cycles >= 2 else v.cycles
        duration = cycles / v.frequency
        rate = v.output_rate
        samples = int(min(math.ceil(duration * v.sample_rate) + 1, 2**62))
    else:
        ff = cfg.freefall
        duration = ff.pack_time + ff.ramp_time + ff.fall_time
        rate = ff.output_rate
        samples = 0
    frames = int(min(math.floor(duration * rate + 1e-9) + 1, 2**62))
    nx, nz = cfg.grid.nx, cfg.grid.nz
    dz = cfg.cell.height / nz  # D
    dt = min(cfg.solver.dt_max, DT_PER_DZ * (cfg.solver.cfl / 0.4) * dz * t0)  # s
    steps = int(min(math.ceil(duration / dt) + frames, 2**62))  # every frame ends a step
    profile = 3.0 * frames * nz * 8  # nu, w, T
    series = float(SERIES_PER_FRAME) * frames * 8
    state = float(SOLVER_ARRAYS) * nx * (nz + 1) * 8
    drive = 4.0 * samples * 8  # sampled, smoothed position, velocity, acceleration
    memory = PROFILE_COPIES * (profile + series) + state + drive
    output = profile + series + 2.0 * frames * 8
    checkpoint = profile + series + 4.0 * nx * (nz + 1) * 8
    return Estimate(cfg.scenario, duration, frames, nx, nz, steps, samples, memory, output,
                    checkpoint, SUBSTEPS[cfg.solver.time_scheme])


def check_budget(est: Estimate, cfg: RunConfig, budget: Budget = Budget()) -> None:
    """One-line GranflowError if ``est`` exceeds ``budget`` (naming the key and the flag)."""
    if budget.allow_large:
        return
    rate, span = _rate_key(cfg), _time_key(cfg)
    if est.memory_bytes > budget.max_memory_mb * MB:
        big = "vibration.sample_rate" if est.drive_samples * 32 > est.memory_bytes / 2 else rate
        raise GranflowError(
            f"estimated memory {est.memory_bytes / MB:.3g} MB exceeds the budget "
            f"{budget.max_memory_mb:.6g} MB ({est.frames} frames x {est.nz} cells): lower {big}, "
            f"grid.nz or {span}, or raise --max-memory (MB) or give --allow-large")
    if est.disk_bytes > budget.max_disk_mb * MB:
        raise GranflowError(
            f"estimated disk {est.disk_bytes / MB:.3g} MB (output + checkpoint) exceeds the budget "
            f"{budget.max_disk_mb:.6g} MB ({est.frames} frames x {est.nz} cells): lower {rate}, "
            f"grid.nz or {span}, or raise --max-disk (MB) or give --allow-large")
    if est.cell_steps > budget.max_cell_steps:
        raise GranflowError(
            f"estimated work {est.cell_steps:.3g} cell-steps (~{est.steps:.3g} steps x "
            f"{est.substeps} sub-steps of "
            f"{est.cells} cells, ~{_duration(est.solver_seconds)}) exceeds the budget "
            f"{budget.max_cell_steps:.3g}: lower grid.nz, grid.nx or {span}, or raise "
            f"--max-cell-steps or give --allow-large")
