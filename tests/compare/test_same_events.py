"""The same tracks give the same take-off and landing through ``granflow fields`` and
through ``granflow reproduce`` (issue 14): one transient rule, one pipeline, one summary."""

import numpy as np
import pytest
import xarray as xr

from granflow.analysis import EVENTS, summarize
from granflow.config import load_config
from granflow.fields.run import cli_fields
from granflow.fields.synthetic import vibrated_tracks
from granflow.tracks import write_tracks


def test_fields_cli_and_reproduce_give_the_same_events(tmp_path, capsys):
    import granflow.compare.reproduce as rp

    # 6 cycles with a different noise per repeat; the default rule drops 4 (transient_min_cycles)
    paths = []
    for k in range(2):
        tr, fr, meta, _ = vibrated_tracks(n=51, cycles=6, noise=0.01, seed=k)
        paths.append(write_tracks(tmp_path / f"repeat-{k:04d}.parquet", tr, meta, fr))
    cli_fields(paths, tmp_path / "cli.nc")
    assert "cycles dropped per repeat [4, 4]" in capsys.readouterr().out
    via_cli = xr.load_dataset(tmp_path / "cli.nc", engine="h5netcdf")

    plan = rp.Plan.make(tmp_path / "rep", repeats=2, workers=1, progress=False)
    cfg = load_config("vibrated")
    pooled, singles = rp.run_fields(plan, "vibrated", cfg, paths, rp.Stages())
    a, b = summarize(via_cli), rp.particle_summary(pooled, singles, "vibrated", 51, 1.0)
    assert a["takeoff_phase_n"] == 4  # 2 analysed cycles x 2 repeats
    for k in EVENTS + tuple(f"{e}_pooled" for e in EVENTS):
        assert np.isfinite(a[k]), k
        assert b[k] == pytest.approx(a[k], rel=0, abs=1e-12), k
    np.testing.assert_array_equal(via_cli.cycle_in_repeat.values, pooled.cycle_in_repeat.values)
    assert via_cli.attrs["transient_cycles_dropped"] == pooled.attrs["transient_cycles_dropped"] == "[4, 4]"
