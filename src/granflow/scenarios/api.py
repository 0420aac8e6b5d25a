"""High-level entry points of continuum runs (used by the CLI, reproduce and sweeps)."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Callable

from ..atomic import output_lock, probe_writable, write_netcdf
from ..config import RunConfig, load_config
from ..errors import GranflowError
from .estimate import SUBSTEPS, Budget, Estimate, check_budget, estimate_run
from .observers import BaseObserver, ProgressBar
from .runner import prepare, run


def default_output(cfg: RunConfig) -> Path:
    return Path(f"{cfg.scenario}-{cfg.bc}.nc")


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def check_output_path(path: Path, flag: str = "--out") -> None:
    """One-line errors for an output path that cannot be a file: a folder, or a path
    under a regular file (``a.nc/b.nc``)."""
    if path.exists() and path.is_dir():
        raise GranflowError(f"{flag} '{path}' is a folder; give a file name ending in .nc")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise GranflowError(f"cannot write {flag} '{path}': '{parent}' is a file, not a folder")
            break


def check_writable(path: Path) -> None:
    """Fail early (before a long run) if ``path`` cannot be written: a one-line error."""
    check_output_path(path)
    try:
        probe_writable(path.parent)
    except OSError as exc:
        raise GranflowError(f"cannot write --out '{path}': {exc.strerror or exc}") from None


def plan_run(preset_or_config: str, bc: str | None = None, overrides: list[str] | None = None,
             budget: Budget = Budget(), cfg: RunConfig | None = None) -> tuple[RunConfig, Estimate]:
    """Resolve and validate the config, estimate the run, check the budget (one-line errors)."""
    cfg = cfg or load_config(preset_or_config, overrides, bc=bc)
    est = estimate_run(cfg)
    check_budget(est, cfg, budget)
    return cfg, est


class WorkBudget(BaseObserver):
    """Stops a run whose solver work passes ``budget.max_cell_steps`` (the estimate can be
    too low, e.g. for a stiff config that forces small steps): a one-line GranflowError
    naming the flag, instead of a run with no end in sight."""

    def __init__(self, budget: Budget, cfg: RunConfig):
        # cell-steps count Euler sub-steps (3 per extrap2 step), as in the estimate
        self.max_steps = (math.inf if budget.allow_large else
                          budget.max_cell_steps / (cfg.grid.nx * cfg.grid.nz
                                                   * SUBSTEPS[cfg.solver.time_scheme]))
        self.steps = 0

    def step(self, state, dt, report) -> None:
        self.steps += 1
        if self.steps > self.max_steps:
            raise GranflowError(
                f"the run passed the work budget after {self.steps} steps (--max-cell-steps / "
                f"cells); it takes smaller steps than estimated: raise --max-cell-steps or give "
                f"--allow-large")


def run_to_file(preset_or_config: str, bc: str | None = None, overrides: list[str] | None = None,
                out: Path | None = None, resume: bool = False, progress: bool = True,
                cfg: RunConfig | None = None, budget: Budget = Budget(),
                say: Callable[[str], None] = _stderr):
    """Resolve the config, check the estimate against ``budget``, run with a progress bar
    and a checkpoint beside OUT, write OUT. OUT is locked while it is written (a second
    writer gets a one-line error). ``say`` gets the one-line notes (resume, compiling)."""
    cfg, _ = plan_run(preset_or_config, bc, overrides, budget, cfg)
    out = Path(out) if out is not None else default_output(cfg)
    check_writable(out)
    ckpt = out.with_name(out.name + ".ckpt.npz")
    prepared = prepare(cfg)  # validates before any output or progress bar appears
    with output_lock(out):
        if resume:
            say(f"granflow: resuming from checkpoint '{ckpt}'" if ckpt.exists() else
                f"granflow: --resume: no checkpoint '{ckpt}'; starting from the beginning")
        from .compiling import COMPILING_MESSAGE, kernels_will_compile

        if kernels_will_compile():
            say(COMPILING_MESSAGE)
        bar = ProgressBar(f"{cfg.scenario} bc={cfg.bc}", enabled=progress)
        ds, _ = run(cfg, checkpoint=ckpt, resume=resume, prepared=prepared,
                    observers=[bar, WorkBudget(budget, cfg)])
        write_netcdf(ds, out)
        if ckpt.exists():
            ckpt.unlink()
    return out, ds
