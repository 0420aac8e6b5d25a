"""engine = "dem": particle points (LAMMPS) through the same sweep machinery."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from granflow.errors import GranflowError
from granflow.sweep import parse_sweep, run_sweep


SWEEP = {"base": "vibrated", "engine": "dem", "repeats": 2,
         # one cycle: none dropped as transient (the default drops 4, issue 12)
         "set": {"cell.n_balls": 34, "dem.settle_time": 0.05, "dem.cycles": 1,
                 "analysis.transient_min_cycles": 0},
         "grid": {"vibration.gamma": [2.5, 3.5]}}


@pytest.mark.dem
@pytest.mark.slow
def test_dem_sweep_points_repeats_and_resume(tmp_path):
    spec = parse_sweep(SWEEP)
    out = tmp_path / "out"
    _, ds, counts = run_sweep(spec, out, workers=2, progress=False, echo=lambda s: None)
    assert counts["ran"] == 2 and (ds.status.values == "done").all()
    assert ds.attrs["engine"] == "dem" and ds.attrs["repeats"] == 2
    assert np.isfinite(ds.min_a_b.values).all()
    p = spec.points[1]
    f = out / "points" / p.file_name
    tdir = out / "points" / f"{p.name}.tracks-{p.config_hash[:16]}"
    assert sorted(x.name for x in tdir.glob("repeat-[0-9][0-9][0-9][0-9].parquet")) == ["repeat-0000.parquet", "repeat-0001.parquet"]
    with xr.open_dataset(f, engine="h5netcdf") as run:
        assert run.attrs["source"] == "particles" and run.attrs["sweep_resumed"] == 0
    # the point's file is lost but its repeats are not: recomputed from the kept repeats
    f.unlink()
    _, ds2, counts = run_sweep(spec, out, workers=1, progress=False, echo=lambda s: None)
    assert counts == {"points": 2, "skipped": 1, "ran": 1, "failed": 0}
    with xr.open_dataset(f, engine="h5netcdf") as run:
        assert run.attrs["sweep_resumed"] == 1
    np.testing.assert_array_equal(ds.flight_fraction.values, ds2.flight_fraction.values)
    np.testing.assert_array_equal(ds.min_a_b.values, ds2.min_a_b.values)


def test_repeats_only_with_dem():  # pure parsing: fast set
    with pytest.raises(GranflowError, match="only to engine"):
        parse_sweep({**SWEEP, "engine": "continuum"})
    with pytest.raises(GranflowError, match="repeats = 0"):
        parse_sweep({**SWEEP, "repeats": 0})
    a = parse_sweep(SWEEP).points[0].config_hash
    b = parse_sweep({**SWEEP, "repeats": 3}).points[0].config_hash
    assert a != b
    assert json.dumps(SWEEP)  # the dict above is plain TOML-able data
