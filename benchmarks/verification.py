"""Verification table of the vibrated continuum: take-off and landing phase against grid and
time step, with a Richardson estimate of the numerical error at the defaults.

For each case (wall, N, Gamma) it runs the default grid nz = 161 and dt_max d (--dt, default:
the config's solver.dt_max) with the time scheme --scheme (default: the config's
solver.time_scheme), the grids
nz = 81, 321 (dt_max fixed) and the steps dt_max = 2d, d/2 (nz fixed). Every run
goes on until periodic (vibration.periodic_tolerance); the phase reported is the last cycle's,
or the mean of the last two for a period-2 state.

Richardson estimate: with the finest value f1 (nz = 321 or dt = d/2), the next f2 and the
formal order p (2 in space; in time 1 for euler, 2 for extrap2), f_inf = f1 + (f1 - f2)/(2^p - 1); the error of the
default is |f_default - f_inf|, given per direction and as their sum.

    .venv/bin/python benchmarks/verification.py                        # the whole table (long)
    .venv/bin/python benchmarks/verification.py --n 85 --gamma 3 --bc new old   # a subset
    .venv/bin/python benchmarks/verification.py --markdown             # rows for docs/continuum.md
    .venv/bin/python benchmarks/verification.py --scheme extrap2 --dt 4e-4 --markdown  # the table there
"""

from __future__ import annotations

import argparse
import itertools
import os
import time

import numpy as np

from granflow.config import load_config
from granflow.errors import GranflowError
from granflow.scenarios.runner import run

GRIDS = (81, 161, 321)
DEFAULT_NZ = 161
SCHEME = load_config("vibrated").solver.time_scheme
DEFAULT_DT = load_config("vibrated").solver.dt_max
DTS = (2 * DEFAULT_DT, DEFAULT_DT, DEFAULT_DT / 2)
TIME_ORDER = {"euler": 1, "extrap2": 2}


def phases(bc: str, n: int, gamma: float, nz: int, dt: float) -> tuple[float, float, int, int, float]:
    """(take-off, landing, cycles used, period, solver seconds) of one run."""
    cfg = load_config("vibrated", [f"bc={bc}", f"cell.n_balls={n}", f"vibration.gamma={gamma}",
                                   f"grid.nz={nz}", f"solver.dt_max={dt}",
                                   f"solver.time_scheme={SCHEME}"])
    ds, cost = run(cfg)
    per = max(int(ds.attrs.get("period_cycles", 1)), 1)
    to = float(np.nanmean(ds.takeoff_phase.values[-per:]))
    la = float(np.nanmean(ds.landing_phase.values[-per:]))
    return to, la, int(ds.attrs.get("cycles_used", 0)), per, cost["solver_wall_seconds"]


def richardson(f_default: float, f2: float, f1: float, p: int) -> float:
    f_inf = f1 + (f1 - f2) / (2 ** p - 1)
    return abs(f_default - f_inf)


def observed_order(f: list[float]) -> float:
    """log2((f_coarse - f_mid)/(f_mid - f_fine)); NaN where the sequence is not monotone."""
    a, b = f[0] - f[1], f[1] - f[2]
    return float(np.log2(a / b)) if a * b > 0 else float("nan")


def case(bc: str, n: int, gamma: float) -> dict:
    res = {}
    for nz, dt in {(g, DEFAULT_DT) for g in GRIDS} | {(DEFAULT_NZ, d) for d in DTS}:
        try:
            res[nz, dt] = phases(bc, n, gamma, nz, dt)
        except GranflowError as exc:  # SolverError included: reported, not hidden
            res[nz, dt] = (np.nan, np.nan, 0, 0, np.nan)
            print(f"  {bc} N={n} Gamma={gamma} nz={nz} dt={dt}: {exc}")
    out = {"bc": bc, "N": n, "gamma": gamma, "runs": res}
    for j, name in ((0, "takeoff"), (1, "landing")):
        d = res[DEFAULT_NZ, DEFAULT_DT][j]
        ez = richardson(d, res[GRIDS[1], DEFAULT_DT][j], res[GRIDS[2], DEFAULT_DT][j], 2)
        et = richardson(d, res[DEFAULT_NZ, DTS[1]][j], res[DEFAULT_NZ, DTS[2]][j], TIME_ORDER[SCHEME])
        out[name] = (d, ez, et, ez + et)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bc", nargs="+", default=["new", "old"])
    ap.add_argument("--n", nargs="+", type=int, default=[51, 85, 117])
    ap.add_argument("--gamma", nargs="+", type=float, default=[2.0, 3.0, 4.0])
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--scheme", choices=sorted(TIME_ORDER), default=None,
                    help="time scheme (default: the config's solver.time_scheme)")
    ap.add_argument("--dt", type=float, default=None, help="default dt_max d [s] of the study")
    args = ap.parse_args()
    global SCHEME, DEFAULT_DT, DTS
    if args.scheme:
        SCHEME = args.scheme
    if args.dt:
        DEFAULT_DT = args.dt
        DTS = (2 * DEFAULT_DT, DEFAULT_DT, DEFAULT_DT / 2)
    print(f"time scheme {SCHEME}, default nz = {DEFAULT_NZ}, dt_max = {DEFAULT_DT:g} s")
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    rows = []
    t0 = time.perf_counter()
    for bc, n, g in itertools.product(args.bc, args.n, args.gamma):
        r = case(bc, n, g)
        rows.append(r)
        runs = r["runs"]
        print(f"bc={bc} N={n} Gamma={g}")
        for (nz, dt), (to, la, cyc, per, sec) in sorted(runs.items()):
            print(f"  nz={nz:4d} dt_max={dt:.0e}  take-off {to:.4f}  landing {la:.4f}  "
                  f"({cyc} cycles, period {per}, {sec:.1f} s solver)")
        for j, name in enumerate(("takeoff", "landing")):
            d, ez, et, e = r[name]
            pz = observed_order([runs[nz, DEFAULT_DT][j] for nz in GRIDS])
            pt = observed_order([runs[DEFAULT_NZ, dt][j] for dt in DTS])
            print(f"  {name}: default {d:.4f}, error grid {ez:.4f} + time {et:.4f} = {e:.4f} cycle"
                  f"  (observed order grid {pz:.2f}, time {pt:.2f})")
    print(f"total {time.perf_counter() - t0:.0f} s")
    if args.markdown:
        print(f"\n| wall | N | Γ | take-off (nz 81/161/321; Δt {'/'.join(f'{d:g}' for d in DTS)} s) | landing (same) "
              "| error take-off | error landing |")
        print("|---|---|---|---|---|---|---|")
        for r in rows:
            ru = r["runs"]
            cells = []
            for j in (0, 1):
                g = "/".join(f"{ru[nz, DEFAULT_DT][j]:.3f}" for nz in GRIDS)
                t = "/".join(f"{ru[DEFAULT_NZ, dt][j]:.3f}" for dt in DTS)
                cells.append(f"{g}; {t}")
            print(f"| {r['bc']} | {r['N']} | {r['gamma']:g} | {cells[0]} | {cells[1]} "
                  f"| {r['takeoff'][3]:.4f} | {r['landing'][3]:.4f} |")


if __name__ == "__main__":
    main()
