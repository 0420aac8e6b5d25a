"""Tracks in (SPEC §10): reading, validation, unit handling. Datasets are written by
``atomic.write_netcdf``.

Everything user-facing fails with a one-line :class:`~granflow.errors.InputError` naming
the file, column, value and allowed range, or (``drop_bad=True``) drops the offending rows
and records how many and why in :attr:`Repeat.dropped`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError
from ..tracks import REQUIRED_COLUMNS, TracksMeta, read_tracks

SCENARIOS = ("freefall", "vibrated")
FORCE_COLUMNS = ("fz_plate", "fz_lid", "fz_floor")


@dataclass
class Repeat:
    """One validated run: tracks and per-frame table in mm (lab frame), metadata resolved.

    ``tracks``: frame, particle, x, z [mm] (+ vx, vz [mm/s] after velocities).
    ``frames``: indexed by frame; ``time`` [s] (free fall: since release), ``z_plate``
    [mm, lab] (vibrated), wall forces [N] where present.
    """

    tracks: pd.DataFrame
    frames: pd.DataFrame
    meta: TracksMeta
    source: str = ""
    dropped: dict[str, int] = field(default_factory=dict)


def _fmt(v) -> str:
    return f"{v:.6g}" if isinstance(v, (float, np.floating)) else str(v)


def _as_number(name: str, v, integer: bool = False):
    """A metadata value as float (or int); a one-line InputError for any other type."""
    if v is None:
        return None
    try:
        if isinstance(v, bool) or not isinstance(v, (int, float, str, np.number)):
            raise TypeError
        x = float(v)
    except (TypeError, ValueError):
        raise InputError(f"metadata {name} = {v!r}: must be a number") from None
    if integer:
        if not math.isfinite(x) or x != round(x):
            raise InputError(f"metadata {name} = {v!r}: must be a whole number")
        return int(x)
    return x


#: largest |frame| or |particle| number: exact in float64 (times are frame / frame_rate)
MAX_ID = 2.0**53
#: frames present vs the span of frame numbers: the analysis resamples every frame of the
#: span, so a span far beyond the frames present is refused (docs/inputs.md)
MAX_SPAN_FACTOR = 10
MAX_SPAN_SLACK = 1000


def _nonfinite(v: np.ndarray) -> str:
    """'NaN', 'inf' or 'NaN and inf': which non-finite values ``v`` holds."""
    nan, inf = bool(np.isnan(v).any()), bool(np.isinf(v).any())
    return "NaN and inf" if nan and inf else ("inf" if inf else "NaN")


#: (name, low, high, unit) of metadata values; the same ranges as the config's keys
#: (dem.frame_rate, cell.diameter_mm, vibration.frequency); a cell at most 1000 D wide/tall
META_RANGES = (("frame_rate", 1e-3, 1e7, "Hz"), ("diameter", 0.01, 1000.0, "mm"),
               ("frequency", 1e-6, 1e4, "Hz"))
MAX_CELL_DIAMETERS = 1000
#: most time or phase bins a fields dataset may have (each bin holds a profile of ~400 z)
MAX_BINS = 20000


def check_bins(rep: "Repeat", time_bin: float | None, phase_bins: int) -> None:
    """One-line InputError if the binning of ``rep`` gives more than ``MAX_BINS`` bins
    (e.g. ``--time-bin 1e-12``), before any array of that size is made."""
    if rep.meta.scenario == "vibrated":
        n, what = phase_bins, f"--phase-bins = {phase_bins}"
    else:
        t = rep.frames["time"].to_numpy(float)
        width = time_bin or 1.0 / rep.meta.frame_rate
        n = (float(t.max() - t.min()) / width + 1.0) if t.size else 1.0
        what = f"--time-bin = {width:.6g} s over {float(t.max() - t.min()) if t.size else 0:.6g} s"
    if not n <= MAX_BINS:
        raise InputError(f"tracks '{rep.source}': {what} gives {n:.3g} bins: allowed: at most {MAX_BINS}")


_NUMERIC_META = ("frame_rate", "diameter", "cell_width", "cell_height", "frequency", "gamma")


def resolve_meta(meta: TracksMeta, **overrides) -> TracksMeta:
    """Apply non-None overrides (CLI flags win over metadata) and check the values."""
    upd = {k: v for k, v in overrides.items() if v is not None}
    m = replace(meta, **upd)
    m = replace(m, **{k: _as_number(k, getattr(m, k)) for k in _NUMERIC_META},
                release_frame=_as_number("release_frame", m.release_frame, integer=True))
    for name, lo in (("frame_rate", 0.0), ("diameter", 0.0), ("cell_width", 0.0), ("cell_height", 0.0)):
        v = getattr(m, name)
        if v is None or not math.isfinite(float(v)) or float(v) <= lo:
            raise InputError(f"metadata {name} = {v!r}: must be a finite number > {lo:g}")
    for name, lo, hi, unit in META_RANGES:  # the ranges of the config's matching keys
        v = getattr(m, name)
        if v is not None and not lo <= float(v) <= hi:
            raise InputError(f"metadata {name} = {_fmt(v)}: allowed: {lo:g} to {hi:g} {unit}")
    if m.scenario not in SCENARIOS:
        raise InputError(f"metadata scenario = {m.scenario!r}: allowed: {', '.join(SCENARIOS)}")
    if m.length_unit not in ("mm", "D"):
        raise InputError(f"metadata length_unit = {m.length_unit!r}: allowed: mm, D")
    if m.scenario == "vibrated" and (m.frequency is None or not float(m.frequency) > 0):
        raise InputError(f"metadata frequency = {m.frequency!r}: vibrated runs need a drive "
                         "frequency > 0 Hz (give --frequency)")
    if max(m.cell_width, m.cell_height) > MAX_CELL_DIAMETERS * m.diameter:
        raise InputError(f"cell {m.cell_width:g} x {m.cell_height:g} mm is larger than "
                         f"{MAX_CELL_DIAMETERS} ball diameters ({m.diameter:g} mm)")
    if m.cell_width < 2 * m.diameter or m.cell_height < 2 * m.diameter:
        raise InputError(f"cell {m.cell_width:g} x {m.cell_height:g} mm is smaller than 2 ball "
                         f"diameters ({m.diameter:g} mm)")
    return m


class _Dropper:
    def __init__(self, name: str, drop: bool):
        self.name, self.drop, self.dropped = name, drop, {}

    def check(self, df: pd.DataFrame, bad: np.ndarray, reason: str, detail: str) -> pd.DataFrame:
        n = int(np.count_nonzero(bad))
        if n == 0:
            return df
        if not self.drop:
            raise InputError(f"tracks '{self.name}': {n} row(s) with {detail} "
                             "(use --drop-bad to drop them)")
        self.dropped[reason] = self.dropped.get(reason, 0) + n
        return df[~bad]


def validate(tracks: pd.DataFrame, frames: pd.DataFrame | None, meta: TracksMeta,
             name: str = "<tracks>", drop_bad: bool = False) -> Repeat:
    """Check and normalise one run (converts D to mm). See the module doc for the rules."""
    missing = [c for c in REQUIRED_COLUMNS if c not in tracks.columns]
    if missing:
        raise InputError(f"tracks '{name}': missing column '{missing[0]}' "
                         f"(required: {', '.join(REQUIRED_COLUMNS)})")
    cols = list(REQUIRED_COLUMNS) + [c for c in ("vx", "vz") if c in tracks.columns]
    df = tracks[cols].copy()
    for c in cols:
        if not pd.api.types.is_numeric_dtype(df[c]):
            conv = pd.to_numeric(df[c], errors="coerce")
            bad = conv.isna() & df[c].notna()
            if bad.any():
                raise InputError(f"tracks '{name}': column '{c}' has non-numeric value "
                                 f"{df[c][bad].iloc[0]!r}")
            df[c] = conv
    if len(df) == 0:
        raise InputError(f"tracks '{name}': no rows")
    scale = meta.diameter if meta.length_unit == "D" else 1.0
    drop = _Dropper(name, drop_bad)
    for c in ("frame", "particle"):
        v = df[c].to_numpy(float)
        df = drop.check(df, ~np.isfinite(v), f"non-finite {c}", f"{_nonfinite(v)} in column '{c}'")
        v = df[c].to_numpy(float)
        df = drop.check(df, v != np.round(v), f"non-integer {c}", f"non-integer values in column '{c}'")
        v = df[c].to_numpy(float)
        df = drop.check(df, np.abs(v) > MAX_ID, f"{c} out of range",
                        f"{c} numbers beyond +-{MAX_ID:.0f} (allowed: |{c}| <= 2^53)")
    df["frame"] = df["frame"].astype(np.int64)
    df["particle"] = df["particle"].astype(np.int64)
    for c in ("x", "z"):
        df[c] = df[c].astype(float) * scale
        v = df[c].to_numpy()
        df = drop.check(df, ~np.isfinite(v), "non-finite position", f"{_nonfinite(v)} in column '{c}'")
    for c, hi in (("x", meta.cell_width), ("z", meta.cell_height)):
        v = df[c].to_numpy()
        bad = (v < 0.0) | (v > hi)
        if bad.any() and not drop_bad:
            w = v[bad][np.argmax(np.abs(v[bad] - 0.5 * hi))]
            raise InputError(f"tracks '{name}': {int(bad.sum())} row(s) with {c} outside the cell, "
                             f"e.g. {c} = {w:.6g} mm (allowed: 0 to {hi:.6g} mm)")
        df = drop.check(df, bad, f"{c} outside the cell", "")
    dup = df.duplicated(["frame", "particle"], keep="first").to_numpy()
    df = drop.check(df, dup, "duplicate (frame, particle)", "duplicate (frame, particle) pairs")
    for c in ("vx", "vz"):
        if c in df:
            df[c] = df[c].astype(float) * scale

    # per-frame table
    fr_all = np.unique(df["frame"].to_numpy())
    if len(fr_all):
        span = int(fr_all[-1]) - int(fr_all[0]) + 1  # the pipeline resamples every frame between
        if span > MAX_SPAN_FACTOR * len(fr_all) + MAX_SPAN_SLACK:
            raise InputError(
                f"tracks '{name}': frame numbers span {span} frames ({int(fr_all[0])} to "
                f"{int(fr_all[-1])}) but only {len(fr_all)} are present (allowed: a span of at "
                f"most {MAX_SPAN_FACTOR} x the frames present + {MAX_SPAN_SLACK})")
    if frames is not None and len(frames):
        if "frame" not in frames.columns:
            raise InputError(f"per-frame table of '{name}': missing column 'frame'")
        ft = frames.copy()
        ft = ft[np.isfinite(pd.to_numeric(ft["frame"], errors="coerce"))]
        ft["frame"] = ft["frame"].astype(np.int64)
        ft = ft.drop_duplicates("frame").set_index("frame").sort_index()
    else:
        ft = pd.DataFrame(index=pd.Index([], name="frame", dtype=np.int64))
    ft = ft.reindex(fr_all)
    ft.index.name = "frame"
    if "time" in ft and ft["time"].notna().all():
        ft["time"] = ft["time"].astype(float)
    else:
        ft["time"] = ft.index.to_numpy(float) / meta.frame_rate
    if meta.scenario == "freefall" and meta.release_frame is not None:
        t_rel = (ft["time"].get(int(meta.release_frame)) if int(meta.release_frame) in ft.index
                 else meta.release_frame / meta.frame_rate)
        ft["time"] = ft["time"] - float(t_rel)
    if "z_plate" in ft:
        ft["z_plate"] = pd.to_numeric(ft["z_plate"], errors="coerce") * scale
    if meta.scenario == "vibrated":
        if "z_plate" not in ft:
            raise InputError(f"tracks '{name}': vibrated run without plate positions "
                             "(per-frame column 'z_plate' missing)")
        nof = ft.index[~np.isfinite(ft["z_plate"].to_numpy(float))]
        if len(nof):
            bad = df["frame"].isin(nof).to_numpy()
            if not drop_bad:
                raise InputError(f"tracks '{name}': {len(nof)} frame(s) without plate position "
                                 f"z_plate, e.g. frame {int(nof[0])} (use --drop-bad to drop them)")
            df = drop.check(df, bad, "frame without z_plate", "")
            ft = ft.drop(index=nof)
        zb = np.maximum(ft["z_plate"].to_numpy(float), 0.0)
        below = df["z"].to_numpy() < df["frame"].map(pd.Series(zb, index=ft.index)).to_numpy()
        if below.any() and not drop_bad:
            raise InputError(f"tracks '{name}': {int(below.sum())} row(s) with z below the plate "
                             "(z < z_plate)")
        df = drop.check(df, below, "z below the plate", "")
    for c in FORCE_COLUMNS:
        if c in ft:
            ft[c] = pd.to_numeric(ft[c], errors="coerce").astype(float)
    if len(df) == 0:
        raise InputError(f"tracks '{name}': no rows left after dropping bad ones")
    ft = ft.loc[np.unique(df["frame"].to_numpy())]
    dt = np.diff(ft["time"].to_numpy())
    if np.any(dt <= 0):
        raise InputError(f"tracks '{name}': frame times are not strictly increasing")
    meta = replace(meta, length_unit="mm")
    return Repeat(df.sort_values(["frame", "particle"]).reset_index(drop=True), ft, meta, name,
                  drop.dropped)


def load_repeat(path: str | Path, drop_bad: bool = False, **overrides) -> Repeat:
    """Read a tracks file (Parquet or CSV, see :mod:`granflow.tracks`) and validate it."""
    p = Path(path)
    if not p.exists():
        raise InputError(f"tracks file '{p}' not found")
    if p.suffix not in (".parquet", ".csv"):
        raise InputError(f"tracks file '{p}': unknown format (allowed: .parquet, .csv)")
    try:
        tracks, frames, meta = read_tracks(p)
    except InputError:
        raise
    except Exception as exc:  # noqa: BLE001 - any reader failure is a bad file
        raise InputError(f"tracks file '{p}' cannot be read: {type(exc).__name__}: "
                         f"{str(exc).splitlines()[0] if str(exc) else ''}") from None
    meta = resolve_meta(meta, **overrides)
    return validate(tracks, frames, meta, str(p), drop_bad)
