"""The command line: runs write files; user errors are one line with exit code 2."""
import subprocess
import sys

import pytest
import xarray as xr

CMD = [sys.executable, "-m", "granflow.cli"]


def granflow(*args, cwd=None):
    return subprocess.run(CMD + list(args), capture_output=True, text=True, cwd=cwd, timeout=600)


def test_run_and_plot(tmp_path):
    out = tmp_path / "ff.nc"
    r = granflow("run", "freefall", "--bc", "old", "--set", "freefall.fall_time=0.05",
                 "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    ds = xr.load_dataset(out)
    assert ds.attrs["bc"] == "old" and ds.attrs["config__freefall__fall_time"] == 0.05
    r = granflow("plot", str(out), "--out", str(tmp_path / "figs"))
    assert r.returncode == 0, r.stderr
    pngs = sorted(p.name for p in (tmp_path / "figs").glob("*.png"))
    assert pngs == ["ff-a_b.png", "ff-flux.png", "ff-spacetime.png"]
    assert all((tmp_path / "figs" / p).stat().st_size > 10_000 for p in pngs)


@pytest.mark.parametrize("args,needle", [
    (["run", "vibrated", "--set", "vibration.gamma=-1"], "vibration.gamma = -1"),
    (["run", "vibrated", "--bc", "maybe"], "bc = 'maybe'"),
    (["run", "nosuchfile.toml"], "not found"),
    (["run", "vibrated", "--set", "cell.n_balls=5000"], "cell.n_balls = 5000"),
    (["plot", "missing.nc"], "not found"),
])
def test_user_errors_are_one_line_exit_2(tmp_path, args, needle):
    r = granflow(*args, cwd=tmp_path)
    assert r.returncode == 2
    assert needle in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not list(tmp_path.glob("*.nc"))  # nothing half-written
