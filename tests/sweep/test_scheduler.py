"""``granflow sweep --scheduler ADDRESS`` runs its points on that scheduler (SPEC §9),
against a real dask scheduler started in the test on 127.0.0.1 (issue 13)."""

from __future__ import annotations

import subprocess
import sys

import pytest
import xarray as xr

distributed = pytest.importorskip("distributed")

SWEEP = """base = "vibrated"
bc = "new"
[set]
"vibration.cycles" = 1
[grid]
"vibration.gamma" = [2.5]
"""


def test_sweep_runs_on_the_given_scheduler(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(SWEEP)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  protocol="tcp://", host="127.0.0.1", dashboard_address=None) as cluster:
        addr = cluster.scheduler_address
        assert addr.startswith("tcp://127.0.0.1:")
        r = subprocess.run([sys.executable, "-m", "granflow.cli", "sweep", str(f), "--out", str(tmp_path / "o"),
                            "--scheduler", addr, "--quiet"], capture_output=True, text=True, timeout=1800)
        assert r.returncode == 0, r.stderr[-2000:]
        # the point's task went through this scheduler (the sweep names its tasks point-<hash>)
        assert "point" in cluster.scheduler.task_prefixes
    with xr.open_dataset(tmp_path / "o" / "sweep.nc", engine="h5netcdf") as ds:
        assert (ds.status.values == "done").all()


@pytest.mark.slow  # waits out the client's 20 s connect timeout
def test_unreachable_scheduler_is_a_one_line_error(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(SWEEP)
    r = subprocess.run([sys.executable, "-m", "granflow.cli", "sweep", str(f), "--out", str(tmp_path / "o"),
                        "--scheduler", "tcp://127.0.0.1:9", "--quiet"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("granflow: error: cannot connect to dask scheduler 'tcp://127.0.0.1:9'")
