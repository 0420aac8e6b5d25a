"""Many independent repeats of one protocol, in parallel processes, resumable.

Repeat k uses ``numpy.random.SeedSequence(dem.seed).spawn(n)[k]`` (identical to
``SeedSequence(dem.seed, spawn_key=(k,))``, so repeat k does not depend on how many repeats
are asked for). Each repeat is written as ``DIR/repeat-XXXX.parquet`` (+ ``.frames.parquet``
+ ``.json``) as soon as it finishes; ``tracks.write_tracks`` writes the main file last and
atomically, so its presence marks a finished repeat and a rerun skips it.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import RunConfig
from ..errors import GranflowError, InputError
from ..pool import pool_map
from ..progress import progress_bar


def repeat_seed(master: int, k: int) -> np.random.SeedSequence:
    """The seed sequence of repeat ``k`` under master seed ``master``."""
    return np.random.SeedSequence(master, spawn_key=(k,))


def repeat_path(out_dir: Path, k: int) -> Path:
    return Path(out_dir) / f"repeat-{k:04d}.parquet"


def run_one(cfg: RunConfig, k: int, out_dir: Path | None = None, diagnostics: bool = False):
    """Run repeat ``k`` in this process; write it under ``out_dir`` if given.

    Returns (tracks, frames, meta) as written.
    """
    from ..tracks import write_tracks
    from .engine import engine_version
    from .geometry import Cell
    from .output import frames_table, tracks_meta, tracks_table
    from .protocols import run_protocol

    seq = repeat_seed(cfg.dem.seed, k)
    rec, info = run_protocol(cfg, np.random.default_rng(seq), diagnostics=diagnostics)
    meta = tracks_meta(cfg, rec, info, repeat=k, seed_entropy=seq.entropy, engine=engine_version(),
                       ball_mass=Cell.from_config(cfg).mass)
    tracks, frames = tracks_table(rec), frames_table(rec)
    if out_dir is not None:
        write_tracks(repeat_path(out_dir, k), tracks, meta, frames)
    return tracks, frames, meta


def _worker(cfg_json: str, k: int, out_dir: str) -> tuple[int, float]:
    cfg = RunConfig.model_validate_json(cfg_json)
    _, _, meta = run_one(cfg, k, Path(out_dir))
    return k, float(meta.extra["solver_wall_seconds"])


@dataclass
class RepeatsSummary:
    """What :func:`run_repeats` did: indices run and skipped, LAMMPS seconds per repeat."""

    out_dir: Path
    ran: list[int]
    skipped: list[int]
    solver_seconds: dict[int, float]


def _check_resumable(out_dir: Path, cfg: RunConfig, existing: list[int]) -> None:
    """A rerun may only add repeats of the same resolved configuration."""
    from .output import config_digest

    want = config_digest(cfg)
    for k in existing:
        side = repeat_path(out_dir, k).with_suffix(".json")
        try:
            have = json.loads(side.read_text())["extra"]["config_digest"]
        except (OSError, KeyError, ValueError):
            raise InputError(f"'{side}' is missing or unreadable; remove repeat {k} to rerun it") from None
        if have != want:
            raise InputError(f"'{out_dir}' holds repeats of a different configuration "
                             f"({side.name}); use another --out folder")


def run_repeats(cfg: RunConfig, n_repeats: int, out_dir: str | Path, workers: int | None = None,
                progress: bool = True) -> RepeatsSummary:
    """Run repeats 0..n-1 of ``cfg`` into ``out_dir`` on ``workers`` processes (default: all cores)."""
    if n_repeats < 1:
        raise GranflowError(f"invalid value --repeats = {n_repeats}: allowed: >= 1")
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create output folder '{out}': {exc.strerror}") from None
    done = [k for k in range(n_repeats) if repeat_path(out, k).exists()]
    _check_resumable(out, cfg, done)
    todo = [k for k in range(n_repeats) if k not in done]
    workers = max(1, min(workers or os.cpu_count() or 1, len(todo) or 1))
    solver: dict[int, float] = {}
    if todo:
        from .engine import new_instance
        from .protocols import prepare

        prepare(cfg)  # impossible configs fail here, before any worker starts
        new_instance().close()  # so does a missing or broken LAMMPS

        cfg_json = cfg.model_dump_json()
        desc = "DEM repeats" + (f" ({len(done)} already done)" if done else "")
        with progress_bar(desc, unit="repeats", enabled=progress) as bar:
            bar(0, len(todo))

            def finished(i: int, result: tuple[int, float]) -> None:
                solver[result[0]] = result[1]
                bar(len(solver), len(todo))

            # in spawned child processes, as before: even one worker is not this process
            pool_map(_worker, [(cfg_json, k, str(out)) for k in todo], workers, finished,
                     start_method="spawn", inline=False)
    return RepeatsSummary(out, todo, done, solver)
