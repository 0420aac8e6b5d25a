"""kill -9 a continuum run mid-way, resume it, compare with an uninterrupted run."""

from __future__ import annotations

import os
import shutil
import signal

import numpy as np
import pytest
import xarray as xr

from faults_helpers import assert_one_line_error, granflow, granflow_popen, wait_for

ARGS = ["run", "vibrated", "--set", "vibration.cycles=16", "--set", "solver.checkpoint_seconds=0.2",
        "--quiet"]
#: attributes that measure wall-clock cost, allowed to differ between runs
WALL_ATTRS = {"solver_wall_seconds", "total_wall_seconds"}


def _identical(a: xr.Dataset, b: xr.Dataset) -> list[str]:
    """Names of variables/coords/attrs that differ (bit for bit; NaN == NaN)."""
    bad = [v for v in set(a.variables) | set(b.variables)
           if v not in a.variables or v not in b.variables
           or a[v].dtype != b[v].dtype or a[v].dims != b[v].dims
           or not np.array_equal(a[v].values, b[v].values, equal_nan=a[v].dtype.kind == "f")]
    bad += [f"attr {k}" for k in set(a.attrs) | set(b.attrs) - WALL_ATTRS
            if k not in WALL_ATTRS and str(a.attrs.get(k)) != str(b.attrs.get(k))]
    return bad


@pytest.fixture(scope="module")
def killed(tmp_path_factory, warm_numba):
    """(dir, reference dataset, killed run's checkpoint copy, resumed dataset)."""
    d = tmp_path_factory.mktemp("resume")
    granflow(*ARGS, "--out", d / "ref.nc", check=True)
    ref = xr.load_dataset(d / "ref.nc", engine="h5netcdf")
    out = d / "run.nc"
    ckpt = d / "run.nc.ckpt.npz"
    p = granflow_popen(*ARGS, "--out", out)
    try:
        wait_for(ckpt.exists, 60, "the first checkpoint", p)
        wait_for(lambda: int(np.load(ckpt)["frame"][0]) > 100, 30, "a checkpoint past frame 100", p)
        os.kill(p.pid, signal.SIGKILL)
        p.wait(10)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == -signal.SIGKILL
    assert not out.exists(), "the run finished before it was killed"
    shutil.copy(ckpt, d / "killed.ckpt.npz")
    frame = int(np.load(ckpt)["frame"][0])
    assert (d / ".run.nc.lock").exists()  # the killed writer's lock: stale, taken over below
    r = granflow(*ARGS, "--out", out, "--resume", check=True)
    return d, ref, frame, xr.load_dataset(out, engine="h5netcdf"), r.stderr


def test_resume_after_kill9_is_bit_identical(killed):
    d, ref, frame, resumed, _ = killed
    assert 1 < frame < ref.sizes["time"], f"checkpoint at frame {frame} is not mid-run"
    assert not (d / "run.nc.ckpt.npz").exists(), "checkpoint left behind after a finished run"
    assert _identical(ref, resumed) == []
    assert len(ref.data_vars) >= 10


def test_resume_really_uses_the_checkpoint(killed):
    """Negative control: a perturbed checkpoint changes the resumed output, so the
    bit-identity above is not a from-scratch rerun in disguise."""
    d, ref, _, _, _ = killed
    z = dict(np.load(d / "killed.ckpt.npz"))
    z["T"] = z["T"] * (1.0 + 1e-6)
    np.savez(d / "bent.nc.ckpt.npz", **z)
    granflow(*ARGS, "--out", d / "bent.nc", "--resume", check=True)
    bent = xr.load_dataset(d / "bent.nc", engine="h5netcdf")
    assert "T" in _identical(ref, bent)


def test_resume_refuses_a_checkpoint_of_another_config(killed):
    d = killed[0]
    shutil.copy(d / "killed.ckpt.npz", d / "other.nc.ckpt.npz")
    p = granflow(*ARGS, "--set", "vibration.gamma=2.5", "--out", d / "other.nc", "--resume")
    assert_one_line_error(p, "different configuration")
    assert not (d / "other.nc").exists()


def test_resume_says_so_and_accumulates_solver_time(killed):
    d, _, _, ds, stderr = killed
    assert "resuming from checkpoint" in stderr
    wall_before = float(np.load(d / "killed.ckpt.npz")["wall_seconds"][0])
    assert wall_before > 0.0
    # the resumed run's own solver time comes on top of the killed run's
    assert ds.attrs["solver_wall_seconds"] > wall_before
    assert not (d / ".run.nc.lock").exists()


def test_resume_without_checkpoint_says_it_starts_over(tmp_path):
    p = granflow("run", "vibrated", "--set", "vibration.cycles=1", "--set", "grid.nz=41", "--quiet",
                 "--out", tmp_path / "x.nc", "--resume", check=True)
    assert "no checkpoint" in p.stderr and "starting from the beginning" in p.stderr


@pytest.mark.parametrize("damage", ["truncate", "garbage"])
def test_damaged_checkpoint_is_a_one_line_error(killed, damage):
    d = killed[0]
    target = d / f"{damage}.nc.ckpt.npz"
    raw = (d / "killed.ckpt.npz").read_bytes()
    target.write_bytes(raw[: len(raw) // 2] if damage == "truncate" else b"\x00garbage" * 100)
    p = granflow(*ARGS, "--out", d / f"{damage}.nc", "--resume")
    line = assert_one_line_error(p, "checkpoint", "unreadable")
    assert "pickle" not in line.lower()  # numpy's text is not passed on
    assert not (d / f"{damage}.nc").exists()
