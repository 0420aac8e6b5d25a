"""Particle stage of ``granflow reproduce``: DEM repeats -> pooled fields + per-repeat summaries.

The fields pipeline reduces each repeat to additive per-bin sums
(:func:`granflow.fields.pipeline.repeat_sums`); the pooled field is the sum over all
repeats (the central value of every particle figure), and each repeat's own sums give the
per-repeat summaries whose spread is the standard error. Each repeat's sums are cached in
``DIR/repeat-XXXX.sums.pkl`` with a key (config digest of the DEM run, analysis settings
including the transient rule), so adding repeats to a finished folder only analyses the new
ones.

Vibrated repeats drop their transient cycles inside the fields pipeline, by the one rule
that ``granflow fields`` uses too (``fields.pipeline.transient_of``; docs/analysis.md).
"""

from __future__ import annotations

import pickle
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..atomic import write_bytes
from ..hashing import config_hash
from ..pool import pool_map
from ..fields.io import load_repeat
from ..fields.pipeline import Settings, combine, repeat_sums, with_velocities

SUMS_VERSION = 2


def sums_key(dem_digest: str, settings: Settings) -> str:
    """16-character key of a repeat's cached sums (the transient rule is in ``settings``)."""
    return config_hash({"v": SUMS_VERSION, "dem": dem_digest, "settings": asdict(settings)}, length=16)


def _sums_path(track_path: Path) -> Path:
    return track_path.with_name(track_path.name.replace(".parquet", ".sums.pkl"))


def _load_cached(track_path: Path, key: str):
    p = _sums_path(track_path)
    try:
        with open(p, "rb") as fh:
            obj = pickle.load(fh)
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError, ValueError):
        return None
    if not isinstance(obj, dict) or obj.get("key") != key:
        return None
    return obj["part"], obj["meta"]


def _one(path: str, settings: Settings, key: str):
    rep = with_velocities(load_repeat(path))
    part = repeat_sums(rep, settings)
    write_bytes(_sums_path(Path(path)), pickle.dumps({"key": key, "part": part, "meta": rep.meta}))
    return part, rep.meta


def repeat_parts(paths: list[Path], settings: Settings, key: str,
                 workers: int = 1, update=None) -> tuple[list, list, int]:
    """Per-repeat sums of ``paths`` (cached ones reused); returns (parts, metas, n_cached)."""
    parts: list = [None] * len(paths)
    metas: list = [None] * len(paths)
    todo = []
    for i, p in enumerate(paths):
        c = _load_cached(Path(p), key)
        if c is None:
            todo.append(i)
        else:
            parts[i], metas[i] = c
    done = len(paths) - len(todo)
    if update:
        update(done, len(paths))
    workers = max(1, min(int(workers), len(todo) or 1))
    n_done = [done]

    def finished(j: int, result) -> None:
        parts[todo[j]], metas[todo[j]] = result
        n_done[0] += 1
        if update:
            update(n_done[0], len(paths))

    pool_map(_one, [(str(paths[i]), settings, key) for i in todo], workers, finished)
    return parts, metas, len(paths) - len(todo)


def pooled_and_per_repeat(parts: list, metas: list, settings: Settings):
    """(pooled dataset, list of per-repeat datasets)."""
    pooled = combine(parts, settings, metas[0])
    singles = [combine([p], settings, m) for p, m in zip(parts, metas)]
    return pooled, singles


def plate_traces(paths: list[Path]) -> list[tuple[np.ndarray, np.ndarray]]:
    """(time [s], z_plate [mm]) per vibrated repeat, from the DEM frames tables."""
    import pandas as pd

    out = []
    for p in paths:
        fp = Path(p).with_name(Path(p).name.replace(".parquet", ".frames.parquet"))
        if fp.exists():
            ft = pd.read_parquet(fp, columns=["time", "z_plate"])
            out.append((ft["time"].to_numpy(float), ft["z_plate"].to_numpy(float)))
    return out
