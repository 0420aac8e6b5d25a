"""One point of the waves study with many cycles, one source (issue 15: are there f/2
waves, and does the continuum's seeded perturbation grow?). Runs ``granflow study
waves``'s config at (Gamma, f) with ``--cycles`` cycles: ``--source particles`` (one DEM
repeat; the tracks are kept in OUT, a rerun reuses them) or ``new`` / ``old`` (the
continuum, seeded 1 % x-perturbation; ``--set grid.x_boundary=periodic`` for periodic x),
reduces it as the study does and prints the waves measures over the cycles after
``--transient`` (with the x-variation's growth per cycle), the CPU seconds of this process
and the load average. Writes OUT/TAG/measures.json and the record.

Usage: nice -n 19 .venv/bin/python benchmarks/study_waves_point.py --gamma 5.5 --frequency 15 \
           --cycles 32 --transient 8 --source particles --out results/waves-points
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from pathlib import Path

from granflow.study import measure
from granflow.study.run import _clean, config_for, plan_of
from granflow.study.sources import particles_record, run_continuum


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--gamma", type=float, required=True)
    ap.add_argument("--frequency", type=float, default=15.0)
    ap.add_argument("--cycles", type=int, default=32)
    ap.add_argument("--transient", type=int, default=8)
    ap.add_argument("--source", default="particles", choices=("particles", "new", "old"))
    ap.add_argument("--out", default="results/waves-points")
    ap.add_argument("--set", action="append", default=[])
    a = ap.parse_args(argv)
    from granflow.particles import repeat_path, run_one
    from granflow.tracks import read_tracks

    plan = dataclasses.replace(plan_of("waves"), cycles=a.cycles, transient=a.transient,
                               overrides=tuple(a.set))
    cfg = config_for(plan, a.gamma, a.frequency, "new" if a.source == "particles" else a.source)
    tag = (("" if a.source == "particles" else a.source + "-") + f"G{a.gamma:g}-f{a.frequency:g}-c{a.cycles}"
           + ("-" + "-".join(a.set) if a.set else ""))
    out = Path(a.out) / tag.replace("/", "_")
    out.mkdir(parents=True, exist_ok=True)
    load0 = os.getloadavg()[0]
    cpu0, t0 = time.process_time(), time.perf_counter()
    path = repeat_path(out, 0)
    meta_extra: dict = {}
    if a.source != "particles":
        rec = run_continuum(cfg)
        ran = True
    else:
        if path.exists():
            tracks, frames, meta = read_tracks(path)
            ran = False
        else:
            tracks, frames, meta = run_one(cfg, 0, out)
            ran = True
        meta_extra = meta.extra
    cpu_run, wall_run = time.process_time() - cpu0, time.perf_counter() - t0
    if a.source == "particles":
        rec = particles_record(cfg, tracks, frames, meta)
    from granflow.study.run import save_record

    save_record(out / "record.npz", rec)
    m = measure.waves(rec, a.frequency, a.transient)
    res = {"source": a.source, "x_boundary": rec.x_boundary, "gamma": a.gamma, "frequency": a.frequency,
           "cycles": a.cycles, "transient": a.transient,
           "n_balls": cfg.cell.n_balls, "width_D": cfg.cell.width, "ran": ran,
           "cpu_seconds_run": cpu_run, "wall_seconds_run": wall_run,
           "solver_wall_seconds": meta_extra.get("solver_wall_seconds"),
           "simulated_s": meta_extra.get("steps", 0) * meta_extra.get("timestep_s", 0),
           "load_before": load0, "load_after": os.getloadavg()[0],
           **{k: v for k, v in m.items()}}
    name = "measures.json" if ran else "measures-reduced-again.json"  # the first run's figures are kept
    (out / name).write_text(json.dumps(_clean(res), indent=1))
    print(json.dumps(_clean(res)))


if __name__ == "__main__":
    main()
