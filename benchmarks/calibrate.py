"""Benchmark of ``granflow calibrate``: wall time of --quick and of the full plan.

Prints, for the given DEM overrides (default: the steel defaults), the wall seconds of each
plan, the LAMMPS seconds per cooling replica and per volume fraction, the measured e_eff
per volume fraction, e0, the exponent and e_w, and the load average before and after (the
machine is shared: the load says how much of the two cores the run had).

Usage: .venv/bin/python benchmarks/calibrate.py [--skip-full] [--workers 2] [--set dem.friction=0 ...]
"""

from __future__ import annotations

import argparse
import os
import time

from granflow.config import load_config
from granflow.particles.calibrate import Plan, calibrate


def one(label: str, cfg, plan: Plan, workers: int | None) -> None:
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    cal = calibrate(cfg, plan, workers, progress=False)
    wall = time.perf_counter() - t0
    print(f"\n{label}: {wall:.0f} s wall (load average {load0[0]:.1f} -> {os.getloadavg()[0]:.1f})")
    for nu, (e, se, n) in cal.per_fraction.items():
        runs = [r for r in cal.runs if r["nu"] == nu]
        sec = sum(r["lammps_seconds"] for r in runs)
        print(f"  nu = {nu:<5g} e_eff = {e:.4f} +- {se:.4f} ({n} windows, {len(runs)} replicas of "
              f"{runs[0]['n_balls']} balls, box {runs[0]['box_over_Lc']:.2f} L_c, "
              f"{sec:.0f} LAMMPS s)")
    print(f"  e0 = {cal.e0:.4f} +- {cal.e0_se:.4f}, e_exponent = {cal.e_exponent_raw:.4f} "
          f"+- {cal.e_exponent_se:.4f}, e_w = {cal.e_w:.4f} +- {cal.e_w_se:.4f}")
    print("  e_w per speed: " + ", ".join(f"{v:g} m/s: {a:.4f}" for v, a, _ in cal.wall))
    for n in cal.notes:
        print(f"  note: {n}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--skip-full", action="store_true")
    a = ap.parse_args()
    cfg = load_config("vibrated", a.sets)
    print(f"DEM: restitution {cfg.dem.restitution}, friction {cfg.dem.friction}, "
          f"law {cfg.dem.collision_law}; {os.cpu_count()} cores")
    one("--quick", cfg, Plan.quick(), a.workers)
    if not a.skip_full:
        one("full", cfg, Plan(), a.workers)


if __name__ == "__main__":
    main()
