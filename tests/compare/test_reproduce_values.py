"""End to end, the numbers: ``granflow reproduce --quick`` (the session's quick_run, shared
with test_reproduce_e2e) gives values that follow from physics, not only keys (issue 13)."""

import json
import math

import numpy as np
import pandas as pd
import pytest
import xarray as xr


def _open(p):
    with xr.open_dataset(p, engine="h5netcdf") as ds:
        return ds.load()


@pytest.mark.dem
def test_quick_run_numbers(quick_run):
    out, _ = quick_run
    s = json.loads((out / "summary.json").read_text(), parse_constant=float)

    # particles: the flux through the line integrates to the net number of balls that went
    # below it, counted directly from the tracks (mean over repeats), within half a ball
    f = _open(out / "fields" / "freefall.nc")
    z_line = f.attrs["flux_line_z"]
    net = []
    for p in sorted((out / "dem" / "freefall").glob("repeat-????.parquet")):
        tr = pd.read_parquet(p)
        first, last = tr[tr.frame == tr.frame.min()], tr[tr.frame == tr.frame.max()]
        net.append(int((last.z < z_line).sum()) - int((first.z < z_line).sum()))
    n = f.attrs["n_particles"]
    assert len(net) == 2 and min(net) > 0.9 * n  # the quick fall passes 90 % of the layer
    assert np.nansum(f.flux.values) * f.attrs["time_bin"] == pytest.approx(np.mean(net), abs=0.5)

    # continuum: the flux integrates to at most N balls and reaches 90 % (t90 is finite)
    for bc in ("new", "old"):
        c = _open(out / "continuum" / f"freefall-{bc}.nc")
        t = c.time.values
        after = t >= 0
        total = float(np.sum(0.5 * (c.flux.values[after][1:] + c.flux.values[after][:-1]) * np.diff(t[after])))
        assert 0.9 * n <= total <= n * (1 + 1e-6), (bc, total)
        assert math.isfinite(s[bc]["freefall"]["t90"])

    # the old wall holds the layer in tension in both experiments
    assert s["old"]["freefall"]["min_a_b"] < -0.05
    assert s["old"]["vibrated"]["min_a_b"] < -0.05
    # the new wall never pulls and releases: a flight with take-off before landing
    for scen in ("freefall", "vibrated"):
        assert s["new"][scen]["min_a_b"] >= -1e-3, scen
    v = s["new"]["vibrated"]
    assert 0.0 <= v["takeoff_phase"] < v["landing_phase"] and v["flight_fraction"] > 0.1
    assert v["flight_fraction"] == pytest.approx(v["landing_phase"] - v["takeoff_phase"], abs=1e-9)
    # the particles' free fall passes the line in order, and the old condition lags the new
    e = s["experiment"]["freefall"]
    assert 0 < e["t50"] < e["t90"]
    assert s["old"]["freefall"]["t90"] > s["new"]["freefall"]["t90"]
