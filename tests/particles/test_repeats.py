"""Seeds, determinism, output format, resume, and user errors of ``granflow dem``."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from granflow.config import ConfigError, load_config
from granflow.errors import GranflowError, InputError
from granflow.particles import repeat_path, repeat_seed, run_one, run_repeats
from granflow.particles.protocols import prepare
from granflow.tracks import read_tracks

pytestmark = pytest.mark.dem

TINY = ["cell.n_balls=17", "dem.hold_time=0.003", "dem.fall_time=0.01"]


def test_repeat_seeds_are_spawned_from_master():
    kids = np.random.SeedSequence(99).spawn(5)
    for k, kid in enumerate(kids):
        assert repeat_seed(99, k).generate_state(4).tolist() == kid.generate_state(4).tolist()
    assert repeat_seed(99, 0).generate_state(2).tolist() != repeat_seed(99, 1).generate_state(2).tolist()


def test_same_seed_same_tracks_and_format():
    cfg = load_config("freefall", TINY)
    t1, f1, m1 = run_one(cfg, 0)
    t2, f2, _ = run_one(cfg, 0)
    t3, _, _ = run_one(cfg, 1)
    pd.testing.assert_frame_equal(t1, t2)
    pd.testing.assert_frame_equal(f1, f2)
    assert not np.allclose(t1["z"], t3["z"])
    assert list(t1.columns) == ["frame", "particle", "x", "z", "vx", "vz"]
    assert t1["frame"].dtype.kind == "i" and t1["particle"].dtype.kind == "i"
    assert {"frame", "time", "z_plate", "fz_plate", "fz_lid", "fz_floor", "fx_walls"} <= set(f1.columns)
    assert f1["time"].iloc[m1.release_frame] == 0.0 and f1["time"].iloc[0] < 0.0
    assert m1.scenario == "freefall" and m1.frame_rate == 840.0 and m1.diameter == 3.175
    assert m1.extra["n_balls"] == 17 and m1.extra["engine"].startswith("LAMMPS")
    assert m1.extra["ball_mass_kg"] == pytest.approx(7900 * np.pi / 6 * 3.175e-3**3)


def test_repeats_written_and_rerun_skips(tmp_path):
    cfg = load_config("freefall", TINY)
    s1 = run_repeats(cfg, 2, tmp_path, workers=2, progress=False)
    assert sorted(s1.ran) == [0, 1] and s1.skipped == []
    tracks, frames, meta = read_tracks(repeat_path(tmp_path, 1))
    assert meta.extra["repeat"] == 1 and len(tracks) == 17 * len(frames)
    s2 = run_repeats(cfg, 3, tmp_path, workers=1, progress=False)
    assert s2.skipped == [0, 1] and s2.ran == [2]
    other = load_config("freefall", TINY + ["dem.friction=0.3"])
    with pytest.raises(InputError, match="different configuration"):
        run_repeats(other, 1, tmp_path, progress=False)


def _one_line_error(cfg):
    with pytest.raises(GranflowError) as info:
        prepare(cfg)
    msg = str(info.value)
    assert "\n" not in msg and msg
    return msg


def test_overlapping_initial_state_is_rejected(tmp_path):
    p = tmp_path / "init.csv"
    p.write_text("x_mm,z_mm\n10.0,10.0\n12.0,10.0\n")  # 2 mm apart, D = 3.175 mm
    msg = _one_line_error(load_config("vibrated", ["cell.n_balls=2", f"dem.initial_state='{p}'"]))
    assert "overlap" in msg


def test_drive_leaving_the_cell_is_rejected():
    msg = _one_line_error(load_config("vibrated", ["vibration.gamma=40"]))
    assert "plate drive" in msg


@pytest.mark.parametrize("scenario", ["freefall", "vibrated"])
def test_too_many_balls_is_rejected(scenario):
    msg = _one_line_error(load_config(scenario, ["cell.n_balls=5000"]))
    assert "cell.n_balls = 5000" in msg and "allowed" in msg


def test_config_range_error():
    with pytest.raises(ConfigError, match="dem.restitution"):
        load_config("freefall", ["dem.restitution=1.5"])


def test_cli_exits_2_without_traceback(tmp_path):
    out = subprocess.run([sys.executable, "-m", "granflow.cli", "dem", "vibrated", "--set",
                          "cell.n_balls=5000", "--out", str(tmp_path / "o")],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert "Traceback" not in out.stderr and out.stderr.count("\n") == 1
    assert "cell.n_balls" in out.stderr
