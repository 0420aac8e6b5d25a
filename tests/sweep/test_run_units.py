"""The sweep driver's bookkeeping without a cluster: what counts as a finished point (receipt,
sha256, config hash), the receipt summary, the combined dataset, the index, units, paths and
one-line OS errors. Reference values by hand (a freefall record with a constant flux)."""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from granflow.atomic import write_netcdf
from granflow.config import load_config
from granflow.errors import GranflowError
from granflow.sweep import parse_sweep
from granflow.sweep.run import (
    SUMMARY_KEYS, _check_out_dir, _default_out, _flat_index, _key_unit, _num, _os_text,
    _summary_of, _worker_env, _write_index, check_point, combine,
)

HASH = "c" * 64


def _freefall(tmp_path, config_hash=HASH):
    """A freefall point file: 10 balls/s through the line for 5 balls -> t50 = 0.25 s,
    t90 = 0.45 s; a_b dips to -0.5 g at t = 0.3 s; solver cost in the attributes."""
    t = np.arange(0, 101) * 0.01
    a = np.where(np.isclose(t, 0.3), -0.5, 0.2)
    ds = xr.Dataset({"a_b": ("time", a), "flux": ("time", np.full(t.size, 10.0))},
                    coords={"time": t},
                    attrs={"scenario": "freefall", "config_hash": config_hash,
                           "solver_wall_seconds": 1.5, "steps": 300})
    p = tmp_path / "p.nc"
    write_netcdf(ds, p)
    sha = hashlib.sha256(p.read_bytes()).hexdigest()
    p.with_suffix(".json").write_text(json.dumps(
        {"config_hash": config_hash, "sha256": sha, "summary": {"point_wall_seconds": 2.5}}))
    return p, ds


CFG = load_config("freefall", ["cell.n_balls=5"])


def test_summary_of_a_point_by_hand(tmp_path):
    _, ds = _freefall(tmp_path)
    s = _summary_of(ds, CFG)
    assert set(s) == set(SUMMARY_KEYS) | {"solver_wall_seconds", "steps"}
    assert s["t50"] == pytest.approx(0.25, abs=1e-12) and s["t90"] == pytest.approx(0.45, abs=1e-12)
    assert s["min_a_b"] == -0.5 and s["solver_wall_seconds"] == 1.5 and s["steps"] == 300.0
    assert math.isnan(s["takeoff_phase"])
    bare = _summary_of(ds.drop_attrs(), CFG)  # no cost attributes -> NaN
    assert math.isnan(bare["solver_wall_seconds"]) and math.isnan(bare["steps"])


def test_check_point_accepts_a_finished_point_and_rejects_the_rest(tmp_path):
    p, _ = _freefall(tmp_path)
    s = check_point(p, HASH, CFG)
    assert s is not None and s["t50"] == pytest.approx(0.25, abs=1e-12)
    assert s["point_wall_seconds"] == 2.5 and s["steps"] == 300.0
    assert check_point(p, "d" * 64, CFG) is None  # another configuration
    rec = json.loads(p.with_suffix(".json").read_text())
    p.with_suffix(".json").write_text(json.dumps({**rec, "summary": None}))
    assert math.isnan(check_point(p, HASH, CFG)["point_wall_seconds"])  # receipt without it
    p.with_suffix(".json").write_text(json.dumps({**rec, "sha256": "0" * 64}))
    assert check_point(p, HASH, CFG) is None  # the file is not the one the receipt names
    p.with_suffix(".json").write_text("{not json")
    assert check_point(p, HASH, CFG) is None
    p.with_suffix(".json").unlink()
    assert check_point(p, HASH, CFG) is None  # no receipt
    assert check_point(tmp_path / "none.nc", HASH, CFG) is None


def test_check_point_needs_the_config_hash_inside_the_file(tmp_path):
    # receipt and sha256 agree, but the file itself was written for another configuration
    p, _ = _freefall(tmp_path, config_hash="e" * 64)
    rec = json.loads(p.with_suffix(".json").read_text())
    p.with_suffix(".json").write_text(json.dumps({**rec, "config_hash": HASH}))
    assert check_point(p, HASH, CFG) is None


def test_num_reads_null_as_nan():
    assert math.isnan(_num(None)) and _num(3) == 3.0 and isinstance(_num(3), float)


def _spec():
    return parse_sweep({"base": "vibrated", "grid": {"vibration.gamma": [2.0, 3.0, 4.0],
                                                      "bc": ["old", "new"],
                                                      "cell.n_balls": [51]}})


def test_combine_places_each_point_and_labels_the_axes():
    spec = _spec()
    r = {k: 0.5 for k in SUMMARY_KEYS}
    r.update(solver_wall_seconds=7.0, steps=11.0)  # no point_wall_seconds: an older receipt
    ds = combine(spec, {(2, 1, 0): r}, {(0, 0, 0): "boom"}, None)
    assert ds.flight_fraction.dims == ("vibration.gamma", "bc", "cell.n_balls")
    assert ds.flight_fraction.values[2, 1, 0] == 0.5 and ds.steps.values[2, 1, 0] == 11.0
    assert math.isnan(ds.point_wall_seconds.values[2, 1, 0])
    assert np.isnan(ds.flight_fraction.values[:2]).all()
    assert ds.status.values[2, 1, 0] == "done" and ds.status.values[0, 0, 0] == "failed"
    assert ds.status.values[1, 0, 0] == "failed"  # neither result nor error: not done
    assert ds.point_file.values[0, 1, 0] == "points/vibration.gamma=2.0,bc=new,cell.n_balls=51.nc"
    assert ds["vibration.gamma"].dtype == np.float64 and list(ds["vibration.gamma"].values) == [2, 3, 4]
    assert ds["cell.n_balls"].dtype == np.int64
    assert list(ds.bc.values) == ["old", "new"] and "units" not in ds.bc.attrs
    assert ds["vibration.gamma"].attrs["long_name"] == "swept config key vibration.gamma"
    assert "in units of g" in ds.min_a_b.attrs["long_name"] and ds.t50.attrs["units"] == "s"
    assert ds.min_a_b.attrs["in_units_of"] == "9.81 m s-2"  # the base config's g
    a = ds.attrs
    assert a["kind"] == "sweep" and a["n_points"] == 6 and a["n_failed"] == 1
    assert json.loads(a["errors"]) == {"0,0,0": "boom"}
    assert json.loads(a["swept_keys"]) == ["vibration.gamma", "bc", "cell.n_balls"]
    assert a["engine"] == "continuum" and a["repeats"] == 1 and a["scenario"] == "vibrated"
    assert a["frequency"] == 10.0


def test_index_rows_and_flat_index(tmp_path):
    spec = _spec()
    assert _flat_index(spec, (0, 0, 0)) == 0 and _flat_index(spec, (2, 1, 0)) == 5
    assert _flat_index(spec, (1, 0, 0)) == 2
    _write_index(tmp_path, spec, {(0, 1, 0): {"t50": 1.0}}, {(1, 0, 0): "boom"})
    ix = json.loads((tmp_path / "index.json").read_text())
    assert ix["dims"] == ["vibration.gamma", "bc", "cell.n_balls"] and ix["engine"] == "continuum"
    assert ix["grid"] == {"vibration.gamma": [2.0, 3.0, 4.0], "bc": ["old", "new"],
                          "cell.n_balls": [51]}
    rows = ix["points"]
    assert [r["status"] for r in rows] == ["pending", "done", "failed", "pending", "pending", "pending"]
    assert rows[1]["summary"] == {"t50": 1.0} and rows[1]["error"] is None
    assert rows[2]["error"] == "boom" and rows[2]["summary"] is None
    assert rows[2]["values"] == {"vibration.gamma": 3.0, "bc": "old", "cell.n_balls": 51}
    assert rows[2]["file"] == "points/vibration.gamma=3.0,bc=old,cell.n_balls=51.nc"
    assert rows[2]["config_hash"] == spec.points[2].config_hash


def test_units_of_swept_keys_come_from_the_schema():
    assert _key_unit("vibration.frequency") == "Hz"
    assert _key_unit("cell.g") == "m/s^2"
    assert _key_unit("vibration.gamma") == "1"
    assert _key_unit("vibration.trajectory_csv") == "path"
    assert _key_unit("bc") == "1"  # a label
    assert _key_unit("vibration.nope") == "1" and _key_unit("nope.x") == "1"


def test_default_output_folder_is_the_sweep_file_stem(tmp_path):
    spec = _spec()
    assert _default_out(spec) == Path("sweep")
    spec.path = tmp_path / "gamma-scan.toml"
    assert _default_out(spec) == Path("gamma-scan")


def test_unwritable_output_folder_is_one_line(tmp_path):
    f = tmp_path / "a-file"
    f.write_text("x")
    with pytest.raises(GranflowError) as e:
        _check_out_dir(f / "out")
    assert str(e.value) == f"cannot write sweep output folder '{f / 'out'}': Not a directory"


def test_os_errors_are_one_line_naming_the_file():
    p = Path("/x/points/a.nc")
    assert _os_text(OSError(28, "No space left on device", "/x/f"), p) == \
        "no space left on device writing '/x/f'"
    assert _os_text(OSError("HDF5 error, errno = 28, more"), p) == \
        "no space left on device writing '/x/points/a.nc'"
    assert _os_text(OSError("disk: No space left"), p) == \
        "no space left on device writing '/x/points/a.nc'"
    assert _os_text(OSError(13, "Permission denied"), p) == "Permission denied writing '/x/points/a.nc'"
    assert _os_text(OSError("first line\nsecond"), p) == "first line writing '/x/points/a.nc'"
    assert _os_text(OSError(), p) == "OSError writing '/x/points/a.nc'"


def test_workers_get_one_thread_and_the_parents_numba_cache(monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    env = _worker_env()
    assert env == {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                   "NUMBA_NUM_THREADS": "1"}
    monkeypatch.setenv("NUMBA_CACHE_DIR", "/tmp/nb")
    assert _worker_env()["NUMBA_CACHE_DIR"] == "/tmp/nb"


def test_combined_file_metadata_by_hand():
    spec = parse_sweep({"base": "vibrated", "set": {"cell.g": 9.5, "cell.diameter_mm": 4.0},
                        "grid": {"vibration.gamma": [2.0, 3.0], "bc": ["old", "new"],
                                 "cell.width": [20.0]}})
    ds = combine(spec, {}, {(1, 0, 0): "boom"}, None)
    a = ds.attrs
    assert a["title"] == "granflow parameter sweep: per-point summaries" and a["base"] == "vibrated"
    assert a["fixed"] == '{"cell.diameter_mm": 4.0, "cell.g": 9.5}'
    assert a["grid"] == '{"vibration.gamma": [2.0, 3.0], "bc": ["old", "new"], "cell.width": [20.0]}'
    assert a["errors"] == '{"1,0,0": "boom"}'
    assert json.loads(a["base_config"])["cell"]["g"] == 9.5
    assert a["history"] == "granflow 0.1.0: sweep of 4 point(s)" and a["granflow_version"] == "0.1.0"
    assert a["Conventions"] == "CF-1.10"
    assert ds.status.attrs == {"long_name": "done or failed"}
    assert ds.point_file.attrs == {"long_name": "point file, relative to the sweep folder"}
    assert ds.bc.attrs == {"long_name": "swept config key bc"}
    # reduced units carry the base config's g and D (9.5 m/s^2, 4 mm)
    assert ds["cell.width"].attrs["in_units_of"] == "4 mm"
    assert ds.min_a_b.attrs["in_units_of"] == "9.5 m s-2"
    assert ds.flight_fraction.attrs["long_name"] == \
        "fraction of the cycle in flight (NaN if the wall never released)"


def test_out_dir_check_makes_the_points_folder_and_units_of_deeper_keys(tmp_path):
    _check_out_dir(tmp_path / "o")
    assert (tmp_path / "o" / "points").is_dir()
    assert _key_unit("vibration.gamma.x") == "1"  # below a plain field: no unit
    assert _os_text(OSError(28, "quota", "/x/f"), Path("/p")) == "no space left on device writing '/x/f'"
