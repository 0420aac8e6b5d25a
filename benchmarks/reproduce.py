"""Agreement study behind docs/reproduce.md ("Agreement").

    .venv/bin/python benchmarks/reproduce.py                 # continuum sensitivity (~1 min)
    .venv/bin/python benchmarks/reproduce.py --dem OUT_DIR   # + DEM variants, 8 repeats each (~10 min)

Continuum: take-off / landing phase of the last vibrated cycle and t50 / t90 of free fall
under one change at a time (resolution, e0, dense-limit treatment, wall e_w, transport
cutoff, e(T) exponent), new and old condition. DEM (optional): the particle stand-in with
ball-ball and ball-wall restitution 0.7 (the continuum's e0) and frictionless balls, via
``granflow.compare.reproduce`` (so the numbers are the report's own definitions).
"""

from __future__ import annotations

import argparse

CONTINUUM_CASES = [[], ["grid.nz=81"], ["grid.nz=321"], ["material.e0=0.6"], ["material.e0=0.8"],
                   ["material.e0=0.9"], ["material.jam_stiffness=10"], ["material.jam_stiffness=1000"],
                   ["wall.e_w=0.9"], ["material.l0=100"], ["material.e_exponent=0"]]
DEM_CASES = {"restitution-0.7": ["dem.restitution=0.7", "dem.wall_restitution=0.7"],
             "frictionless": ["dem.friction=0.0", "dem.wall_friction=0.0"]}


def continuum() -> None:
    from granflow.analysis import summarize
    from granflow.compare.verdict import plate_emptying
    from granflow.config import load_config
    from granflow.observables import last_cycle
    from granflow.scenarios.runner import run

    print(f"{'change':28s} bc   take-off landing  min a_b  nu-plate ratio | t50 [ms] t90 [ms]")
    for ov in CONTINUUM_CASES:
        for bc in ("new", "old"):
            ds, _ = run(load_config("vibrated", ov, bc=bc))
            s = summarize(ds)
            r = plate_emptying(last_cycle(ds))["nu_plate_ratio"]
            f, _ = run(load_config("freefall", ov, bc=bc))
            sf = summarize(f)
            print(f"{' '.join(ov) or 'default':28s} {bc}  {s['takeoff_phase']:8.3f} {s['landing_phase']:7.3f} "
                  f"{s['min_a_b']:+8.3f} {r:8.3f}       | {1e3 * sf['t50']:7.2f} {1e3 * sf['t90']:7.2f}", flush=True)


def dem(out: str, repeats: int) -> None:
    from granflow.compare.reproduce import reproduce

    for name, ov in DEM_CASES.items():
        s = reproduce(f"{out}/{name}", repeats=repeats, extra=ov, progress=False)
        e = s["experiment"]["vibrated"]
        se = e["stderr"]
        print(f"DEM {name}: take-off {e['takeoff_phase']:.3f} ± {se['takeoff_phase']:.3f}, landing "
              f"{e['landing_phase']:.3f} ± {se['landing_phase']:.3f}, nu-plate ratio {e['nu_plate_ratio']:.3f}; "
              f"free fall t50 {1e3 * s['experiment']['freefall']['t50']:.2f} ms, "
              f"t90 {1e3 * s['experiment']['freefall']['t90']:.2f} ms", flush=True)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dem", metavar="OUT_DIR", help="also run the DEM variants into OUT_DIR")
    ap.add_argument("--repeats", type=int, default=8)
    a = ap.parse_args()
    continuum()
    if a.dem:
        dem(a.dem, a.repeats)
