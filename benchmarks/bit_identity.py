"""Bit-identity of the outputs across a refactoring.

Runs, through the ``granflow`` command line (an interface that a restructuring keeps):
the four default continuum runs (freefall/vibrated x old/new), one DEM repeat per scenario
and one ``granflow fields`` run per scenario on those tracks. ``record DIR`` writes them;
``compare REF DIR`` reports every data variable and coordinate as identical or not.

    .venv/bin/python benchmarks/bit_identity.py record /tmp/bitref      # before the change
    .venv/bin/python benchmarks/bit_identity.py record /tmp/bitnew      # after the change
    .venv/bin/python benchmarks/bit_identity.py compare /tmp/bitref /tmp/bitnew

``record --continuum DIR`` records the continuum runs only: the four defaults and the
solver paths they do not take (extrap2, the nx-column kernel with the fast path off, side
walls at nx = 8, 2 numba threads).

Exit code 1 if any variable differs. Attributes that record wall-clock time, versions or
paths are not data and are not compared.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

GRANFLOW = str(Path(sys.executable).with_name("granflow"))
RUNS = [(s, bc) for s in ("freefall", "vibrated") for bc in ("old", "new")]
# (file name, scenario, bc, extra --set keys): the solver paths the default runs do not take
EXTRA_RUNS = [
    ("vibrated-new-extrap2", "vibrated", "new", ["solver.time_scheme=extrap2"]),
    ("vibrated-old-extrap2", "vibrated", "old", ["solver.time_scheme=extrap2"]),
    ("vibrated-new-nxcols", "vibrated", "new", ["solver.x_uniform_fast_path=false",
                                                "vibration.cycles=3", "vibration.periodic_tolerance=1"]),
    ("vibrated-old-walls8", "vibrated", "old", ["grid.x_boundary=walls", "grid.nx=8",
                                                "vibration.cycles=1"]),
    ("vibrated-old-walls8-2threads", "vibrated", "old", ["grid.x_boundary=walls", "grid.nx=8",
                                                         "vibration.cycles=1", "solver.threads=2"]),
]


def _sh(*args: str) -> None:
    print("+ granflow", " ".join(args), flush=True)
    subprocess.run([GRANFLOW, *args], check=True)


def record(out: Path, continuum: bool = False) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for scen, bc in RUNS:
        _sh("run", scen, "--bc", bc, "--out", str(out / f"{scen}-{bc}.nc"), "--quiet")
    if continuum:
        for name, scen, bc, keys in EXTRA_RUNS:
            sets = [x for k in keys for x in ("--set", k)]
            _sh("run", scen, "--bc", bc, *sets, "--out", str(out / f"{name}.nc"), "--quiet")
        return
    for scen in ("freefall", "vibrated"):
        _sh("dem", scen, "--repeats", "1", "--workers", "1", "--out", str(out / f"dem-{scen}"))
        tracks = sorted(p for p in (out / f"dem-{scen}").glob("repeat-*.parquet")
                        if p.name.count(".") == 1)
        _sh("fields", *map(str, tracks), "--out", str(out / f"fields-{scen}.nc"))


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.dtype.kind == "f":
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.array_equal(a, b))


def compare(ref: Path, new: Path) -> int:
    bad = 0
    n = 0
    for f in sorted(ref.rglob("*.nc")):
        g = new / f.relative_to(ref)
        a, b = xr.open_dataset(f), xr.open_dataset(g)
        for name in sorted(set(a.variables) | set(b.variables)):
            n += 1
            if name not in a.variables or name not in b.variables:
                print(f"DIFF {f.relative_to(ref)}:{name}: only in one file")
                bad += 1
            elif not _same(a[name].values, b[name].values):
                d = np.nanmax(np.abs(a[name].values.astype(float) - b[name].values.astype(float))) \
                    if a[name].shape == b[name].shape else "shape"
                print(f"DIFF {f.relative_to(ref)}:{name}: max |diff| = {d}")
                bad += 1
    for f in sorted(ref.rglob("*.parquet")):
        g = new / f.relative_to(ref)
        a, b = pd.read_parquet(f), pd.read_parquet(g)
        for col in sorted(set(a.columns) | set(b.columns)):
            n += 1
            if col not in a.columns or col not in b.columns or not _same(a[col].values, b[col].values):
                print(f"DIFF {f.relative_to(ref)}:{col}")
                bad += 1
    print(f"{n - bad} of {n} variables/columns bit-identical")
    return 1 if bad else 0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record")
    r.add_argument("out", type=Path)
    r.add_argument("--continuum", action="store_true", help="continuum runs only, extra solver paths")
    c = sub.add_parser("compare")
    c.add_argument("ref", type=Path)
    c.add_argument("new", type=Path)
    args = ap.parse_args()
    if args.cmd == "record":
        record(args.out, args.continuum)
    else:
        sys.exit(compare(args.ref, args.new))


if __name__ == "__main__":
    main()
