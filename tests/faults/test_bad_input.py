"""Bad input everywhere (hypothesis): every reader either works or raises GranflowError with
a one-line message -- never another exception, a hang, or a file left behind.

Readers: the config loader (TOML files, override strings), the sweep loader, the tracks
reader (``granflow.fields.io.load_repeat``: CSV + JSON sidecar + per-frame table) and the
plate-trajectory CSV reader (``granflow.drive.read_trajectory_csv``).
"""

from __future__ import annotations

import datetime as dt
import json
import math
import os
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from granflow.config import RunConfig, load_config
from granflow.errors import GranflowError

from faults_helpers import toml_str, toml_value_text

pytestmark = pytest.mark.timeout(300)

#: GRANFLOW_BAD_INPUT_EXAMPLES=2000 for a deeper search; the deadline turns a hang into a failure
SETTINGS = settings(max_examples=int(os.environ.get("GRANFLOW_BAD_INPUT_EXAMPLES", "150")), deadline=dt.timedelta(seconds=10),
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])

# ----------------------------------------------------------------------------- helpers

KNOWN: dict[str, list[str]] = {
    name: list(info.annotation.model_fields)
    for name, info in RunConfig.model_fields.items()
    if isinstance(info.annotation, type) and hasattr(info.annotation, "model_fields")
}
SECTIONS = list(KNOWN)
DOTTED = [f"{s}.{k}" for s, ks in KNOWN.items() for k in ks] + ["bc", "scenario"]


def check_outcome(fn, *args, **kwargs):
    """Call fn: fine, or GranflowError with a one-line, non-empty message. Anything else fails
    the test (hypothesis shrinks to the smallest input and shows the traceback)."""
    try:
        return fn(*args, **kwargs)
    except GranflowError as exc:
        msg = str(exc)
        assert msg.strip(), f"{type(exc).__name__} with an empty message"
        assert "\n" not in msg and "\r" not in msg, f"multi-line message: {msg!r}"
        assert "Traceback" not in msg
        return exc


class Scratch:
    """A fresh folder per example; asserts the reader created no files in it."""

    def __enter__(self):
        self._td = tempfile.TemporaryDirectory(prefix="granflow-bad-")
        self.dir = Path(self._td.name)
        return self

    def write(self, name: str, content: str | bytes) -> Path:
        p = self.dir / name
        if isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content, encoding="utf-8", errors="surrogatepass")
        return p

    def __exit__(self, *exc):
        self._td.cleanup()

    def snapshot(self):
        return sorted(os.listdir(self.dir))


# ----------------------------------------------------------------------------- TOML text

scalars = st.one_of(
    st.integers(min_value=-(2 ** 63), max_value=2 ** 63 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.booleans(),
    st.dates(),
    st.sampled_from(["old", "new", "vibrated", "freefall", "dem", "continuum", ""]),
    st.sampled_from([0, 1, -1, 0.5, 1e300, -1e-300, 3.0, 2.5, 161, 5]),
)
values = st.recursive(scalars, lambda c: st.one_of(st.lists(c, max_size=4),
                                                   st.dictionaries(st.text(max_size=6), c, max_size=3)),
                      max_leaves=8)
keys = st.one_of(st.sampled_from(DOTTED), st.text(min_size=1, max_size=10))


def garble(text: str, data) -> str:
    """Optionally mutate valid TOML text: insert, delete or duplicate a random slice."""
    how = data.draw(st.sampled_from(["keep", "keep", "insert", "delete", "dup"]))
    if how == "keep" or not text:
        return text
    i = data.draw(st.integers(0, len(text)))
    if how == "insert":
        return text[:i] + data.draw(st.text(max_size=8)) + text[i:]
    j = data.draw(st.integers(i, len(text)))
    return text[:i] + text[j:] if how == "delete" else text[:j] + text[i:j] + text[j:]


@st.composite
def config_toml(draw):
    lines = []
    if draw(st.booleans()):
        lines.append(f"base = {toml_value_text(draw(st.one_of(st.sampled_from(['vibrated', 'freefall']), scalars)))}")
    for k in draw(st.lists(st.sampled_from(["scenario", "bc", "engine"]) | st.text(max_size=5), max_size=2)):
        lines.append(f"{toml_str(k)} = {toml_value_text(draw(values))}")
    for sec in draw(st.lists(st.one_of(st.sampled_from(SECTIONS), st.text(min_size=1, max_size=6)),
                             max_size=3, unique=True)):
        lines.append(f"[{toml_str(sec)}]")
        pool = KNOWN.get(sec, [])
        for k in draw(st.lists(st.sampled_from(pool) if pool else st.text(min_size=1, max_size=6),
                               max_size=4, unique=True)):
            lines.append(f"{toml_str(k)} = {toml_value_text(draw(values))}")
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------- config loader

@SETTINGS
@given(text=config_toml(), data=st.data())
def test_config_loader_random_toml(text, data):
    text = garble(text, data)
    with Scratch() as s:
        p = s.write("c.toml", text)
        r = check_outcome(load_config, p)
        assert isinstance(r, (RunConfig, GranflowError))
        assert s.snapshot() == ["c.toml"]


@SETTINGS
@given(raw=st.one_of(st.binary(max_size=200), st.text(max_size=200).map(lambda t: t.encode("utf-8", "surrogatepass"))))
def test_config_loader_random_bytes(raw):
    with Scratch() as s:
        p = s.write("c.toml", raw)
        check_outcome(load_config, p)
        assert s.snapshot() == ["c.toml"]


line_text = st.text(max_size=30)  # control characters included: messages must stay one line

override_item = st.one_of(
    line_text,
    st.builds(lambda k, v: f"{k}={v}", st.one_of(st.sampled_from(DOTTED), line_text),
              st.one_of(values.map(toml_value_text), line_text)),
    st.builds(lambda k, v: f"{k}.{v}=1", st.sampled_from(DOTTED), line_text),
)


@SETTINGS
@given(items=st.lists(override_item, max_size=5), preset=st.sampled_from(["vibrated", "freefall"]),
       bc=st.one_of(st.none(), st.text(max_size=5), st.sampled_from(["old", "new"])))
def test_config_loader_random_overrides(items, preset, bc):
    r = check_outcome(load_config, preset, items, bc=bc)
    if isinstance(r, RunConfig) and bc in ("old", "new"):
        assert r.bc == bc


def test_config_loader_missing_and_folder(tmp_path):
    assert isinstance(check_outcome(load_config, tmp_path / "nope.toml"), GranflowError)
    assert isinstance(check_outcome(load_config, tmp_path), GranflowError)


# ----------------------------------------------------------------------------- sweep loader

@st.composite
def sweep_toml(draw):
    from granflow.sweep.spec import TOP_KEYS

    lines = []
    if draw(st.integers(0, 9)) > 0:
        lines.append(f"base = {toml_value_text(draw(st.one_of(st.sampled_from(['vibrated', 'freefall']), scalars)))}")
    for k in draw(st.lists(st.sampled_from(["engine", "bc", "scenario", "name"]), max_size=2, unique=True)):
        lines.append(f"{k} = {toml_value_text(draw(st.one_of(st.sampled_from(['continuum', 'dem', 'old']), scalars)))}")
    if draw(st.booleans()):
        lines.append("[set]")
        for k in draw(st.lists(keys, max_size=3, unique=True)):
            lines.append(f"{toml_str(k)} = {toml_value_text(draw(values))}")
    if draw(st.integers(0, 9)) > 0:
        lines.append("[grid]")
        small = st.one_of(st.lists(scalars, max_size=3), values)
        for k in draw(st.lists(keys, max_size=3, unique=True)):
            lines.append(f"{toml_str(k)} = {toml_value_text(draw(small))}")
    assert TOP_KEYS  # the loader's vocabulary exists
    return "\n".join(lines) + "\n"


@SETTINGS
@given(text=sweep_toml(), data=st.data())
def test_sweep_loader_random(text, data):
    from granflow.sweep import SweepSpec, load_sweep

    text = garble(text, data)
    with Scratch() as s:
        p = s.write("s.toml", text)
        r = check_outcome(load_sweep, p)
        if isinstance(r, SweepSpec):
            assert len(r.points) == math.prod(r.shape) >= 1
            assert len({q.name for q in r.points}) == len(r.points)  # one file per point
            assert all("/" not in q.name and not q.name.startswith(".") for q in r.points)
        assert s.snapshot() == ["s.toml"]


@SETTINGS
@given(raw=st.binary(max_size=200))
def test_sweep_loader_random_bytes(raw):
    from granflow.sweep import load_sweep

    with Scratch() as s:
        check_outcome(load_sweep, s.write("s.toml", raw))


# ----------------------------------------------------------------------------- tracks reader

cell = st.one_of(st.integers(-5, 70).map(str), st.floats(-10, 80).map(lambda f: f"{f:.4g}"),
                 st.sampled_from(["", "nan", "inf", "-inf", "1e400", "x", "NaN", "  ", "1,5", '"']),
                 st.text(max_size=4))
COLS = ["frame", "particle", "x", "z", "vx", "vz", "junk"]


@st.composite
def tracks_csv(draw):
    cols = draw(st.lists(st.sampled_from(COLS) | st.text(max_size=4), min_size=0, max_size=7))
    if draw(st.booleans()):
        cols = ["frame", "particle", "x", "z"] + cols
    n = draw(st.integers(0, 8))
    rows = []
    for i in range(n):
        if draw(st.integers(0, 3)) == 0:
            rows.append(",".join(draw(cell) for _ in range(draw(st.integers(0, len(cols) + 2)))))
        else:  # mostly-plausible rows: frame i//2, particle i%2, positions in the cell
            vals = {"frame": str(i // 2), "particle": str(i % 2),
                    "x": f"{draw(st.floats(-1, 60)):.4g}", "z": f"{draw(st.floats(-1, 70)):.4g}"}
            rows.append(",".join(vals.get(c, draw(cell)) if draw(st.integers(0, 5)) else draw(cell)
                                 for c in cols))
    return ",".join(cols) + "\n" + "\n".join(rows) + ("\n" if rows else "")


meta_value = st.one_of(scalars.filter(lambda v: not isinstance(v, dt.date)), st.none(),
                       st.lists(st.integers(), max_size=2))
meta_keys = st.sampled_from(["frame_rate", "diameter", "cell_width", "cell_height", "scenario",
                             "frequency", "gamma", "length_unit", "release_frame", "extra", "seed"])


NUMERIC_META = ("frame_rate", "diameter", "cell_width", "cell_height", "frequency", "gamma",
                "release_frame")
numbers_any = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10, 10 ** 6),
                        st.sampled_from([0, -1, 840.0, 3.175, 55.5, 63.5, 10.0, 1e-300, 1e300]))

#: Known bug (see test_tracks_sidecar_wrong_types below): metadata of the wrong JSON type
#: (a string or list where a number belongs) raises TypeError/ValueError. Until it is fixed,
#: the property test gives the numeric metadata keys numbers (any value, NaN, inf, huge,
#: negative) or null, and the wrong-type cases are pinned by strict xfail tests.
TYPED_SIDECAR = False  # fixed: wrong JSON types are now one-line errors


@st.composite
def sidecar(draw):
    kind = draw(st.sampled_from(["none", "dict", "dict", "dict", "text"]))
    if kind == "none":
        return None
    if kind == "text":
        return draw(st.text(max_size=40))
    d = draw(st.dictionaries(meta_keys, meta_value, max_size=5))
    if TYPED_SIDECAR:
        for k in NUMERIC_META:
            if k in d and d[k] is not None:
                d[k] = draw(numbers_any if k != "release_frame" else st.integers(-5, 10))
    if draw(st.booleans()):
        d.setdefault("scenario", draw(st.sampled_from(["freefall", "vibrated"])))
    return json.dumps(d, allow_nan=True)


@st.composite
def frames_csv(draw):
    if draw(st.booleans()):
        return None
    cols = draw(st.lists(st.sampled_from(["frame", "time", "z_plate", "fz_plate", "x"]), max_size=4))
    n = draw(st.integers(0, 5))
    return ",".join(cols) + "\n" + "\n".join(",".join(draw(cell) for _ in cols) for _ in range(n)) + "\n"


@SETTINGS
@given(tracks=tracks_csv(), meta=sidecar(), frames=frames_csv(), drop=st.booleans(),
       overrides=st.one_of(  # as the CLI gives them: numbers for numbers, text for scenario
           st.dictionaries(st.sampled_from(["frame_rate", "diameter", "frequency", "cell_width"]),
                           numbers_any, max_size=2),
           st.fixed_dictionaries({"scenario": st.sampled_from(["vibrated", "freefall", "x", ""])})))
def test_tracks_reader_random(tracks, meta, frames, drop, overrides):
    from granflow.fields.io import Repeat, load_repeat

    with Scratch() as s:
        p = s.write("t.csv", tracks)
        written = ["t.csv"]
        if meta is not None:
            s.write("t.json", meta)
            written.append("t.json")
        if frames is not None:
            s.write("t.frames.csv", frames)
            written.append("t.frames.csv")
        r = check_outcome(load_repeat, p, drop_bad=drop, **overrides)
        if isinstance(r, Repeat):
            assert len(r.tracks) > 0
            assert r.tracks["frame"].dtype.kind == "i"
        assert s.snapshot() == sorted(written)


@SETTINGS
@given(raw=st.binary(max_size=300), suffix=st.sampled_from([".csv", ".parquet", ".txt"]))
def test_tracks_reader_random_bytes(raw, suffix):
    from granflow.fields.io import load_repeat

    with Scratch() as s:
        check_outcome(load_repeat, s.write("t" + suffix, raw))


# ----------------------------------------------------------------------------- plate trajectory

@st.composite
def trajectory_csv(draw):
    lines = []
    if draw(st.booleans()):
        lines.append(draw(st.sampled_from(["time_s,position_mm", "t;z", "# comment", "time position"])))
    n = draw(st.integers(0, 14))
    t = 0.0
    for _ in range(n):
        k = draw(st.integers(0, 6))
        if k == 0:
            lines.append(draw(st.text(max_size=12)))
        elif k == 1:
            lines.append(f"{draw(cell)},{draw(cell)}")
        else:
            t += draw(st.sampled_from([1e-3, 1e-3, 0.0, -1e-3, 1.19e-3]))
            sep = draw(st.sampled_from([",", ";", " ", "\t", ", "]))
            lines.append(f"{t:.6g}{sep}{draw(st.one_of(st.floats(-5, 5), st.just(math.nan))):.5g}")
    return "\n".join(lines)


@SETTINGS
@given(text=trajectory_csv())
def test_trajectory_reader_random(text):
    import numpy as np

    from granflow.drive import read_trajectory_csv

    with Scratch() as s:
        r = check_outcome(read_trajectory_csv, s.write("traj.csv", text))
        if isinstance(r, tuple):
            t, z = r
            assert t.size == z.size >= 8
            assert np.all(np.diff(t) > 0) and np.all(np.isfinite(z))
        assert s.snapshot() == ["traj.csv"]


@SETTINGS
@given(raw=st.binary(max_size=200))
def test_trajectory_reader_random_bytes(raw):
    from granflow.drive import read_trajectory_csv

    with Scratch() as s:
        check_outcome(read_trajectory_csv, s.write("traj.csv", raw))


def test_trajectory_reader_through_config(tmp_path):
    """A bad trajectory named in a config fails as a one-line error where the drive is built."""
    from granflow.drive import drive_from_config

    bad = tmp_path / "traj.csv"
    bad.write_text("time,position\n0,0\n1,x\n")
    cfg = load_config("vibrated", [f"vibration.trajectory_csv={json.dumps(str(bad))}"])
    e = check_outcome(drive_from_config, cfg)
    assert isinstance(e, GranflowError)


# ----------------------------------------------------------------------------- found bugs, fixed
# Metadata of the wrong JSON type used to raise TypeError/ValueError from fields/io.py.

WRONG_TYPE_SIDECARS = [
    {"frame_rate": []},                                # TypeError  fields/io.py resolve_meta float(v)
    {"frame_rate": "abc"},                             # ValueError fields/io.py resolve_meta float(v)
    {"scenario": "freefall", "frame_rate": "840"},     # TypeError  fields/io.py validate: index / frame_rate
    {"scenario": "freefall", "diameter": "3"},         # TypeError  fields/io.py resolve_meta: float < str
    {"scenario": "vibrated", "frequency": "abc"},      # ValueError fields/io.py resolve_meta float(frequency)
    {"scenario": "freefall", "release_frame": "x"},    # ValueError fields/io.py validate int(release_frame)
]


@pytest.mark.parametrize("meta", WRONG_TYPE_SIDECARS, ids=lambda m: ",".join(f"{k}={v!r}" for k, v in m.items()))
def test_tracks_sidecar_wrong_types(tmp_path, meta):
    from granflow.fields.io import load_repeat

    (tmp_path / "t.csv").write_text("frame,particle,x,z\n0,0,10,10\n1,0,10,11\n")
    (tmp_path / "t.json").write_text(json.dumps(meta))
    try:
        load_repeat(tmp_path / "t.csv")
    except GranflowError as exc:  # works or a one-line error; nothing else escapes
        assert "\n" not in str(exc)


@pytest.mark.parametrize("item", ["\n", "a\nb", "cell.n_balls\n", "x\r=1"])
def test_override_with_line_break_is_one_line(item):
    """Found by the property test above: an override with a line break used to be echoed
    raw (two-line message); GranflowError now escapes control characters."""
    assert isinstance(check_outcome(load_config, "vibrated", [item]), GranflowError)
