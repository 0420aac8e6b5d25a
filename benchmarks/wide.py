"""Cost of wide continuum cells: per cell-step at 5 x 161 and 128 x 161 (1 and 2 numba
threads), the speed-up on 2 threads, and 100 drive cycles at 256 x 161.

The vibrated preset (Gamma = 3, f = 10 Hz, N = 85 per 17.5 D of width, i.e. the paper's
layer depth), run from its initial state for ``--fraction`` of a drive cycle (take-off and
flight included with the default 0.5) after a JIT warm-up. The wide cells are 100 D wide
(dx = 0.78 D at nx = 128, 0.39 D at 256) between side walls (grid.x_boundary = walls).

    .venv/bin/python benchmarks/wide.py [--fraction 0.5] [--measure-256]

The machine is shared: the load average is printed with every figure, and the wall time
of a 2-thread run is only meaningful when 2 cores are free (with more runnable processes
than cores every parallel region waits for a time slice).
"""

from __future__ import annotations

import argparse
import os
import time

from granflow.config import load_config
from granflow.scenarios.builder import build_solver
from granflow.scenarios.setups import make_setup


def measure(nx: int, threads: int, fraction: float, walls: bool) -> dict:
    width = 17.5 if nx == 5 else 100.0
    sets = [f"grid.nx={nx}", f"solver.threads={threads}", f"cell.width={width}",
            f"cell.n_balls={round(85 * width / 17.5)}"]
    if walls:
        sets.append("grid.x_boundary=walls")
    cfg = load_config("vibrated", sets)
    solver = build_solver(cfg)
    setup = make_setup(cfg, solver.grid)
    state = setup.initial.copy()
    state.t = setup.t_start
    period = setup.period
    t_end = setup.t_start + fraction * period
    solver.step(state, setup.body_force)  # compile / load the kernel for this thread count
    steps0 = solver.steps
    w0, c0 = time.perf_counter(), time.process_time()
    solver.advance(state, t_end, setup.body_force)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    steps = solver.steps - steps0
    cells = nx * cfg.grid.nz
    return {"nx": nx, "threads": threads, "steps": steps, "wall": wall, "cpu": cpu,
            "us_cell": 1e6 * wall / (steps * cells), "cpu_us_cell": 1e6 * cpu / (steps * cells),
            "steps_per_cycle": steps / fraction, "cells": cells, "load": os.getloadavg()[0]}


def show(r: dict) -> None:
    print(f"{r['nx']:>4d} x 161  threads {r['threads']}  steps {r['steps']:>6d}  "
          f"steps/cycle {r['steps_per_cycle']:>7.0f}  wall us/cell-step {r['us_cell']:.4f}  "
          f"cpu us/cell-step {r['cpu_us_cell']:.4f}  (load average {r['load']:.1f})", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fraction", type=float, default=0.5, help="fraction of a drive cycle run")
    ap.add_argument("--measure-256", action="store_true", help="also run 256 x 161 (2 threads)")
    args = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    base = measure(5, 1, args.fraction, walls=False)
    show(base)
    one = measure(128, 1, args.fraction, walls=True)
    show(one)
    two = measure(128, 2, args.fraction, walls=True)
    show(two)
    print(f"cost per cell-step 128 x 161 / 5 x 161 (1 thread, wall): {one['us_cell'] / base['us_cell']:.2f} "
          f"(cpu: {one['cpu_us_cell'] / base['cpu_us_cell']:.2f}; target <= 1)")
    print(f"speed-up on 2 threads at 128 x 161 (wall): {one['wall'] / two['wall'] * two['steps'] / one['steps']:.2f} "
          f"(target >= 1.7)")
    best = min(one["us_cell"], two["us_cell"])
    if args.measure_256:
        r = measure(256, 2, args.fraction, walls=True)
        show(r)
        spc, best256 = r["steps_per_cycle"], r["us_cell"]
        how = "measured"
    else:
        spc, best256 = 2.0 * one["steps_per_cycle"], best  # dx halves: the x limits halve dt
        how = "projected (steps/cycle x2 from 128, cost per cell-step of 128)"
    minutes = 100 * spc * 256 * 161 * best256 * 1e-6 / 60
    print(f"100 cycles at 256 x 161, {how}: {minutes:.1f} min (target <= 10 min)")


if __name__ == "__main__":
    main()
