"""Parameter sweeps on dask.distributed (SPEC §10, docs/sweeps.md).

``load_sweep(path)`` reads and validates a sweep TOML; ``run_sweep(path, out, scheduler,
workers)`` runs every point as one dask task writing its own file and combines the
per-point summaries into ``OUT/sweep.nc``; rerunning skips finished points.
"""

from .spec import Point, SweepError, SweepSpec, load_sweep, parse_sweep

__all__ = ["Point", "SweepError", "SweepSpec", "load_sweep", "parse_sweep", "run_sweep"]


def run_sweep(*args, **kwargs):
    """See :func:`granflow.sweep.run.run_sweep` (imported lazily: dask is optional)."""
    from .run import run_sweep as _run

    return _run(*args, **kwargs)
