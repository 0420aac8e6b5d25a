"""The vibrated preset between side walls, cycle by cycle (issue 15): prints per cycle the
steps, max |u|, max T, max |F_left - F_right| (mirror symmetry), the largest released
fraction of wall rows and the mass drift, then the safety-net totals.

    PYTHONPATH=src .venv/bin/python benchmarks/side_walls_vibrated.py [NX] [CYCLES] [BC]

(defaults 4 12 new; docs/continuum.md "Wide cells" quotes its output).
"""
from __future__ import annotations

import sys

import numpy as np

from granflow.config.loading import load_config
from granflow.continuum.solver import NET_NAMES
from granflow.errors import SolverError
from granflow.scenarios.runner import prepare


def main(nx: int = 4, cycles: int = 12, bc: str = "new") -> None:
    cfg = load_config("vibrated", ["grid.x_boundary=walls", f"grid.nx={nx}",
                                   f"vibration.cycles={cycles}"], bc=bc)
    s, setup = prepare(cfg)
    st = setup.initial.copy()
    m0 = s.mass(st)
    tot = np.zeros(len(NET_NAMES))
    c, um, Tm, dF, rel = 0, 0.0, 0.0, 0.0, 0.0
    try:
        while c < cycles:
            s.step(st, setup.body_force)
            r = s.report
            tot += r.nets
            um = max(um, np.abs(st.u).max())
            Tm = max(Tm, st.T.max())
            dF = max(dF, abs(r.force_left - r.force_right))
            rel = max(rel, 1.0 - r.frac_left)
            if st.t >= (c + 1) * setup.period:
                c += 1
                print(f"cycle {c} steps {s.steps} max|u| {um:.3g} max T {Tm:.3g} "
                      f"max|F_l-F_r| {dF:.2g} released {rel:.2f} mass {s.mass(st) / m0 - 1:.2g}",
                      flush=True)
                um, Tm, dF, rel = 0.0, 0.0, 0.0, 0.0
    except SolverError as e:
        print("stopped:", e)
    print("nets", {n: int(v) for n, v in zip(NET_NAMES, tot) if v})


if __name__ == "__main__":
    a = sys.argv[1:]
    main(int(a[0]) if a else 4, int(a[1]) if len(a) > 1 else 12, a[2] if len(a) > 2 else "new")
