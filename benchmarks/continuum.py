"""Continuum solver cost: steps per vibration cycle and solver seconds per simulated cycle.

Default vibrated case (5 x 161, f = 10 Hz, Gamma = 3, N = 85), both wall conditions,
after JIT warm-up (numba cache=True). Also the free-fall preset for reference.

    .venv/bin/python benchmarks/continuum.py [--cycles 10] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import time

from granflow.config import load_config
from granflow.scenarios.runner import run


def measure(scenario: str, bc: str, overrides: list[str], repeat: int) -> dict:
    cfg = load_config(scenario, [f"bc={bc}", *overrides])
    best = None
    for _ in range(repeat):
        c0 = time.process_time()
        ds, cost = run(cfg)
        cost["cpu_seconds"] = time.process_time() - c0  # whole run incl. Python, one core
        if best is None or cost["solver_wall_seconds"] < best["solver_wall_seconds"]:
            best = cost
    return best | {"ds": ds, "cfg": cfg}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cycles", type=int, default=10)
    ap.add_argument("--repeat", type=int, default=3, help="best of N (machine noise)")
    args = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    run(load_config("vibrated", ["vibration.cycles=1"]))  # JIT warm-up / cache load
    print("s/cycle: solver wall time per simulated cycle; cpu s/cycle: process CPU time of the")
    print("whole run (stepping, recording, dataset) per cycle, insensitive to other load")
    print("(the run goes on until periodic: cycles = the cycles it used; us/cell-step = solver")
    print("wall time per step and grid cell; cpu us/cell-step = the process CPU time per step")
    print("and grid cell, the whole run)")
    print(f"{'case':<22}{'cycles':>7}{'steps/cycle':>12}{'us/step':>10}{'us/cell-step':>13}"
          f"{'s/cycle':>10}{'cpu s/cycle':>13}{'cpu us/cell-step':>17}{'retries':>9}")
    for bc in ("new", "old"):
        r = measure("vibrated", bc, [f"vibration.cycles={args.cycles}"], args.repeat)
        cyc = int(r["ds"].attrs.get("cycles_used", args.cycles))
        cells = r["cfg"].grid.nx * r["cfg"].grid.nz
        spc = r["steps"] / cyc
        us = 1e6 * r["solver_wall_seconds"] / r["steps"]
        print(f"{'vibrated bc=' + bc:<22}{cyc:>7d}{spc:>12.0f}{us:>10.1f}{us / cells:>13.4f}"
              f"{r['solver_wall_seconds'] / cyc:>10.4f}{r['cpu_seconds'] / cyc:>13.4f}"
              f"{1e6 * r['cpu_seconds'] / (r['steps'] * cells):>17.4f}{r['retries']:>9d}")
    for bc in ("new", "old"):
        r = measure("freefall", bc, [], args.repeat)
        t_sim = r["ds"].time.values[-1] - r["ds"].time.values[0]
        print(f"{'freefall bc=' + bc:<22}{'':>12}{1e6 * r['solver_wall_seconds'] / r['steps']:>10.1f}"
              f"{'':>10}{r['retries']:>9d}   {r['solver_wall_seconds']:.3f} s for {t_sim:.3f} s simulated")


if __name__ == "__main__":
    main()
