"""Sweep files (SPEC §10): loading, validation and the list of points.

A sweep is a TOML file::

    base = "vibrated"            # preset name or config path (relative to the sweep file)
    engine = "continuum"         # optional: "continuum" (default) or "dem" (particles)
    repeats = 1                  # dem only: seeded repeats per point
    bc = "new"                   # optional fixed top-level key (or sweep it in [grid])

    [set]                        # optional fixed overrides, dotted keys or nested tables
    "vibration.cycles" = 8

    [grid]                       # one non-empty list per dotted key; the points are the
    "vibration.gamma" = [2.0, 2.5, 3.0]   # Cartesian product, in the order given
    bc = ["old", "new"]

Every point's configuration is resolved and validated with the same loader as
``granflow run`` before anything runs, so a bad value fails at once with a one-line
:class:`~granflow.config.ConfigError` naming the point.
"""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..config import PRESETS, ConfigError, RunConfig, load_config, read_toml
from ..config.dotted import flatten, nest
from ..hashing import config_hash as _hash

TOP_KEYS = ("base", "engine", "repeats", "set", "grid", "bc", "scenario")
ENGINES = ("continuum", "dem")
MAX_REPEATS = 1000
MAX_POINTS = 10000
#: bump when the point file layout changes, so old point files are recomputed
POINT_SCHEMA = 1


class SweepError(ConfigError):
    """A bad sweep file (one-line message naming the key, value and what is allowed)."""


def _nest(flat: dict[str, Any]) -> dict:
    return nest(flat, SweepError)


@dataclass
class Point:
    """One point of the grid: its index in the grid, swept values and resolved config."""

    index: tuple[int, ...]
    values: dict[str, Any]
    cfg: RunConfig
    config_hash: str
    name: str

    @property
    def file_name(self) -> str:
        return self.name + ".nc"


@dataclass
class SweepSpec:
    path: Path | None
    base: str
    engine: str
    fixed: dict[str, Any]  # flat dotted key -> value (from [set] and top-level bc/scenario)
    grid: dict[str, list]  # ordered dotted key -> values
    points: list[Point] = field(default_factory=list)
    repeats: int = 1  # dem: seeded repeats per point

    @property
    def dims(self) -> list[str]:
        return list(self.grid)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(v) for v in self.grid.values())

    def base_config(self) -> RunConfig:
        """The base config with the fixed overrides only (no grid values)."""
        return load_config(self.base, _nest(self.fixed))


_KEY_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")


def _check_key(key: Any, where: str) -> str:
    if not isinstance(key, str) or not _KEY_RE.match(key):
        raise SweepError(f"invalid key {where}.{key!r}: use dotted config keys like 'vibration.gamma'")
    return key


def _check_scalar(key: str, v: Any, where: str) -> Any:
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise SweepError(f"invalid value {where}.{key} = {v!r}: allowed: numbers or strings")
    if isinstance(v, float) and not math.isfinite(v):
        raise SweepError(f"invalid value {where}.{key} = {v!r}: must be finite")
    if isinstance(v, str) and (not v or len(v) > 200 or any(ord(c) < 32 for c in v)):
        raise SweepError(f"invalid value {where}.{key} = {v!r}: strings must be 1-200 printable characters")
    return v


def _value_text(v: Any) -> str:
    return repr(v) if isinstance(v, float) else str(v)


_SAFE = re.compile(r"[^A-Za-z0-9._=+,-]")


def point_name(values: dict[str, Any], config_hash: str) -> str:
    """Readable file stem ``key=value,key=value`` (unsafe characters -> '_'); long ones
    are replaced by the config hash."""
    name = ",".join(f"{k}={_value_text(v)}" for k, v in values.items())
    name = _SAFE.sub("_", name)
    if len(name) > 150 or name.startswith((".", "-")) or not name:
        name = "point-" + config_hash[:16]
    return name


def config_hash(cfg: RunConfig, engine: str = "continuum", repeats: int = 1) -> str:
    """sha256 of the resolved configuration (and engine, repeats for dem, point schema):
    what a point file must match to count as finished."""
    d = {"engine": engine, "schema": POINT_SCHEMA, "config": cfg.model_dump(mode="json")}
    if engine == "dem":
        d["repeats"] = repeats
    return _hash(d, compact=True)


def _resolve_base(base: Any, sweep_path: Path | None) -> str:
    if not isinstance(base, str) or not base:
        raise SweepError(f"invalid value base = {base!r}: a preset ({', '.join(PRESETS)}) or a config path")
    if base in PRESETS:
        return base
    p = Path(base)
    if not p.is_absolute() and sweep_path is not None:
        p = sweep_path.parent / p
    if not p.is_file():
        raise SweepError(f"invalid value base = {base!r}: not a preset ({', '.join(PRESETS)}) "
                         f"and no config file '{p}'")
    return str(p)


def parse_sweep(data: dict, path: Path | None = None) -> SweepSpec:
    """Validate a sweep dict (as read from TOML) and resolve every point."""
    if not isinstance(data, dict):
        raise SweepError("a sweep file must be a TOML table")
    unknown = [k for k in data if k not in TOP_KEYS]
    if unknown:
        raise SweepError(f"unknown sweep key '{unknown[0]}' (allowed: {', '.join(TOP_KEYS)})")
    if "base" not in data:
        raise SweepError(f"sweep needs 'base' (a preset: {', '.join(PRESETS)}, or a config path)")
    base = _resolve_base(data["base"], path)
    engine = data.get("engine", "continuum")
    if engine not in ENGINES:
        raise SweepError(f"invalid value engine = {engine!r}: allowed: {', '.join(ENGINES)}")
    repeats = data.get("repeats", 1)
    if "repeats" in data and engine != "dem":
        raise SweepError("'repeats' applies only to engine = \"dem\"")
    if isinstance(repeats, bool) or not isinstance(repeats, int) or not 1 <= repeats <= MAX_REPEATS:
        raise SweepError(f"invalid value repeats = {repeats!r}: allowed: integers >= 1 and <= {MAX_REPEATS}")
    fixed: dict[str, Any] = {}
    s = data.get("set", {})
    if not isinstance(s, dict):
        raise SweepError(f"invalid value set = {s!r}: must be a table of dotted keys")
    for k, v in flatten(s, empty_table_error=SweepError).items():
        for part in k.split("."):
            _check_key(part, "set")
        fixed[k] = _check_scalar(k, v, "set")
    for k in ("bc", "scenario"):
        if k in data:
            if k in fixed:
                raise SweepError(f"key '{k}' is given both at the top level and in [set]")
            fixed[k] = _check_scalar(k, data[k], "<top>")
    g = data.get("grid")
    if not isinstance(g, dict) or not g:
        raise SweepError("sweep needs a non-empty [grid] table: one list of values per dotted key")
    grid: dict[str, list] = {}
    for k, vals in g.items():
        if isinstance(vals, dict):
            raise SweepError(f"invalid grid key '{k}': write dotted keys in quotes, "
                             f"e.g. \"vibration.gamma\" = [2.0, 3.0]")
        _check_key(k, "grid")
        if not isinstance(vals, list) or not vals:
            raise SweepError(f"invalid value grid.{k} = {vals!r}: must be a non-empty list")
        vals = [_check_scalar(k, v, "grid") for v in vals]
        if len(set(map(repr, vals))) != len(vals):
            raise SweepError(f"invalid value grid.{k} = {vals!r}: values repeat")
        if len({type(v) is str for v in vals}) > 1:
            raise SweepError(f"invalid value grid.{k} = {vals!r}: mixes numbers and strings")
        if k in fixed:
            raise SweepError(f"key '{k}' is both fixed ([set]/top level) and swept ([grid])")
        if k in ("base", "engine", "repeats"):
            raise SweepError(f"'{k}' cannot be swept")
        grid[k] = vals
    n = math.prod(len(v) for v in grid.values())
    if n > MAX_POINTS:
        raise SweepError(f"sweep has {n} points: allowed: at most {MAX_POINTS}")
    spec = SweepSpec(path, base, engine, fixed, grid, repeats=repeats)
    spec.base_config()  # fixed overrides alone must be valid
    names: dict[str, tuple] = {}
    keys = list(grid)
    for idx in itertools.product(*(range(len(v)) for v in grid.values())):
        values = {k: grid[k][i] for k, i in zip(keys, idx)}
        flat = dict(fixed)
        flat.update(values)
        try:
            cfg = load_config(base, _nest(flat))
        except ConfigError as exc:
            where = ", ".join(f"{k}={_value_text(v)}" for k, v in values.items())
            raise SweepError(f"sweep point ({where}): {exc}") from None
        h = config_hash(cfg, engine, repeats)
        name = point_name(values, h)
        if name in names:  # distinct values that sanitise to the same name
            name = "point-" + h[:16]
        names[name] = idx
        spec.points.append(Point(idx, values, cfg, h, name))
    hashes = {p.config_hash for p in spec.points}
    if len(hashes) != len(spec.points):
        raise SweepError("two sweep points resolve to the same configuration (a swept key has no effect?)")
    return spec


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep TOML file; raises :class:`SweepError` (a GranflowError)."""
    p = Path(path)
    if p.is_dir():
        raise SweepError(f"sweep file '{p}' is a folder")
    try:
        data = read_toml(p)
    except ConfigError as exc:
        raise SweepError(str(exc).replace("config file", "sweep file", 1)) from None
    return parse_sweep(data, p)
