"""Verification table of the vibrated continuum: take-off and landing phase against grid and
time step, with a Richardson estimate of the numerical error at the defaults.

For each case (wall, N, Gamma) it runs the default grid nz = n0 (the config's grid.nz) at the
default time step, the grids nz = n0/2 and 2 n0 (odd cell counts: 161, 321, 641 around the
default 321) at the default step, and the time steps x2 and x1/2 at nz = n0. A time step
"x s" scales all three step limits together: solver.cfl, solver.accel_c and solver.dt_max
(at nz = 321 the stability limits, not dt_max, set the step, so scaling dt_max alone would
change nothing). The scheme is the config's solver.time_scheme unless --scheme.
Every run goes on until periodic (vibration.periodic_tolerance).

Period-2 (or longer) states: the phases of each cycle of the period are reported (a/b), not
averaged. The error estimate is then made per cycle of the period, the cycles of each run
sorted by landing phase (so "early" is compared with "early" across the grids and steps,
whatever the parity of the cycle numbers); the larger of the two errors is reported. If the
runs of a case do not all have the same period, the estimate uses the last cycle of each and
the case is flagged ("periods differ").

Richardson estimate: with the finest value f1 (nz = 2 n0 or step x1/2), the next f2 and the
formal order p (2 in space; in time 1 for euler, 2 for extrap2), f_inf = f1 + (f1 - f2)/(2^p - 1); the error of the
default is |f_default - f_inf|, given per direction and as their sum. Also printed: the
default against the nz = 2 n0 value (the Done-when line of issue 11 at n0 = 321: 641).

    .venv/bin/python benchmarks/verification.py                        # the whole table (long)
    .venv/bin/python benchmarks/verification.py --n 85 --gamma 3 --bc new old   # a subset
    .venv/bin/python benchmarks/verification.py --markdown             # rows for docs/continuum.md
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

_BASE = load_config("vibrated")
DEFAULT_NZ = _BASE.grid.nz
GRIDS = ((DEFAULT_NZ + 1) // 2, DEFAULT_NZ, 2 * DEFAULT_NZ - 1)
SCHEME = _BASE.solver.time_scheme
STEPS = (2.0, 1.0, 0.5)  # factors on cfl, accel_c, dt_max
TIME_ORDER = {"euler": 1, "extrap2": 2}


def phases(bc: str, n: int, gamma: float, nz: int, fac: float) -> dict:
    """Take-off and landing of each cycle of the final period, cycles used, period, CPU s."""
    s = _BASE.solver
    cfg = load_config("vibrated", [f"bc={bc}", f"cell.n_balls={n}", f"vibration.gamma={gamma}",
                                   f"grid.nz={nz}", f"solver.dt_max={s.dt_max * fac}",
                                   f"solver.cfl={s.cfl * fac}", f"solver.accel_c={s.accel_c * fac}",
                                   f"solver.time_scheme={SCHEME}"])
    c0 = time.process_time()
    ds, cost = run(cfg)
    per = max(int(ds.attrs.get("period_cycles", 1)), 1)
    # the runner's reported copy of the period (the one before the last when a flight of the
    # last copy had not landed by the end of the run: runner.period_copy)
    to = np.atleast_1d(ds.attrs.get("period_takeoff_phase", ds.takeoff_phase.values[-per:])).astype(float)
    la = np.atleast_1d(ds.attrs.get("period_landing_phase", ds.landing_phase.values[-per:])).astype(float)
    order = np.argsort(la)  # cycles of the period sorted by landing (see module doc)
    cyc = int(ds.attrs.get("cycles_used", 0))
    return {"to": to[order], "la": la[order], "cycles": cyc, "period": per,
            "cpu": time.process_time() - c0, "steps_per_cycle": cost["steps"] / max(cyc, 1)}


def richardson(f_default: float, f2: float, f1: float, p: int) -> float:
    f_inf = f1 + (f1 - f2) / (2 ** p - 1)
    return abs(f_default - f_inf)


def observed_order(f: list[float]) -> float:
    """log2((f_coarse - f_mid)/(f_mid - f_fine)); NaN where the sequence is not monotone."""
    a, b = f[0] - f[1], f[1] - f[2]
    return float(np.log2(a / b)) if a * b > 0 else float("nan")


def _fmt(v: np.ndarray, nd: int = 3) -> str:
    """One value, or the cycles of a period as (a, b)."""
    if len(v) == 1:
        return f"{v[0]:.{nd}f}"
    return "(" + ", ".join(f"{x:.{nd}f}" for x in v) + ")"


def case(bc: str, n: int, gamma: float) -> dict:
    res = {}
    for nz, fac in [(g, 1.0) for g in GRIDS] + [(DEFAULT_NZ, f) for f in STEPS if f != 1.0]:
        try:
            res[nz, fac] = phases(bc, n, gamma, nz, fac)
        except GranflowError as exc:  # SolverError included: reported, not hidden
            res[nz, fac] = {"to": np.array([np.nan]), "la": np.array([np.nan]), "cycles": 0,
                            "period": 0, "cpu": np.nan, "steps_per_cycle": np.nan}
            print(f"  {bc} N={n} Gamma={gamma} nz={nz} step x{fac}: {exc}")
    pers = {r["period"] for r in res.values() if r["period"] > 0}  # failed runs: NaN, no period
    same = len(pers) == 1
    npc = pers.pop() if same and pers else 1
    out = {"bc": bc, "N": n, "gamma": gamma, "runs": res, "same_period": same}
    g1, g2, g3 = ((nz, 1.0) for nz in GRIDS)
    d = (DEFAULT_NZ, 1.0)
    for name in ("to", "la"):
        errs = []
        for j in range(npc):
            def f(key):
                v = res[key][name]
                return v[j] if same and len(v) > j else v[-1]
            ez = richardson(f(d), f(g2), f(g3), 2)
            et = richardson(f(d), f((DEFAULT_NZ, 1.0)), f((DEFAULT_NZ, 0.5)), TIME_ORDER[SCHEME])
            pz = observed_order([f(g1), f(g2), f(g3)])
            pt = observed_order([f((DEFAULT_NZ, s)) for s in STEPS])
            errs.append((ez + et, ez, et, abs(f(d) - f(g3)), pz, pt))
        out[name] = max(errs, key=lambda e: (np.nan_to_num(e[0], nan=np.inf)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bc", nargs="+", default=["new", "old"])
    ap.add_argument("--n", nargs="+", type=int, default=[51, 85, 117])
    ap.add_argument("--gamma", nargs="+", type=float, default=[2.0, 3.0, 4.0])
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--scheme", choices=sorted(TIME_ORDER), default=None,
                    help="time scheme (default: the config's solver.time_scheme)")
    args = ap.parse_args()
    global SCHEME
    if args.scheme:
        SCHEME = args.scheme
    s = _BASE.solver
    print(f"time scheme {SCHEME}, density limiter {s.density_limiter}, wall face {s.wall_face_density}, "
          f"default nz = {DEFAULT_NZ}, dt_max = {s.dt_max:g} s, cfl = {s.cfl:g}, accel_c = {s.accel_c:g}")
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}", flush=True)
    rows = []
    t0, c0 = time.perf_counter(), time.process_time()
    for bc, n, g in itertools.product(args.bc, args.n, args.gamma):
        r = case(bc, n, g)
        rows.append(r)
        print(f"bc={bc} N={n} Gamma={g}" + ("" if r["same_period"] else "  (periods differ)"))
        for (nz, fac), x in r["runs"].items():
            print(f"  nz={nz:4d} step x{fac:<4g} take-off {_fmt(x['to'], 4)}  landing {_fmt(x['la'], 4)}  "
                  f"({x['cycles']} cycles, period {x['period']}, {x['steps_per_cycle']:.0f} steps/cycle, "
                  f"{x['cpu']:.1f} s CPU)")
        for name, label in (("to", "take-off"), ("la", "landing")):
            e, ez, et, e641, pz, pt = r[name]
            print(f"  {label}: error grid {ez:.4f} + time {et:.4f} = {e:.4f} cycle; default - nz {GRIDS[2]}: "
                  f"{e641:.4f}  (observed order grid {pz:.2f}, time {pt:.2f})")
        print(f"  [{time.perf_counter() - t0:.0f} s wall, {time.process_time() - c0:.0f} s CPU so far, "
              f"load {os.getloadavg()[0]:.2f}]", flush=True)
    print(f"total {time.perf_counter() - t0:.0f} s wall, {time.process_time() - c0:.0f} s CPU")
    if args.markdown:
        print(f"\n| wall | N | Γ | take-off (nz {'/'.join(map(str, GRIDS))}; step ×2/×1/×½) | landing (same) "
              f"| error take-off | error landing | landing − nz {GRIDS[2]} |")
        print("|---|---|---|---|---|---|---|---|")
        for r in rows:
            ru = r["runs"]
            cells = []
            for name in ("to", "la"):
                g = "/".join(_fmt(ru[nz, 1.0][name]) for nz in GRIDS)
                t = "/".join(_fmt(ru[DEFAULT_NZ, f][name]) for f in STEPS)
                cells.append(f"{g}; {t}")
            flag = "" if r["same_period"] else " (periods differ)"
            print(f"| {r['bc']} | {r['N']} | {r['gamma']:g} | {cells[0]} | {cells[1]} "
                  f"| {r['to'][0]:.4f} | {r['la'][0]:.4f} | {r['la'][3]:.4f}{flag} |")


if __name__ == "__main__":
    main()
