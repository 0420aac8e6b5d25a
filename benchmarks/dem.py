"""Benchmark of the LAMMPS stand-in (granflow dem).

1. Wall seconds per simulated second for N = 117 on one core, both protocols, at each
   Young's modulus given (default: the configured softened value and steel, 193 GPa).
   "solver" counts the LAMMPS runs only; "total" includes setup and sampling.
2. Repeats per minute with all cores (process pool) for each protocol at the defaults
   (N = 85), and the projected wall time of 20 repeats of each.

3. ``--wide N``: a wide cell (issue 15): N balls in a cell 150 D wide and 40 D tall on
   the sinusoidal plate (Gamma 3, 15 Hz), one drive cycle after 0.02 s of settling, one
   core: wall seconds per simulated second (solver and total), and the time step.

Usage: .venv/bin/python benchmarks/dem.py [--moduli 193e9 20e9] [--repeats 4] [--skip-pool]
       .venv/bin/python benchmarks/dem.py --wide 3000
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


def wide_seconds_per_second(n_balls: int, width: float = 150.0, height: float = 40.0) -> tuple[float, float, float, float]:
    """(solver s/s, total s/s, time step [s], simulated s) of N balls in a wide cell, one core."""
    cfg = load_config("vibrated", [f"cell.n_balls={n_balls}", f"cell.width={width}", f"cell.height={height}",
                                   "vibration.waveform=sine", "vibration.gamma=3", "vibration.frequency=15",
                                   "dem.cycles=1", "dem.settle_time=0.02"])
    t0 = time.perf_counter()
    _, _, meta = run_one(cfg, 0)
    total = time.perf_counter() - t0
    sim = meta.extra["steps"] * meta.extra["timestep_s"]
    return meta.extra["solver_wall_seconds"] / sim, total / sim, meta.extra["timestep_s"], sim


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
    ap.add_argument("--wide", type=int, default=None, metavar="N",
                    help="only the wide-cell figure: N balls in a 150 D wide cell")
    args = ap.parse_args(argv)
    if args.wide:
        solver, total, dt, sim = wide_seconds_per_second(args.wide)
        print(f"# wide cell 150 D x 40 D, N = {args.wide}, sine Gamma 3 at 15 Hz, one core, "
              f"load average {os.getloadavg()[0]:.1f}")
        print(f"simulated {sim:.4f} s, dt {dt:.3g} s: solver {solver:.1f} s/s, total {total:.1f} s/s", flush=True)
        return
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
