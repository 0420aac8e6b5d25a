"""Driver: many tracks files -> one Dataset, in parallel over repeats (I/O + orchestration)."""

from __future__ import annotations

import os
from pathlib import Path

from ..atomic import write_netcdf
from ..errors import InputError
from ..pool import pool_map
from ..progress import progress_bar
from .io import check_bins, load_repeat
from .pipeline import Settings, combine, repeat_sums, with_velocities


def _one(path: str, settings: Settings, drop_bad: bool, overrides: dict):
    rep = load_repeat(path, drop_bad=drop_bad, **overrides)
    check_bins(rep, settings.time_bin, settings.phase_bins)  # before arrays of that size
    rep = with_velocities(rep)
    return repeat_sums(rep, settings), rep.meta


def _check_same(metas, paths) -> None:
    m0 = metas[0]
    for m, p in zip(metas[1:], paths[1:]):
        for k in ("scenario", "diameter", "cell_width", "cell_height", "frequency"):
            a, b = getattr(m0, k), getattr(m, k)
            if a != b and not (isinstance(a, float) and isinstance(b, float) and abs(a - b) <= 1e-9 * abs(a)):
                raise InputError(f"tracks '{p}': {k} = {b!r} differs from '{paths[0]}' ({a!r}); "
                                 "repeats must share the condition")


def compute_fields(paths: list[str | Path], settings: Settings | None = None, workers: int = 1,
                   drop_bad: bool = False, progress: bool = False, out: str | Path | None = None,
                   report=print, **overrides):
    """Tracks files (repeats of one condition) -> Dataset (written to ``out`` if given).

    ``overrides`` (frame_rate, diameter, cell_width, cell_height, scenario, frequency) win
    over each file's metadata. Repeats run in ``workers`` processes. ``report`` receives
    one line per repeat that had rows dropped.
    """
    settings = settings or Settings()
    paths = [str(p) for p in paths]
    if not paths:
        raise InputError("no tracks files given")
    for p in paths:
        if not Path(p).exists():
            raise InputError(f"tracks file '{p}' not found")
    workers = max(1, min(int(workers), len(paths), os.cpu_count() or 1))
    with progress_bar("fields", unit="repeats", enabled=progress, transient=True) as bar:
        n_done = [0]

        def finished(i: int, result) -> None:
            n_done[0] += 1
            bar(n_done[0], len(paths))

        results = pool_map(_one, [(p, settings, drop_bad, overrides) for p in paths], workers, finished)
    parts = [r[0] for r in results]
    metas = [r[1] for r in results]
    _check_same(metas, paths)
    for p in parts:
        if p["dropped"]:
            report(f"{p['source']}: dropped " + ", ".join(f"{v} row(s) ({k})" for k, v in p["dropped"].items()))
    ds = combine(parts, settings, metas[0])
    if out is not None:
        write_netcdf(ds, out)
    return ds


def cli_fields(paths, out, keep_2d=False, workers=1, drop_bad=False, time_bin=None,
               phase_bins=None, **overrides) -> None:
    """Body of ``granflow fields``: paper defaults from ``granflow.config``, one-line report."""
    from ..config import RunConfig

    cfg = RunConfig()
    s = Settings.from_config(cfg, time_bin=time_bin, keep_2d=keep_2d)
    if phase_bins is not None:
        if phase_bins < 2:
            raise InputError(f"--phase-bins = {phase_bins}: must be >= 2")
        s.phase_bins = phase_bins
    if time_bin is not None and not time_bin > 0:
        raise InputError(f"--time-bin = {time_bin}: must be > 0 s")
    ds = compute_fields(paths, s, workers, drop_bad, progress=True, out=out, **overrides)
    print(f"wrote '{out}': {ds.attrs['scenario']}, {ds.attrs['n_repeats']} repeat(s), "
          f"{ds.attrs['n_frames']} frames, {ds.sizes['time']} time bins x {ds.sizes['z']} z")
    if "transient_cycles_dropped" in ds.attrs:
        print(f"transient rule: {ds.attrs['transient_rule']}; cycles dropped per repeat "
              f"{ds.attrs['transient_cycles_dropped']}, analysed {ds.attrs['analysed_cycles']}"
              + (f"; warning: {ds.attrs['transient_not_settled']} repeat(s) never met the tolerance"
                 if ds.attrs["transient_not_settled"] else ""))


def transient_summary(paths: list[str | Path], cfg) -> str:
    """One line: what the transient rule (``pipeline.transient_of``, the one rule of ``granflow
    dem``, ``fields`` and ``reproduce``) drops from each vibrated repeat, under ``cfg.analysis``."""
    from .pipeline import transient_of

    s = Settings.from_config(cfg)
    res = [transient_of(load_repeat(p), s) for p in paths]
    res = [r for r in res if r is not None]
    if not res:
        return ""
    dropped = [r.dropped for r in res]
    analysed = [r.analysed for r in res]
    line = (f"transient rule (analysis.transient_min_cycles = {s.transient_min_cycles}, "
            f"analysis.transient_tolerance = {s.transient_tolerance:g} D): cycles dropped per repeat "
            f"{dropped}, analysed {min(analysed)}-{max(analysed)} per repeat")
    unsettled = sum(not r.settled for r in res)
    if unsettled:
        line += (f"; warning: in {unsettled} repeat(s) no cycle-to-cycle change of the mean centre-of-mass "
                 f"height fell within the tolerance (only the minimum was dropped)")
    if min(analysed) < 8:
        line += f"; warning: fewer than 8 analysed cycles in a repeat (raise dem.cycles)"
    return line
