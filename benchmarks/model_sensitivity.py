"""Sensitivity of the observables to the model decisions vs. the discretisation error.

The dense-limit closure (jammed-state pressure K, nu_j; safety cap nu_max), the vacuum
cutoff nu_v and the temperature floor are model decisions (docs/continuum.md). They are
acceptable if they move the observables less than the discretisation does. This script
prints take-off/landing phase, min a_b (vibrated) and t50/t90, min a_b (free fall) for the
default, for each decision varied, and for the grid halved/doubled and dt_max halved.

    .venv/bin/python benchmarks/model_sensitivity.py
"""

from __future__ import annotations

from granflow.analysis import summarize
from granflow.config import load_config
from granflow.scenarios.runner import run

CASES = {
    "default": [],
    "K_jam x2 (200)": ["material.jam_stiffness=200"],
    "K_jam /2 (50)": ["material.jam_stiffness=50"],
    "nu_j 0.80": ["material.jam_nu=0.80"],
    "nu_j 0.76 (soft)": ["material.jam_nu=0.76"],
    "nu_max 0.815": ["solver.nu_max=0.815"],
    "nu_vacuum 1e-4": ["material.nu_vacuum=1e-4"],
    "T_floor 1e-6": ["solver.T_floor=1e-6"],
    "grid nz 81": ["grid.nz=81"],
    "grid nz 321": ["grid.nz=321"],
    "dt_max 1e-4 s": ["solver.dt_max=1e-4"],
}
KEYS = {"vibrated": ("takeoff_phase", "landing_phase", "min_a_b"),
        "freefall": ("t50", "t90", "min_a_b")}


def main() -> None:
    for sc, keys in KEYS.items():
        for bc in ("new", "old"):
            print(f"\n{sc} bc={bc}")
            print(f"{'case':<18}" + "".join(f"{k:>15}" for k in keys) + f"{'mass drift':>12}")
            base = None
            for name, ov in CASES.items():
                ds, _ = run(load_config(sc, [f"bc={bc}", *ov]))
                s = summarize(ds)
                drift = float(abs(ds.mass.values - 1).max())
                if base is None:
                    base = s
                    cells = "".join(f"{s[k]:>15.4f}" for k in keys)
                else:
                    cells = "".join(f"{s[k] - base[k]:>+15.4f}" for k in keys)
                print(f"{name:<18}{cells}{drift:>12.1e}")
    print("\nrows after 'default' are differences from the default")


if __name__ == "__main__":
    main()
