"""Failure rate of the solver on violent random states (issue 11, the seed-319 regression).

Each seed builds the random state of tests/continuum/test_conservation.py (3 x 41 cells,
rho uniform in [0, 1) with 20 % empty cells, u, w ~ N(0, 0.5), T uniform in [0.05, 2))
and advances it 3 t0 without body force under the given wall condition. Counts the seeds
that end in a SolverError and prints their messages.

    PYTHONPATH=src .venv/bin/python benchmarks/random_states.py [--seeds 0:3000] [--bc new old]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from continuum.conftest import make_solver  # noqa: E402
from continuum.test_conservation import _random_state  # noqa: E402

from granflow.errors import SolverError  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", default="0:3000", help="range a:b")
    ap.add_argument("--bc", nargs="+", default=["new", "old"])
    ap.add_argument("--scheme", default=None, help="solver time scheme (default: the solver's)")
    args = ap.parse_args()
    a, b = (int(x) for x in args.seeds.split(":"))
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    for bc in args.bc:
        fails = []
        t0 = time.perf_counter()
        for seed in range(a, b):
            s = make_solver(nx=3, nz=41, bc=bc)
            if args.scheme:
                s.num.time_scheme = args.scheme
            try:
                s.advance(_random_state(seed, bc), 3.0, lambda t: (0.0, 0.0))
            except SolverError as exc:
                fails.append((seed, str(exc)))
        el = time.perf_counter() - t0
        print(f"bc={bc}: {len(fails)} of {b - a} seeds failed ({100.0 * len(fails) / (b - a):.2f} %), "
              f"{el:.0f} s")
        for seed, msg in fails:
            print(f"  seed {seed}: {msg}")
    print(f"load average at end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
