"""``granflow fields`` flags take effect (issue 13): each flag changes the output the way
it says, compared with the run without it."""

import subprocess
import sys

import numpy as np
import xarray as xr

from granflow.fields.synthetic import freefall_tracks, vibrated_tracks
from granflow.tracks import write_tracks


def _fields(tmp_path, name, track_file, *flags):
    out = tmp_path / f"{name}.nc"
    r = subprocess.run([sys.executable, "-m", "granflow.cli", "fields", str(track_file), "--out", str(out), *flags],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        return ds.load()


def test_freefall_flags(tmp_path):
    tr, fr, meta = freefall_tracks(n=34, t_before=0.0, t_after=11 / 840.0)  # 12 frames
    p = write_tracks(tmp_path / "ff.parquet", tr, meta, fr)
    base = _fields(tmp_path, "base", p)
    assert base.sizes["time"] == 12 and "nu2d" not in base
    flagged = _fields(tmp_path, "flags", p, "--time-bin", "0.0047619", "--keep-2d")
    # bins of 4 frames centred on 0, 4, 8, 12 frames: frames 0-1 | 2-5 | 6-9 | 10-11 -> 4 bins
    assert flagged.sizes["time"] == 4 and list(flagged.n_samples.values) == [2, 4, 4, 2]
    assert flagged.attrs["time_bin"] == 0.0047619
    assert np.allclose(np.diff(flagged.time.values), 0.0047619)
    assert flagged.nu2d.dims == ("time", "z", "x")
    # --frame-rate sets the default bin (one frame): 1/420 s bins hold two 840 Hz frames
    slow = _fields(tmp_path, "slow", p, "--frame-rate", "420")
    assert slow.attrs["frame_rate"] == 420.0 and np.isclose(slow.attrs["time_bin"], 1 / 420.0)
    assert slow.sizes["time"] == 7 and np.isclose(slow.time.values[-1], 6 / 420.0)


def test_vibrated_flags(tmp_path):
    tr, fr, meta, _ = vibrated_tracks(n=34, cycles=6)  # 4 transient cycles are dropped
    p = write_tracks(tmp_path / "vib.parquet", tr, meta, fr)
    base = _fields(tmp_path, "base", p)
    assert base.sizes["time"] == 40 and base.attrs["frequency"] == meta.frequency
    flagged = _fields(tmp_path, "flags", p, "--phase-bins", "8", "--frequency", str(2 * meta.frequency))
    assert flagged.sizes["time"] == 8 and flagged.attrs["phase_bins"] == 8
    assert flagged.attrs["frequency"] == 2 * meta.frequency
    assert np.allclose(flagged.time.values, (np.arange(8) + 0.5) / 8 / (2 * meta.frequency))
