"""Does the softened Young's modulus change the observables? (docs/dem.md)

Runs repeats of both protocols at several moduli and compares, per modulus, the mean and
run-to-run spread (standard deviation over repeats) of

* vibrated: take-off and landing phase of the analysed cycles (a_b from the plate force,
  ``observables.flight_events``), cycles before ``transient_cycles`` dropped;
* free fall: the times at which 50 % and 90 % of the balls have passed the line
  ``flux_line_depth`` D below the lid (``observables.passage_times``).

Usage: ``python -m granflow.particles.softening --moduli 193e9 20e9 --repeats 12 --out DIR``
(resumable: the repeats are ordinary ``granflow dem`` outputs under DIR).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from ..atomic import write_json
from ..config import load_config
from ..signal import line_crossings
from ..tracks import read_tracks


def vibrated_events(frames: pd.DataFrame, meta, cfg, transient_cycles: int = 2) -> pd.DataFrame:
    """Flight events per analysed cycle from a_b = fz_plate / (M g) [g]."""
    from ..observables import flight_events

    m_total = meta.extra["ball_mass_kg"] * meta.extra["n_balls"]
    a_b = frames["fz_plate"].to_numpy() / (m_total * cfg.cell.g)
    a = cfg.analysis
    ev = flight_events(frames["time"].to_numpy(), a_b, 1.0 / meta.frequency, a.smoothing,
                       a.takeoff_threshold, a.landing_threshold)
    return ev[ev["cycle"] >= transient_cycles]


def crossing_flux(tracks: pd.DataFrame, frames: pd.DataFrame, line: float,
                  resolution: float = 1e-5) -> tuple[np.ndarray, np.ndarray]:
    """Net downward number flux [1/s] through the horizontal line ``line`` [mm].

    Every crossing of a track between two frames is timed by linear interpolation of z,
    so the flux has sub-frame resolution; it is returned on a uniform grid of
    ``resolution`` s (bin centres, flux = net crossings per bin / bin width).
    """
    tr = tracks.sort_values(["particle", "frame"])
    t = frames.set_index("frame")["time"].reindex(tr["frame"].to_numpy()).to_numpy(float)
    times, weights = line_crossings(tr["particle"].to_numpy(), t, tr["z"].to_numpy(float), line)
    t_lo, t_hi = float(frames["time"].iloc[0]), float(frames["time"].iloc[-1])
    edges = np.arange(t_lo, t_hi + resolution, resolution)
    counts, _ = np.histogram(times, bins=edges, weights=weights)
    return 0.5 * (edges[1:] + edges[:-1]), counts / resolution


def freefall_passage(tracks: pd.DataFrame, frames: pd.DataFrame, meta, depth_d: float = 5.0,
                     levels=(0.5, 0.9)) -> dict[float, float]:
    """Passage times [s after release] of the balls through the line ``depth_d`` D below the lid."""
    from ..observables import passage_times

    line = meta.cell_height - depth_d * meta.diameter
    t, flux = crossing_flux(tracks, frames, line)
    return passage_times(t, flux, float(meta.extra["n_balls"]), levels, t_start=0.0)


def per_repeat_observables(folder: Path, cfg) -> pd.DataFrame:
    """One row per repeat file in ``folder``: the observables of its scenario."""
    rows = []
    for p in sorted(folder.glob("repeat-[0-9][0-9][0-9][0-9].parquet")):
        tracks, frames, meta = read_tracks(p)
        if meta.scenario == "vibrated":
            ev = vibrated_events(frames, meta, cfg)
            rows.append({"repeat": meta.extra["repeat"], "takeoff_phase": ev["takeoff_phase"].mean(),
                         "landing_phase": ev["landing_phase"].mean(), "cycles": len(ev),
                         "solver_s_per_s": meta.extra["solver_wall_seconds"] /
                         (meta.extra["steps"] * meta.extra["timestep_s"])})
        else:
            pt = freefall_passage(tracks, frames, meta, cfg.freefall.flux_line_depth)
            rows.append({"repeat": meta.extra["repeat"], "t50": pt[0.5], "t90": pt[0.9],
                         "solver_s_per_s": meta.extra["solver_wall_seconds"] /
                         (meta.extra["steps"] * meta.extra["timestep_s"])})
    return pd.DataFrame(rows)


def compare(moduli, repeats: int, out: Path, workers: int | None = None,
            overrides: list[str] | None = None) -> pd.DataFrame:
    """Run (or reuse) the repeats and return mean / std / n per modulus and observable."""
    from .repeats import run_repeats

    out = Path(out)
    summary = []
    for scenario in ("vibrated", "freefall"):
        for E in moduli:
            cfg = load_config(scenario, [*(overrides or []), f"dem.youngs_modulus={E}"])
            folder = out / f"{scenario}-E{E:.3g}"
            run_repeats(cfg, repeats, folder, workers)
            df = per_repeat_observables(folder, cfg)
            for col in df.columns:
                if col in ("repeat", "cycles"):
                    continue
                vals = df[col].to_numpy(float)
                summary.append({"scenario": scenario, "youngs_modulus": E, "observable": col,
                                "mean": np.nanmean(vals), "std": np.nanstd(vals, ddof=1),
                                "n": int(np.isfinite(vals).sum())})
    return pd.DataFrame(summary)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--moduli", nargs="+", type=float, default=[193e9, 20e9])
    ap.add_argument("--repeats", type=int, default=12)
    ap.add_argument("--out", type=Path, default=Path("dem-softening"))
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args(argv)
    table = compare(args.moduli, args.repeats, args.out, args.workers, args.overrides)
    pd.set_option("display.width", 160)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.5g}"))
    write_json(args.out / "softening.json", table.to_dict(orient="records"), sort_keys=False)


if __name__ == "__main__":
    main()
