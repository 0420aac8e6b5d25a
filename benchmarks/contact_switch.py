"""Time order at contact switches (issue 11): a layer on a cavitation wall under a smooth
sinusoidal body force g_z(t) = -(1 + Gamma sin(2 pi t / P)) takes off and lands once per
cycle. Compares the two time schemes at constant steps (dt_max binding, acceleration limit
off) against a run at a 16 times smaller step of the same scheme (self-convergence):

- take-off / landing time: the time of the first step whose contact state changed (the
  switch is decided at step ends, so it is resolved to one step: O(dt) by construction);
- the state at t = 1.5 P, after the landing (RMS over cells of rho and w), and the centre-of-mass height
  in mid-flight, both after switches.

    PYTHONPATH=src .venv/bin/python benchmarks/contact_switch.py [--gamma 3] [--period 10]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path


sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from continuum.conftest import layer, make_solver  # noqa: E402


def run(scheme: str, dt: float, gamma: float, period: float, nz: int = 81):
    s = make_solver(nx=1, nz=nz, bc="new", dt_max=dt)
    s.num.time_scheme = scheme
    s.num.accel_c = 100.0
    s.dt_last = dt
    st = layer(s, nu=0.6, T=0.5)

    def g(t):
        return 0.0, -(1.0 + gamma * math.sin(2.0 * math.pi * t / period))

    ev = {}
    prev = [1.0]
    com = {}
    t_mid = 0.5 * period + 0.25 * period  # sin = -1: mid-flight

    def on(state, h, rep):
        c = rep.contact_bot[0]
        if c != prev[0]:
            ev.setdefault("takeoff" if c == 0.0 else "landing", state.t)
        prev[0] = c

    s.advance(st, t_mid, g, on)
    com["flight"] = s.centre_of_mass(st)
    s.advance(st, 1.5 * period, g, on)
    return ev, com, st


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--gamma", type=float, default=3.0)
    ap.add_argument("--period", type=float, default=10.0)
    ap.add_argument("--dts", type=float, nargs="+", default=[0.02, 0.01, 0.005, 0.0025])
    args = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    for scheme in ("euler", "extrap2"):
        ref_ev, ref_com, ref = run(scheme, min(args.dts) / 16, args.gamma, args.period)
        print(f"{scheme}: reference dt = {min(args.dts) / 16:g} t0: take-off {ref_ev.get('takeoff')}, "
              f"landing {ref_ev.get('landing')}")
        rows = []
        for dt in args.dts:
            ev, com, st = run(scheme, dt, args.gamma, args.period)
            e = [abs(ev["takeoff"] - ref_ev["takeoff"]), abs(ev["landing"] - ref_ev["landing"]),
                 abs(com["flight"] - ref_com["flight"]),
                 math.sqrt(((st.rho - ref.rho) ** 2).mean()), math.sqrt(((st.w - ref.w) ** 2).mean())]
            rows.append(e)
            print(f"  dt={dt:<8g} err take-off {e[0]:.2e}  landing {e[1]:.2e}  "
                  f"com(mid-flight) {e[2]:.2e}  rho(1.5 P) {e[3]:.2e}  w(1.5 P) {e[4]:.2e}")
        for a, b, dt in zip(rows, rows[1:], args.dts[1:]):
            o = ["%.2f" % math.log2(x / y) if x > 0 and y > 0 else "nan" for x, y in zip(a, b)]
            print(f"  observed order to dt={dt:g}: take-off {o[0]}, landing {o[1]}, com {o[2]}, "
                  f"rho {o[3]}, w {o[4]}")
    print(f"load average at end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
