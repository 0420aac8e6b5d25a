import numpy as np
import pytest

from granflow.errors import InputError
from granflow.fields.camera import Calibration, match_error, render_frames, track_frames
from granflow.fields.synthetic import freefall_tracks
from granflow.tracks import read_tracks

D = 3.175


def _truth(n_frames=12, seed=1):
    tr, _, _ = freefall_tracks(n=117, t_before=0.0, t_after=(n_frames - 1) / 840.0)
    rng = np.random.default_rng(seed)
    tr = tr.copy()
    tr[["x", "z"]] += rng.uniform(-0.15, 0.15, (len(tr), 2))  # random subpixel offsets
    tr["z"] -= 10.0
    return tr


def test_calibration_roundtrip_and_parse(tmp_path):
    cal = Calibration.for_cell()
    c, r = cal.to_pixel([1.0, 20.0], [3.0, 50.0])
    x, z = cal.to_lab(c, r)
    assert np.allclose(x, [1.0, 20.0]) and np.allclose(z, [3.0, 50.0])
    assert r[1] < r[0]  # z up = rows up
    p = tmp_path / "cal.json"
    p.write_text(cal.to_json())
    assert Calibration.parse(str(p)) == cal
    assert Calibration.parse("mm_per_pixel=0.1,origin_col=2,origin_row=300").origin_row == 300
    with pytest.raises(InputError, match="mm_per_pixel"):
        Calibration.parse("mm_per_pixel=-1,origin_col=0,origin_row=0")


def test_tracking_accuracy_within_0p2_percent_of_D(tmp_path):
    tr = _truth()
    cal = Calibration.for_cell()
    imgs = render_frames(tr, cal, (416, 366), D, seed=2)
    assert imgs.dtype == np.uint8 and imgs.max() < 255  # not saturated
    found = track_frames(imgs, cal, D, out=tmp_path / "t.parquet")
    err = match_error(tr, found, 0.5 * D)
    assert np.all(np.isfinite(err))  # every ball found
    rms = np.sqrt(np.mean(err**2)) / D
    assert rms <= 0.002, f"rms {rms * 100:.3f} % of D"
    assert found["particle"].nunique() == 117  # linked: one track per ball
    back, _, meta = read_tracks(tmp_path / "t.parquet")
    assert len(back) == len(found) and meta.diameter == D
