"""Probe what a vibrated run does over many cycles (issue 11: runs that are not periodic).

Runs one vibrated point for a fixed number of cycles with the periodicity stop switched off,
then prints, at each cycle end, the change of nu(z, phase) against the cycle k back
(k = 1 .. KMAX; ``scenarios.observers.cycle_change``, relative to the range of nu) and the
take-off / landing phase of each cycle. A period-k state shows a small lag-k change and
large changes at the lags that are not multiples of k.

    .venv/bin/python benchmarks/periodicity_probe.py --cycles 120 --set cell.n_balls=85 \
        --set vibration.gamma=4 --set vibration.frequency=5 [--out probe.nc]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from granflow.config import load_config
from granflow.scenarios import observers
from granflow.scenarios.runner import run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cycles", type=int, default=120)
    ap.add_argument("--kmax", type=int, default=8)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--out", default=None)
    ap.add_argument("--every", type=int, default=5, help="print every this many cycles")
    args = ap.parse_args()
    cfg = load_config("vibrated", args.set + [f"vibration.cycles={args.cycles}",
                                              f"vibration.max_cycles={args.cycles}"])
    observers.Periodicity.handle = lambda self, state, frame: None  # run all cycles
    t = time.perf_counter()
    ds, cost = run(cfg)
    wall = time.perf_counter() - t
    if args.out:
        ds.to_netcdf(args.out)
    f = cfg.vibration.frequency
    per = cfg.vibration.output_rate / f
    nu = ds.nu.values
    print(f"# {' '.join(args.set)} bc={cfg.bc}: {args.cycles} cycles, {wall:.0f} s wall, "
          f"nu_max {float(ds.nu_max.max()):.4f}")
    print("# cycle  " + " ".join(f"lag{k:<3d}" for k in range(1, args.kmax + 1)) + "  takeoff landing")
    to, la = ds.takeoff_phase.values, ds.landing_phase.values
    for c in range(2, args.cycles + 1):
        n = int(math.floor(c * per + 1e-9)) + 1
        ch = [observers.cycle_change(nu, n, per, k) if c > k else math.nan
              for k in range(1, args.kmax + 1)]
        if c % args.every == 0 or c > args.cycles - 8:
            print(f"{c:7d}  " + " ".join(f"{100 * x:6.2f}" for x in ch)
                  + f"  {to[c - 1]:.4f}  {la[c - 1]:.4f}")


if __name__ == "__main__":
    main()
