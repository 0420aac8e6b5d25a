"""Sweeps under faults: a killed worker, damaged point files, unwritable or full output."""

from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from faults_helpers import assert_one_line_error, granflow, granflow_popen, wait_for

SUMMARY = ["takeoff_phase", "landing_phase", "flight_fraction", "min_a_b"]


def write_sweep(path: Path, gammas, bcs=("old", "new"), cycles=2, extra="") -> Path:
    path.write_text(
        'base = "vibrated"\n'
        f'[set]\n"vibration.cycles" = {cycles}\n"vibration.periodic_tolerance" = 1.0\n{extra}\n'
        f'[grid]\n"vibration.gamma" = {list(gammas)}\nbc = {json.dumps(list(bcs))}\n')
    return path


def load(path: Path) -> xr.Dataset:
    return xr.load_dataset(path, engine="h5netcdf")


def test_killed_worker_sweep_completes(tmp_path, warm_numba):
    """kill -9 the worker process running a point: the nanny restarts it, the scheduler
    retries the task, the retry resumes from the point's checkpoint, every point finishes."""
    sw = write_sweep(tmp_path / "s.toml", [2.5, 3.0], cycles=14,
                     extra='"solver.checkpoint_seconds" = 0.2')
    out = tmp_path / "out"
    p = granflow_popen("sweep", sw, "--out", out, "--workers", "2", "--quiet")
    pts = out / "points"
    victim = {}

    def running_with_checkpoint():
        for m in pts.glob("*.nc.worker") if pts.exists() else []:
            ck = m.with_name(m.name[: -len(".worker")] + ".ckpt.npz")
            if ck.exists():
                try:
                    victim.update(json.loads(m.read_text()), point=m.name[: -len(".nc.worker")])
                    return True
                except (OSError, ValueError):
                    pass
        return False

    try:
        wait_for(running_with_checkpoint, 50, "a running point with a checkpoint", p)
        assert victim["pid"] != p.pid
        os.kill(victim["pid"], signal.SIGKILL)
        wait_for(lambda: not Path(f"/proc/{victim['pid']}").exists()
                 or "zombie" in Path(f"/proc/{victim['pid']}/status").read_text(), 5, "the worker to die")
        stdout, stderr = p.communicate(timeout=55)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0, stderr
    from granflow.atomic import labels_as_index

    ds = labels_as_index(load(out / "sweep.nc"))
    assert ds.sizes == {"vibration.gamma": 2, "bc": 2}
    assert (ds.status.values == "done").all()
    assert np.isfinite(ds.min_a_b.values).all()
    # flight only where there is flight: the new wall releases and flies, the old one never does
    assert np.isfinite(ds.flight_fraction.sel(bc="new").values).all()
    assert (ds.released.sel(bc="old").values == 0).all() and np.isnan(ds.flight_fraction.sel(bc="old").values).all()
    killed = load(pts / f"{victim['point']}.nc")
    assert killed.attrs["sweep_resumed"] == 1, "the retried point did not resume from its checkpoint"
    assert not list(pts.glob("*.ckpt.npz")) and not list(pts.glob("*.worker"))


def test_corrupt_and_truncated_points_are_recomputed(tmp_path, warm_numba):
    sw = write_sweep(tmp_path / "s.toml", [2.0, 2.5, 3.0], bcs=("new",), cycles=1)
    out = tmp_path / "out"
    r1 = granflow("sweep", sw, "--out", out, "--workers", "2", "--quiet", check=True)
    assert "3 run, 0 already done" in r1.stdout
    first = load(out / "sweep.nc")
    files = sorted((out / "points").glob("*.nc"))
    assert len(files) == 3
    corrupt, truncate, keep = files
    raw = bytearray(corrupt.read_bytes())
    mid = len(raw) // 2
    raw[mid:mid + 64] = bytes(b ^ 0xFF for b in raw[mid:mid + 64])  # flip bits mid-file
    corrupt.write_bytes(bytes(raw))
    truncate.write_bytes(truncate.read_bytes()[: truncate.stat().st_size // 3])
    keep_mtime = keep.stat().st_mtime_ns
    r2 = granflow("sweep", sw, "--out", out, "--workers", "2", "--quiet", check=True)
    assert "2 run, 1 already done" in r2.stdout, r2.stdout
    assert keep.stat().st_mtime_ns == keep_mtime, "an intact point was recomputed"
    second = load(out / "sweep.nc")
    for v in SUMMARY + ["steps"]:
        np.testing.assert_array_equal(first[v].values, second[v].values)
    for f in (corrupt, truncate):
        load(f)  # opens again
    r3 = granflow("sweep", sw, "--out", out, "--quiet", check=True)
    assert "0 run, 3 already done" in r3.stdout


@pytest.mark.parametrize("where", ["under-a-file", "proc"])
def test_sweep_unwritable_output_is_one_line(tmp_path, where):
    sw = write_sweep(tmp_path / "s.toml", [2.5], bcs=("new",), cycles=1)
    (tmp_path / "plainfile").write_text("x")
    out = tmp_path / "plainfile" / "out" if where == "under-a-file" else Path("/proc/granflow-sweep-test")
    t0 = time.monotonic()
    p = granflow("sweep", sw, "--out", out)
    assert_one_line_error(p, "cannot write", str(out))
    assert time.monotonic() - t0 < 30, "the folder should be checked before any point runs"


def test_sweep_disk_full_is_one_line_and_leaves_no_partial_files(tmp_path, small_tmpfs, warm_numba):
    sw = write_sweep(tmp_path / "s.toml", [2.5], bcs=("new",), cycles=1)
    out = small_tmpfs("96k") / "out"
    p = granflow("sweep", sw, "--out", out, "--workers", "1", "--quiet")
    assert_one_line_error(p, "no space left on device")
    left = sorted(str(x.relative_to(out)) for x in out.rglob("*") if x.is_file())
    partial = [n for n in left if n.startswith("points/") and not n.endswith(".json")
               or ".tmp" in n or n.endswith(".npz")]
    assert partial == [], left
    if (out / "sweep.nc").exists():  # the small combined file fits: complete, point failed
        assert (load(out / "sweep.nc").status.values == "failed").all()


def test_run_disk_full_is_one_line(tmp_path, small_tmpfs, warm_numba):
    d = small_tmpfs("64k")
    p = granflow("run", "vibrated", "--set", "vibration.cycles=1", "--quiet", "--out", d / "x.nc")
    assert_one_line_error(p, "no space left on device", str(d / "x.nc"))
    assert list(d.iterdir()) == []


@pytest.mark.parametrize("where", ["under-a-file", "proc"])
def test_run_unwritable_output_is_one_line(tmp_path, where, warm_numba):
    """(Found by this test: FileExistsError/FileNotFoundError tracebacks; fixed in cli.py and
    scenarios/api.py, which now check --out before the run.)"""
    (tmp_path / "plainfile").write_text("x")
    out = tmp_path / "plainfile" / "x.nc" if where == "under-a-file" else Path("/proc/granflow-test.nc")
    p = granflow("run", "vibrated", "--set", "vibration.cycles=1", "--quiet", "--out", out)
    assert_one_line_error(p, "cannot write", str(out))
    assert not out.exists()
