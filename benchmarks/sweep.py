"""Benchmark: a 4 x 2 (Gamma x bc) continuum sweep of the vibrated preset on a 2-worker
local cluster, against its slowest point.

    python benchmarks/sweep.py [--workers 2] [--out DIR]

Target (issue 6): sweep wall time <= 2 x (slowest point) + 10 s. Prints the load average,
the sweep's wall time (the whole ``granflow sweep`` command: start-up, cluster, points,
combining), every point's task time and solver time, and the slowest point run alone
(``granflow run``) for comparison. Warms the numba cache first.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import xarray as xr

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "flight-time-vs-gamma.toml"
GRANFLOW = [sys.executable, "-m", "granflow.cli"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--sweep", type=Path, default=EXAMPLE)
    a = ap.parse_args()
    work = a.out or Path(tempfile.mkdtemp(prefix="granflow-sweep-bench-"))
    out = work / "sweep-out"
    if out.exists():
        raise SystemExit(f"{out} exists: give a fresh --out")
    # warm the numba cache (compilation is not part of what a sweep costs in steady state)
    subprocess.run(GRANFLOW + ["run", "vibrated", "--set", "vibration.cycles=1", "--quiet",
                               "--out", str(work / "warm.nc")], check=True, capture_output=True)
    load0 = os.getloadavg()
    cmd = GRANFLOW + ["sweep", str(a.sweep), "--workers", str(a.workers), "--out", str(out), "--quiet"]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    sweep_wall = time.perf_counter() - t0
    ds = xr.load_dataset(out / "sweep.nc", engine="h5netcdf")
    pw = ds.point_wall_seconds
    slow = pw.where(pw == pw.max(), drop=True)
    sel = {d: slow[d].values[0] for d in slow.dims}
    sel_py = {d: (v.item() if hasattr(v, "item") else v) for d, v in sel.items()}
    # the slowest point alone, as one `granflow run` (process start-up included)
    sets = []
    for k, v in sel_py.items():
        sets += ["--bc", str(v)] if k == "bc" else ["--set", f"{k}={v}"]
    fixed = json.loads(ds.attrs["fixed"])
    for k, v in fixed.items():
        sets += ["--set", f"{k}={v}"]
    t1 = time.perf_counter()
    subprocess.run(GRANFLOW + ["run", "vibrated", *sets, "--quiet", "--out", str(work / "slowest.nc")],
                   check=True, capture_output=True)
    alone = time.perf_counter() - t1
    load1 = os.getloadavg()
    slowest_task = float(pw.max())
    print(f"command: {' '.join(cmd[2:])}  (granflow = python -m granflow.cli)")
    print(f"load average before/after: {load0[0]:.2f} / {load1[0]:.2f} (1 min), cores: {os.cpu_count()}")
    print(f"points: {ds.attrs['n_points']} on {a.workers} workers")
    print("per point: task wall [s], solver wall [s]")
    for idx in range(pw.size):
        i = [int(x) for x in __import__("numpy").unravel_index(idx, pw.shape)]
        lab = ", ".join(f"{d}={ds[d].values[j]}" for d, j in zip(pw.dims, i))
        print(f"  {lab:32s} {float(pw.values[tuple(i)]):6.2f}  {float(ds.solver_wall_seconds.values[tuple(i)]):6.2f}")
    print(f"slowest point ({sel_py}): task {slowest_task:.2f} s in the sweep; "
          f"alone as `granflow run` {alone:.2f} s (incl. process start-up)")
    print(f"sweep wall time: {sweep_wall:.2f} s")
    limit = 2 * alone + 10.0
    print(f"target: sweep <= 2 x slowest point + 10 s = {limit:.2f} s (slowest point alone) "
          f"-> {'MET' if sweep_wall <= limit else 'MISSED'}")
    print(f"        with the in-sweep task time: 2 x {slowest_task:.2f} + 10 = {2 * slowest_task + 10:.2f} s "
          f"-> {'MET' if sweep_wall <= 2 * slowest_task + 10 else 'MISSED'}")


if __name__ == "__main__":
    main()
