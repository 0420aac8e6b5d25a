"""A small sweep end to end, in process: files, combined dataset, resume, plot."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr

from granflow.atomic import labels_as_index
from granflow.errors import GranflowError
from granflow.sweep import parse_sweep, run_sweep
from granflow.sweep.run import combine


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    spec = parse_sweep({"base": "vibrated", "set": {"vibration.cycles": 1},
                        "grid": {"vibration.gamma": [2.0, 3.0], "bc": ["new"]}})
    out = tmp_path_factory.mktemp("sweep") / "out"
    path, ds, counts = run_sweep(spec, out, workers=1, progress=False, echo=lambda s: None)
    return spec, out, path, ds, counts


def test_files_and_combined_dataset(small):
    spec, out, path, ds, counts = small
    assert counts == {"points": 2, "skipped": 0, "ran": 2, "failed": 0}
    assert path == out / "sweep.nc"
    for p in spec.points:
        f = out / "points" / p.file_name
        rec = json.loads(f.with_suffix(".json").read_text())
        assert rec["config_hash"] == p.config_hash and rec["values"] == p.values
        with xr.open_dataset(f, engine="h5netcdf") as run:
            assert run.attrs["config_hash"] == p.config_hash
            assert float(run.attrs["gamma"]) == p.values["vibration.gamma"]
    raw = xr.load_dataset(path, engine="h5netcdf")
    assert list(raw["bc_label"].values) == ["new"] and "bc" not in raw.coords  # a CF label on disk
    back = labels_as_index(raw)
    assert back.attrs["kind"] == "sweep"
    assert back.flight_fraction.dims == ("vibration.gamma", "bc")
    assert list(back["bc"].values) == ["new"]
    np.testing.assert_array_equal(back["vibration.gamma"].values, [2.0, 3.0])
    for v in ("takeoff_phase", "landing_phase", "flight_fraction", "min_a_b", "t50", "t90",
              "solver_wall_seconds", "steps", "point_wall_seconds"):
        assert v in back and "units" in back[v].attrs
    assert np.isfinite(back.flight_fraction.values).all()
    assert np.isnan(back.t50.values).all()  # free-fall figures are undefined for vibrated runs
    assert (back.steps.values > 0).all()
    idx = json.loads((out / "index.json").read_text())
    assert [r["status"] for r in idx["points"]] == ["done", "done"]


def test_sweep_outputs_are_cf_and_strict_json(small, cf_check, strict_json):
    """sweep.nc passes the CF suite (but for the dims named after dotted swept keys, which
    SPEC §10 asks for), its numbers carry units, and index.json and the receipts are strict
    JSON with null for the undefined free-fall figures of vibrated points."""
    import cf_units

    spec, out, path, _, _ = small
    dotted = [("§2.3 Naming Conventions", f"{what} vibration.gamma should begin with")
              for what in ("variable", "dimension")]
    assert cf_check(path, also=dotted) == []
    back = xr.load_dataset(path, engine="h5netcdf")
    assert back["vibration.gamma"].attrs["units"] == "1"
    for v in back.data_vars:
        if back[v].dtype.kind == "f":
            cf_units.Unit(back[v].attrs["units"])
    assert back.min_a_b.attrs["units"] == "1" and "in units of g" in back.min_a_b.attrs["long_name"]
    assert back.t50.attrs["units"] == "s"
    idx = strict_json(out / "index.json")
    assert all(r["summary"]["t50"] is None for r in idx["points"])  # undefined: null, not NaN
    for p in spec.points:
        rec = strict_json((out / "points" / p.file_name).with_suffix(".json"))
        assert rec["summary"]["t90"] is None and rec["summary"]["steps"] > 0


def test_rerun_skips_finished_points(small):
    spec, out, _, ds, _ = small
    _, ds2, counts = run_sweep(spec, out, workers=1, progress=False, echo=lambda s: None)
    assert counts["skipped"] == 2 and counts["ran"] == 0
    for v in ("flight_fraction", "takeoff_phase", "steps"):
        np.testing.assert_array_equal(ds[v].values, ds2[v].values)


def test_plot(small, tmp_path):
    from granflow.plotting import plot_file

    _, _, path, _, _ = small
    pngs = plot_file(path, tmp_path)
    assert len(pngs) == 1 and pngs[0].suffix == ".png" and pngs[0].stat().st_size > 10_000


def test_combine_marks_failed_points_nan():
    spec = parse_sweep({"base": "vibrated", "grid": {"vibration.gamma": [2.0, 3.0]}})
    r = {k: 1.0 for k in ("takeoff_phase", "landing_phase", "flight_fraction", "min_a_b", "t50", "t90",
                          "solver_wall_seconds", "steps", "point_wall_seconds")}
    ds = combine(spec, {(0,): r}, {(1,): "boom"}, None)
    assert list(ds.status.values) == ["done", "failed"]
    assert ds.flight_fraction.values[0] == 1.0 and math.isnan(ds.flight_fraction.values[1])
    assert ds.attrs["n_failed"] == 1


def test_failed_point_is_reported_and_others_kept(tmp_path):
    """A point whose set-up fails on the worker (its plate trajectory file is missing) fails
    alone; the other point is kept and the combined file says which failed."""
    from granflow.drive import half_sine, write_trajectory_csv
    from granflow.units import amplitude_mm

    t = np.arange(0.0, 0.6, 1.0 / 840.0)
    good = tmp_path / "traj.csv"
    write_trajectory_csv(good, t, half_sine(t, amplitude_mm(3.0, 10.0), 10.0))
    spec = parse_sweep({"base": "vibrated", "set": {"vibration.cycles": 1},
                        "grid": {"vibration.trajectory_csv": [str(good), str(tmp_path / "gone.csv")]}})
    with pytest.raises(GranflowError, match=r"1 of 2 sweep point\(s\) failed.*gone.csv") as e:
        run_sweep(spec, tmp_path / "o", workers=1, progress=False, echo=lambda s: None)
    assert "\n" not in str(e.value)
    ds = xr.load_dataset(tmp_path / "o" / "sweep.nc", engine="h5netcdf")
    assert list(ds.status.values) == ["done", "failed"]
    assert np.isfinite(ds.flight_fraction.values[0]) and np.isnan(ds.flight_fraction.values[1])


def test_check_point_rejects_stale_damaged_and_missing(small, tmp_path):
    """What counts as finished: receipt + matching sha256 + opens + matching config hash."""
    import shutil

    from granflow.sweep.run import check_point

    spec, out, _, _, _ = small
    p = spec.points[0]
    src = out / "points" / p.file_name
    f = tmp_path / p.file_name
    shutil.copy(src, f)
    shutil.copy(src.with_suffix(".json"), f.with_suffix(".json"))
    assert check_point(f, p.config_hash, p.cfg) is not None
    assert check_point(f, spec.points[1].config_hash, p.cfg) is None  # another config
    rec = json.loads(f.with_suffix(".json").read_text())
    f.with_suffix(".json").write_text(json.dumps({**rec, "config_hash": "0" * 64}))
    assert check_point(f, p.config_hash, p.cfg) is None  # stale receipt
    f.with_suffix(".json").write_text(json.dumps(rec))
    f.write_bytes(f.read_bytes() + b"\0")
    assert check_point(f, p.config_hash, p.cfg) is None  # one byte more
    f.with_suffix(".json").unlink()
    assert check_point(f, p.config_hash, p.cfg) is None  # no receipt


def test_sweep_file_declares_the_one_cf_version(small):
    from granflow.atomic import CF_CONVENTIONS

    _, _, path, _, _ = small
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert ds.attrs["Conventions"] == CF_CONVENTIONS == "CF-1.10"
