"""Per-cycle vs pooled take-off and landing of the same vibrated DEM repeats, and the flight
per cycle index, before and after the transient rule (issue 14; docs/analysis.md).

    granflow dem vibrated --repeats 8 --out DIR          # dem.cycles = 12 (default)
    python benchmarks/reductions.py DIR

"before": the old rule (the first 6 cycles of each record, the first 2 dropped: dem.cycles = 6,
2 transient cycles); "after": the whole record under the shared transient rule
(analysis.transient_min_cycles, analysis.transient_tolerance). Events come from the plate
force and the centre of mass, so the raster resolution does not enter (4 px per D here).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from granflow.analysis import EVENTS, summarize
from granflow.fields.io import load_repeat
from granflow.fields.pipeline import Settings, combine, repeat_sums, with_velocities


def _truncate(rep, cycles: int):
    t = rep.frames["time"].to_numpy(float)
    keep = rep.frames.index[t < cycles / rep.meta.frequency - 1e-9]
    rep.frames = rep.frames.loc[keep]
    rep.tracks = rep.tracks[rep.tracks["frame"].isin(keep)].reset_index(drop=True)
    return rep


def reduce(paths, settings: Settings, cycles: int | None = None):
    parts, meta = [], None
    for p in paths:
        rep = with_velocities(load_repeat(p))
        if cycles is not None:
            rep = _truncate(rep, cycles)
        parts.append(repeat_sums(rep, settings))
        meta = rep.meta
    return combine(parts, settings, meta)


def report(name: str, ds) -> None:
    s = summarize(ds)
    print(f"\n{name}: cycles dropped per repeat {ds.attrs['transient_cycles_dropped']}, "
          f"analysed {ds.attrs['analysed_cycles']}")
    for k in EVENTS:
        print(f"  {k:16s} per cycle (force) {s[k]:.3f} +- {s[k + '_sd']:.3f} sd (se {s[k + '_se']:.3f}, "
              f"n {s[k + '_n']:.0f}); per cycle (CM) {s[k + '_cm']:.3f} +- {s[k + '_cm_sd']:.3f}; "
              f"force - CM {s[k + '_force_minus_cm']:+.3f} +- {s[k + '_force_minus_cm_sd']:.3f}; "
              f"pooled {s[k + '_pooled']:.3f}")
    c = ds.cycle_in_repeat.values
    ff = ds.flight_fraction.values
    first = np.array([c[i] == c[ds.repeat.values == ds.repeat.values[i]].min() for i in range(c.size)])
    print(f"  flight in the first analysed cycle {np.nanmean(ff[first]):.3f} (n {np.isfinite(ff[first]).sum()}), "
          f"in the later ones {np.nanmean(ff[~first]):.3f} (n {np.isfinite(ff[~first]).sum()})")
    by = {int(k): float(np.nanmean(ff[c == k])) for k in np.unique(c)}
    print("  flight by cycle index: " + ", ".join(f"{k}: {v:.3f}" for k, v in by.items()))


def main(folder: str) -> None:
    paths = sorted(Path(folder).glob("repeat-[0-9][0-9][0-9][0-9].parquet"))
    new = Settings(pixels_per_diameter=4)
    old = Settings(pixels_per_diameter=4, transient_min_cycles=2, transient_tolerance=1e9)
    report("before (first 6 cycles, 2 dropped)", reduce(paths, old, cycles=6))
    report("after (whole record, transient rule)", reduce(paths, new))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "dem-vib")
