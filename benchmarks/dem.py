"""Benchmark of the LAMMPS stand-in (granflow dem).

1. Wall seconds per simulated second for N = 117 on one core, both protocols, at each
   Young's modulus given (default: the configured softened value and steel, 193 GPa).
   "solver" counts the LAMMPS runs only; "total" includes setup and sampling.
2. Repeats per minute with all cores (process pool) for each protocol at the defaults
   (N = 85), and the projected wall time of 20 repeats of each.

Usage: .venv/bin/python benchmarks/dem.py [--moduli 193e9 20e9] [--repeats 4] [--skip-pool]
The machine is shared: run it on an idle machine for clean numbers.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

from granflow.config import load_config
from granflow.particles import run_one, run_repeats


def seconds_per_second(scenario: str, youngs: float | None, n_balls: int = 117) -> tuple[float, float, float]:
    """(solver s/s, total s/s, time step [s]) of one repeat on this core."""
    sets = [f"cell.n_balls={n_balls}"] + ([f"dem.youngs_modulus={youngs}"] if youngs else [])
    cfg = load_config(scenario, sets)
    t0 = time.perf_counter()
    _, _, meta = run_one(cfg, 0)
    total = time.perf_counter() - t0
    sim = meta.extra["steps"] * meta.extra["timestep_s"]
    return meta.extra["solver_wall_seconds"] / sim, total / sim, meta.extra["timestep_s"]


def repeats_per_minute(scenario: str, repeats: int, workers: int) -> float:
    cfg = load_config(scenario)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run_repeats(cfg, repeats, tmp, workers, progress=False)
        wall = time.perf_counter() - t0
    return 60.0 * repeats / wall


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description="granflow dem benchmark")
    ap.add_argument("--moduli", nargs="*", type=float, default=None,
                    help="Young's moduli [Pa] (default: configured value and 193e9)")
    ap.add_argument("--repeats", type=int, default=4, help="repeats per protocol for the pool test")
    ap.add_argument("--skip-pool", action="store_true")
    args = ap.parse_args(argv)
    default_e = load_config("vibrated").dem.youngs_modulus
    moduli = args.moduli or [default_e, 193e9]
    print(f"# cores: {os.cpu_count()}, python {sys.version.split()[0]}")
    print("# N = 117, one core: wall seconds per simulated second")
    print(f"{'protocol':10s} {'E [Pa]':>9s} {'dt [s]':>9s} {'solver s/s':>11s} {'total s/s':>10s}")
    for e in moduli:
        for sc in ("freefall", "vibrated"):
            solver, total, dt = seconds_per_second(sc, e)
            print(f"{sc:10s} {e:9.3g} {dt:9.3g} {solver:11.2f} {total:10.2f}", flush=True)
    if args.skip_pool:
        return
    workers = os.cpu_count() or 1
    print(f"# defaults (N = 85, E = {default_e:.3g} Pa), {workers} workers")
    minutes = 0.0
    for sc in ("freefall", "vibrated"):
        rpm = repeats_per_minute(sc, args.repeats, workers)
        minutes += 20.0 / rpm
        print(f"{sc:10s} {rpm:8.1f} repeats/min", flush=True)
    print(f"# projected: 20 repeats of each protocol in {minutes:.2f} min")


if __name__ == "__main__":
    main()
