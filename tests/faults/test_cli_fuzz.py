"""CLI fuzz harness (hypothesis): the real ``granflow`` entry point on drawn input.

``granflow run`` gets ``--set`` overrides drawn for every config key (walking the schema:
each range's ends and just beyond them, 0, negatives, huge integers, booleans, strings, NaN,
+-inf), on a tiny grid and one short cycle, with small budgets so that a drawn value that
makes the run long is refused by the estimate instead of running. ``granflow fields`` gets
tracks files with degenerate content (empty, one frame, absurd frame numbers, NaN/inf
positions, duplicate rows). Both run in-process through ``granflow.cli.app`` (typer's
CliRunner: the same ``main`` the console script calls). Asserted for every example:

- exit code 0 or 2, and no traceback;
- on 2: exactly one ``granflow: error:`` line, last on stderr, and no file left behind
  (the one exception: a solver failure keeps its checkpoint and says so);
- on 0: a dataset that opens; a run's mass is exact (1e-12) and max nu < nu_c; a fields
  dataset has 0 <= nu <= 1.

Examples per test: 12 in CI (a few seconds each test); ``GRANFLOW_FUZZ_EXAMPLES=500`` for a
deeper search (README, docs/inputs.md).
"""

from __future__ import annotations

import datetime as dt
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from granflow.cli import app
from granflow.config import RunConfig

from faults_helpers import toml_value_text

pytestmark = pytest.mark.timeout(600)

N_EXAMPLES = int(os.environ.get("GRANFLOW_FUZZ_EXAMPLES", "12"))
SETTINGS = settings(max_examples=N_EXAMPLES, deadline=dt.timedelta(seconds=60),
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.function_scoped_fixture])

#: the tiny run every example starts from, and budgets that keep it tiny
TINY = {"vibrated": ["grid.nx=1", "grid.nz=17", "vibration.cycles=1"],
        "freefall": ["grid.nx=1", "grid.nz=17", "freefall.pack_time=0.02", "freefall.ramp_time=0.02",
                     "freefall.fall_time=0.08", "freefall.flux_line_depth=5.0"]}
BUDGET = ["--max-cell-steps", "4e5", "--max-memory", "300", "--max-disk", "100"]


# ----------------------------------------------------------------------------- the schema

def leaves(model=RunConfig, prefix=""):
    """(dotted key, field info) of every leaf of the schema."""
    for name, info in model.model_fields.items():
        ann = info.annotation
        if isinstance(ann, type) and hasattr(ann, "model_fields"):
            yield from leaves(ann, f"{prefix}{name}.")
        else:
            yield f"{prefix}{name}", info


LEAVES = dict(leaves())


def bounds(info):
    lo = hi = None
    for m in info.metadata:
        for a in ("ge", "gt"):
            if getattr(m, a, None) is not None:
                lo = getattr(m, a)
        for a in ("le", "lt"):
            if getattr(m, a, None) is not None:
                hi = getattr(m, a)
    return lo, hi


@st.composite
def value_for(draw, key):
    info = LEAVES[key]
    lo, hi = bounds(info)
    special = [True, False, "abc", "", float("nan"), float("inf"), float("-inf"), -1, 0, -1e300,
               10**30, 2**63, 2**31, 1e-300, 0.5]
    near = []
    for b in (lo, hi):
        if b is not None:
            near += [b, b * (1 + 1e-9) if b else 1e-12, b * (1 - 1e-9) if b else -1e-12, b * 2, b / 2]
            if isinstance(b, int):
                near += [b + 1, b - 1]
    if lo is not None and hi is not None:
        near.append(draw(st.floats(float(lo), float(hi), allow_nan=False)))
        if float(hi) - float(lo) < 1e9 and math.ceil(lo) <= math.floor(hi):
            near.append(draw(st.integers(math.ceil(lo), math.floor(hi))))
    if info.annotation is int or str(info.annotation) == "int":
        near = [int(x) if isinstance(x, float) and math.isfinite(x) else x for x in near]
    literal = getattr(info.annotation, "__args__", None)
    if key in ("bc", "scenario") and literal:
        near += list(literal) * 3
    return draw(st.sampled_from(near + special)) if near else draw(st.sampled_from(special))


@st.composite
def overrides(draw):
    keys = draw(st.lists(st.sampled_from(sorted(LEAVES)), min_size=1, max_size=3, unique=True))
    return [f"{k}={toml_value_text(draw(value_for(k)))}" for k in keys]


# ----------------------------------------------------------------------------- helpers

def files_in(d: Path) -> set[str]:
    return {str(p.relative_to(d)) for p in d.rglob("*")}


def invoke(args):
    res = CliRunner().invoke(app, [str(a) for a in args])
    err = res.stderr or ""
    assert res.exit_code in (0, 2), (
        f"exit {res.exit_code} for {args}\nstderr: {err}\nexception: {res.exception!r}")
    assert "Traceback" not in err and "Traceback" not in res.stdout, err
    if res.exception is not None:
        assert isinstance(res.exception, SystemExit), repr(res.exception)
    return res, err


def assert_refusal(err: str, before: set[str], after: set[str]):
    lines = [ln for ln in err.strip().splitlines() if ln.startswith("granflow: error:")]
    assert len(lines) == 1, err
    assert err.strip().endswith(lines[0]), err
    new = after - before
    if "saved to" in lines[0]:  # a solver failure keeps its last good state, and says so
        new = {f for f in new if not f.endswith(".ckpt.npz")}
    assert not new, f"left behind after a refusal: {new} ({lines[0]})"


def run_case(command: str, args, d: Path, made: str) -> bool:
    """Invoke; on 2 check the refusal and return False; on 0 check that exactly ``made``
    was added to ``d`` (no lock, no checkpoint, no temp file left) and return True."""
    before = files_in(d)
    res, err = invoke(args)
    after = files_in(d)
    event(f"{command} exit {res.exit_code}")
    if res.exit_code == 2:
        assert_refusal(err, before, after)
        return False
    assert after - before == {made}, after - before
    return True


# ----------------------------------------------------------------------------- run

@SETTINGS
@given(scenario=st.sampled_from(["vibrated", "freefall"]), sets=overrides())
def test_run_fuzz(scenario, sets):
    import xarray as xr

    with tempfile.TemporaryDirectory(prefix="granflow-fuzz-") as td:
        d = Path(td)
        out = d / "out.nc"
        args = ["run", scenario, "--quiet", "--out", out, *BUDGET]
        for s in TINY[scenario] + sets:
            args += ["--set", s]
        if not run_case("run", args, d, "out.nc"):
            return
        with xr.open_dataset(out, engine="h5netcdf") as ds:
            cfg = json.loads(ds.attrs["config_json"])
            mass = ds["mass"].values
            assert np.all(np.abs(mass - 1.0) < 1e-12), float(np.abs(mass - 1).max())
            nu_max = float(ds["nu"].max())
            assert nu_max < cfg["material"]["nu_c"], (nu_max, sets)
            assert np.isfinite(ds["nu"].values).all()


# ----------------------------------------------------------------------------- fields

META = {"frame_rate": 840.0, "diameter": 3.175, "cell_width": 55.5625, "cell_height": 63.5,
        "frequency": 10.0}
frame_numbers = st.one_of(st.integers(0, 6), st.sampled_from([-1, 10**6, 10**15, -10**15, 2**53, 2**62]))
position = st.one_of(st.floats(0.0, 55.0), st.sampled_from([float("nan"), float("inf"), -float("inf"),
                                                           -1.0, 1e300, 0.0, 55.5625]))


@st.composite
def tracks_table(draw):
    n = draw(st.sampled_from([0, 1, 2, 4, 8, 12]))
    rows = []
    for i in range(n):
        plausible = draw(st.integers(0, 3)) > 0
        rows.append({"frame": i // 2 if plausible else draw(frame_numbers),
                     "particle": i % 2 if plausible else draw(st.integers(-2, 3)),
                     "x": 10.0 + 20.0 * (i % 2) if plausible else draw(position),
                     "z": 20.0 if plausible else draw(st.one_of(st.floats(0.0, 63.0), position))})
    if rows and draw(st.booleans()):  # duplicate rows
        rows += rows[: draw(st.integers(1, len(rows)))]
    return pd.DataFrame(rows, columns=["frame", "particle", "x", "z"]).astype(
        {"frame": "int64", "particle": "int64", "x": float, "z": float})


option_value = st.sampled_from(["0", "-1", "1e-12", "1e-300", "1e300", "nan", "inf", "2", "40",
                                "100000000", "x", "0.005", "3.175", "840"])
options = st.lists(st.tuples(st.sampled_from(["--time-bin", "--phase-bins", "--frame-rate", "--diameter",
                                              "--cell-width", "--cell-height", "--frequency",
                                              "--workers", "--scenario"]), option_value),
                   max_size=2)


@SETTINGS
@given(tracks=tracks_table(), scenario=st.sampled_from(["vibrated", "freefall"]),
       with_plate=st.booleans(), drop=st.booleans(), suffix=st.sampled_from([".parquet", ".csv"]),
       opts=options)
def test_fields_fuzz(tracks, scenario, with_plate, drop, suffix, opts):
    import xarray as xr

    from granflow.tracks import TracksMeta, write_tracks

    with tempfile.TemporaryDirectory(prefix="granflow-fuzz-") as td:
        d = Path(td)
        frames = None
        if with_plate and len(tracks):
            uf = np.unique(tracks["frame"].to_numpy())
            frames = pd.DataFrame({"frame": uf, "z_plate": np.zeros(len(uf))})
        write_tracks(d / f"repeat-0000{suffix}", tracks, TracksMeta(scenario=scenario, **META), frames)
        out = d / "fields.nc"
        # the README's glob: the side files match it too
        args = ["fields", *sorted(map(str, d.glob(f"repeat-*{suffix}"))), "--out", out]
        if drop:
            args.append("--drop-bad")
        for flag, v in opts:
            args += [flag, v]
        if not run_case("fields", args, d, "fields.nc"):
            return
        with xr.open_dataset(out, engine="h5netcdf") as ds:
            nu = ds["nu"].values
            ok = nu[np.isfinite(nu)]
            assert ok.size and ok.min() >= 0.0 and ok.max() <= 1.0
