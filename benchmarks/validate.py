"""Cost of ``granflow validate`` (docs/validate.md, "Measured").

1. ``dem``: one vibrated DEM repeat at N = 117 on this core: wall and CPU seconds per simulated
   second (CPU time of this process: LAMMPS runs in-process, so the CPU figure does not depend
   on how many other jobs share the core; the wall figure does).
2. ``quick``: ``granflow validate --quick`` from an empty folder: wall time, and the CPU time of
   the command and its worker processes.
3. ``summary OUT``: the stage times of a finished validate folder and the per-point DEM cost.

Every figure is printed with the load average. The machine is shared: say so when quoting.

Usage: .venv/bin/python benchmarks/validate.py dem [--cycles 2] | quick | summary OUT
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _load() -> str:
    return "load average " + " ".join(f"{x:.1f}" for x in os.getloadavg())


def dem_cost(cycles: int) -> None:
    from granflow.config import load_config
    from granflow.particles import run_one

    cfg = load_config("vibrated", ["cell.n_balls=117", f"dem.cycles={cycles}"])
    print(f"# before: {_load()}")
    w0, c0 = time.perf_counter(), time.process_time()
    _, _, meta = run_one(cfg, 0)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    sim = meta.extra["steps"] * meta.extra["timestep_s"]
    print(f"N = 117, {cycles} cycles + settle: {sim:.3f} s simulated; solver wall "
          f"{meta.extra['solver_wall_seconds'] / sim:.1f} s/s, total wall {wall / sim:.1f} s/s, "
          f"CPU {cpu / sim:.1f} s/s (one core); after: {_load()}")


def quick() -> None:
    exe = Path(sys.executable).with_name("granflow")
    with tempfile.TemporaryDirectory() as tmp:
        print(f"# before: {_load()}")
        t0 = time.perf_counter()
        r = subprocess.run([str(exe), "validate", "--quick", "--out", str(Path(tmp) / "v")],
                           capture_output=True, text=True)
        wall = time.perf_counter() - t0
        ru = resource.getrusage(resource.RUSAGE_CHILDREN)
        if r.returncode != 0:
            print(r.stderr[-2000:])
            raise SystemExit(r.returncode)
        print(r.stdout.strip())
        print(f"validate --quick: {wall:.1f} s wall, {ru.ru_utime + ru.ru_stime:.1f} s CPU "
              f"(command + workers); after: {_load()}")


def summary(out: Path) -> None:
    s = json.loads((out / "summary.json").read_text())
    m = s["metadata"]
    print(f"{len(s['points'])} points, {m['repeats']} repeats, wall {m['wall_seconds']:.0f} s")
    for st in m["stages"]:
        print(f"  {st['stage']:16s} {st['seconds']:8.1f} s  "
              + " ".join(f"{k}={v}" for k, v in st.items() if k not in ("stage", "seconds")))
    idx = json.loads((out / "dem" / "index.json").read_text())
    for p in idx["points"]:
        sm = p.get("summary") or {}
        print(f"  DEM {p['values']}: point {sm.get('point_wall_seconds', float('nan')):.0f} s wall, "
              f"solver {sm.get('solver_wall_seconds', float('nan')):.0f} s (sum over repeats)")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description="granflow validate benchmark")
    sub = ap.add_subparsers(dest="what", required=True)
    d = sub.add_parser("dem")
    d.add_argument("--cycles", type=int, default=2)
    sub.add_parser("quick")
    s = sub.add_parser("summary")
    s.add_argument("out", type=Path)
    a = ap.parse_args(argv)
    print(f"# cores: {os.cpu_count()}")
    if a.what == "dem":
        dem_cost(a.cycles)
    elif a.what == "quick":
        quick()
    else:
        summary(a.out)


if __name__ == "__main__":
    main()
