"""The tracks format (SPEC §10): one row per particle per frame, real or simulated.

Columns ``frame`` (int), ``particle`` (int), ``x``, ``z`` [mm, lab frame, z up from the
container floor, x from the left wall]; optional ``vx``, ``vz`` [mm/s]. Per-frame data
(``z_plate`` [mm], wall forces) live in a second table, one row per frame. Metadata live in
the Parquet key-value store and in a JSON sidecar ``NAME.json`` (the sidecar wins).

Files: ``NAME.parquet`` (tracks), ``NAME.frames.parquet`` (per-frame), ``NAME.json``.
CSV works the same way (``NAME.csv``, ``NAME.frames.csv``).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import pandas as pd

from .atomic import atomic_write, json_text, write_text

REQUIRED_COLUMNS = ("frame", "particle", "x", "z")


@dataclass
class TracksMeta:
    """Metadata of a tracks file (units in the names' docs)."""

    frame_rate: float = 840.0  # Hz
    diameter: float = 3.175  # mm
    cell_width: float = 17.5 * 3.175  # mm
    cell_height: float = 20.0 * 3.175  # mm
    scenario: str = "vibrated"  # "freefall" or "vibrated"
    frequency: float | None = None  # Hz, vibrated
    gamma: float | None = None  # 1, vibrated
    length_unit: str = "mm"  # "mm" or "D"
    release_frame: int | None = None  # free fall: frame of the release (time zero)
    extra: dict = field(default_factory=dict)  # anything else (seed, engine, config, ...)

    def to_json(self) -> str:
        """Strict JSON (NaN/inf as null; anything else unknown as its str)."""
        return json_text(asdict(self), default=str)

    @classmethod
    def from_dict(cls, d: dict) -> "TracksMeta":
        known = {k: d[k] for k in cls.__dataclass_fields__ if k in d}
        extra = dict(known.pop("extra", {}) or {})
        extra.update({k: v for k, v in d.items() if k not in cls.__dataclass_fields__})
        return cls(**known, extra=extra)


def _stem(path: Path) -> Path:
    name = path.name
    for suf in (".parquet", ".csv"):
        if name.endswith(suf):
            return path.with_name(name[: -len(suf)])
    return path


SIDE_SUFFIXES = (".frames.parquet", ".frames.csv")


def side_file_of(path: str | Path) -> Path | None:
    """The main tracks file whose per-frame side file ``path`` is (``NAME.frames.parquet`` ->
    ``NAME.parquet``), or None if ``path`` is not named like a side file."""
    path = Path(path)
    for suf in SIDE_SUFFIXES:
        if path.name.endswith(suf) and len(path.name) > len(suf):
            return path.with_name(path.name[: -len(suf)] + suf[len(".frames"):])
    return None


def main_tracks_files(paths: list[str | Path]) -> list[Path]:
    """The tracks files among ``paths``, without per-frame side files whose main file exists
    (a shell glob ``repeat-*.parquet`` also matches ``repeat-0000.frames.parquet``); a side
    file without its main file is kept, so that reading it gives its own one-line error."""
    out: list[Path] = []
    for p in map(Path, paths):
        main = side_file_of(p)
        if main is not None and main.exists():
            continue  # read together with its main file
        out.append(p)
    return out


def write_tracks(path: str | Path, tracks: pd.DataFrame, meta: TracksMeta,
                 frames: pd.DataFrame | None = None) -> Path:
    """Write tracks (+ per-frame table, + JSON sidecar) atomically; format from the suffix."""
    path = Path(path)
    stem = _stem(path)
    csv = path.suffix == ".csv"
    suffix = ".csv" if csv else ".parquet"
    main = stem.with_name(stem.name + suffix)
    tracks = tracks.reset_index(drop=True)
    mj = meta.to_json()

    def put(df: pd.DataFrame, target: Path) -> None:
        if csv:
            atomic_write(target, lambda p: df.to_csv(p, index=False))
        else:
            import pyarrow as pa
            import pyarrow.parquet as pq

            table = pa.Table.from_pandas(df, preserve_index=False)
            table = table.replace_schema_metadata({**(table.schema.metadata or {}),
                                                   b"granflow": mj.encode()})
            atomic_write(target, lambda p: pq.write_table(table, p))

    if frames is not None:
        put(frames.reset_index(drop=True), stem.with_name(stem.name + ".frames" + suffix))
    write_text(stem.with_name(stem.name + ".json"), mj)
    put(tracks, main)  # last: its presence marks a complete write
    return main


def read_tracks(path: str | Path) -> tuple[pd.DataFrame, pd.DataFrame | None, TracksMeta]:
    """Read tracks, the per-frame table (or None) and metadata. No validation here."""
    path = Path(path)
    stem = _stem(path)
    csv = path.suffix == ".csv"
    meta_d: dict = {}
    if csv:
        tracks = pd.read_csv(path)
    else:
        import pyarrow.parquet as pq

        table = pq.read_table(path)
        md = table.schema.metadata or {}
        if b"granflow" in md:
            meta_d.update(json.loads(md[b"granflow"]))
        tracks = table.to_pandas()
    side = stem.with_name(stem.name + ".json")
    if side.exists():
        meta_d.update(json.loads(side.read_text()))
    fpath = stem.with_name(stem.name + ".frames" + (".csv" if csv else ".parquet"))
    frames = None
    if fpath.exists():
        frames = pd.read_csv(fpath) if csv else pd.read_parquet(fpath)
    return tracks, frames, TracksMeta.from_dict(meta_d)
