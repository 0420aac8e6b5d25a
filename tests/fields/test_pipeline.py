import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from granflow.errors import InputError
from granflow.fields import Settings, compute_fields, fields_from_repeats, validate
from granflow.fields.average import phase_bin, phase_bin_centres, bin_mean, safe_divide
from granflow.fields.kinematics import track_velocities
from granflow.tracks import write_tracks

D = 3.175


def n_balls(ds):
    return float((ds.nu * ds.attrs["cell_width_mm"]).integrate("z") .mean()) / (math.pi * D**2 / 4)


def test_freefall_dataset_contract_and_physics(freefall):
    tr, fr, meta = freefall
    ds = fields_from_repeats([validate(tr, fr, meta)])
    for name in list(ds.data_vars) + list(ds.coords):
        assert "units" in ds[name].attrs, name
    assert ds.attrs["frame"] == "lab" and ds.attrs["source"] == "particles"
    assert ds.attrs["scenario"] == "freefall" and ds.attrs["n_repeats"] == 1
    assert ds.attrs["Conventions"] == "CF-1.10"  # the one CF version (granflow.atomic.CF_CONVENTIONS)
    assert ds.nu.dims == ("time", "z") and ds.time.attrs["units"] == "s"
    assert abs(float(ds.time[np.argmin(np.abs(ds.time.values))])) < 1e-12  # t = 0 at release
    prof = (ds.nu * ds.attrs["cell_width_mm"]).integrate("z") / (math.pi * D**2 / 4)
    assert np.all(np.abs(prof.values / 117 - 1) < 5e-3)
    t = ds.time.values
    assert np.allclose(ds.a_b_cm.values[t < -0.004], -1.0, atol=1e-6)  # held by the plunger
    assert np.all(np.abs(ds.a_b_cm.values[t > 0.004]) < 1e-6)  # free flight: a_b = 0
    # flux: every ball whose centre passed the line is counted once, downward positive
    z_line = ds.attrs["flux_line_z"]
    zf = tr[tr.frame == tr.frame.max()].sort_values("particle").z.to_numpy()
    z0 = tr[tr.frame == 0].sort_values("particle").z.to_numpy()
    crossed = int(np.sum((zf < z_line) & (z0 >= z_line)))
    assert crossed > 0
    dt = 1 / meta.frame_rate
    assert abs(float(ds.flux.sum()) * dt - crossed) < 1e-9
    assert float(ds.flux.min()) >= 0


def test_vibrated_boundary_frame_and_events(vibrated):
    tr, fr, meta, truth = vibrated
    ds = fields_from_repeats([validate(tr, fr, meta)], Settings(phase_bins=20, transient_min_cycles=0))
    assert ds.attrs["frame"] == "boundary"
    assert np.all((ds.phase >= 0) & (ds.phase < 1)) and ds.sizes["time"] == 20
    assert np.allclose(ds.time.values, ds.phase.values / meta.frequency)
    assert "z_plate" in ds and "a_b" in ds
    assert float(ds.z_plate.max()) > 5.0
    prof = (ds.nu * ds.attrs["cell_width_mm"]).integrate("z") / (math.pi * D**2 / 4)
    assert np.all(np.abs(prof.values / 85 - 1) < 5e-3)
    # while the layer sits on the plate, the bottom row is at z = D/2 in the plate frame
    first = ds.nu.isel(time=ds.sizes["time"] // 2 + 1)  # mid-flight: gap under the layer
    assert float(ds.nu.isel(time=0).sel(z=slice(0, 0.5 * D)).mean()) > 0.3
    assert float(first.sel(z=slice(0, 0.5 * D)).mean()) < 0.05
    assert np.isfinite(ds.takeoff_phase.values[0])
    assert abs(float(ds.takeoff_phase[0]) - float(truth.takeoff_phase[0])) < 0.03
    assert abs(float(ds.landing_phase[0]) - float(truth.landing_phase[0])) < 0.04


def test_phase_binning_recovers_periodic_signal():
    f, nb = 10.0, 25
    t = np.arange(0, 30 / f, 1 / 840.0)
    sig = lambda ph: np.sin(2 * np.pi * ph) + 0.3 * np.cos(6 * np.pi * ph)
    y = sig(np.mod(t * f, 1)) + np.random.default_rng(0).normal(0, 0.05, t.size)
    s, c = bin_mean(phase_bin(t, f, nb), y, nb)
    ph, tb = phase_bin_centres(nb, f)
    assert np.all(c > 0)
    # bin means of a smooth signal = its bin average (exact: of the sampled values)
    assert np.max(np.abs(safe_divide(s, c) - sig(ph))) < 0.05
    assert np.allclose(tb, ph / f)


def test_velocities_central_and_one_sided():
    tr = pd.DataFrame({"frame": [0, 1, 2, 3], "particle": 0, "x": [0.0, 1.0, 4.0, 9.0], "z": 5.0})
    tof = pd.Series([0.0, 0.1, 0.2, 0.3], index=[0, 1, 2, 3])
    v = track_velocities(tr, tof)
    assert np.allclose(v.vx, [10.0, 20.0, 40.0, 50.0]) and np.allclose(v.vz, 0.0)


# ---------------------------------------------------------------- bad inputs


def _good(vibrated):
    tr, fr, meta, _ = vibrated
    return tr.copy(), fr.copy(), meta


def test_missing_column(vibrated):
    tr, fr, meta = _good(vibrated)
    with pytest.raises(InputError, match="missing column 'z'"):
        validate(tr.drop(columns="z"), fr, meta)


def test_nan_and_outside_positions(vibrated):
    tr, fr, meta = _good(vibrated)
    tr.loc[3, "x"] = np.nan
    with pytest.raises(InputError, match="NaN in column 'x'"):
        validate(tr, fr, meta)
    tr.loc[3, "x"] = 1e3
    with pytest.raises(InputError, match=r"x outside the cell, e.g. x = 1000 mm \(allowed: 0 to 55.56"):
        validate(tr, fr, meta)
    rep = validate(tr, fr, meta, drop_bad=True)
    assert rep.dropped == {"x outside the cell": 1} and len(rep.tracks) == len(tr) - 1


def test_vibrated_needs_plate(vibrated):
    tr, fr, meta = _good(vibrated)
    with pytest.raises(InputError, match="z_plate"):
        validate(tr, fr.drop(columns="z_plate"), meta)
    fr.loc[7, "z_plate"] = np.nan
    with pytest.raises(InputError, match="1 frame\\(s\\) without plate position z_plate, e.g. frame 7"):
        validate(tr, fr, meta)
    rep = validate(tr, fr, meta, drop_bad=True)
    assert rep.dropped == {"frame without z_plate": 85} and 7 not in rep.frames.index


def test_units_in_diameters(freefall, tmp_path):
    tr, fr, meta = freefall
    trd = tr.assign(x=tr.x / D, z=tr.z / D)
    from dataclasses import replace
    a = validate(trd, fr, replace(meta, length_unit="D"))
    assert np.allclose(a.tracks.z.to_numpy(), tr.sort_values(["frame", "particle"]).z.to_numpy())


def test_cli_error_is_one_line_exit_2(vibrated, tmp_path):
    tr, fr, meta = _good(vibrated)
    tr.loc[0, "z"] = -4.0
    p = write_tracks(tmp_path / "bad.parquet", tr, meta, fr)
    r = subprocess.run([sys.executable, "-m", "granflow.cli", "fields", str(p), "--out",
                        str(tmp_path / "o.nc")], capture_output=True, text=True)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr and "z outside the cell" in lines[0]
    r = subprocess.run([sys.executable, "-m", "granflow.cli", "fields", str(tmp_path / "nope.parquet")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "not found" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_repeats_combine_and_file_written(vibrated, tmp_path):
    tr, fr, meta = _good(vibrated)
    paths = [write_tracks(tmp_path / f"r{k}.parquet", tr, meta, fr) for k in range(2)]
    out = tmp_path / "f.nc"
    ds = compute_fields(paths, Settings(phase_bins=10, transient_min_cycles=0), workers=2, out=out)
    back = xr.open_dataset(out, engine="h5netcdf")
    assert back.attrs["n_repeats"] == 2 and back.sizes["time"] == 10
    assert np.allclose(back.nu.values, ds.nu.values, equal_nan=True)
    one = fields_from_repeats([validate(tr, fr, meta)], Settings(phase_bins=10, transient_min_cycles=0))
    assert np.allclose(one.nu.values, ds.nu.values, equal_nan=True)  # identical repeats: same mean
    assert int(back.n_samples.sum()) == 2 * len(fr)
