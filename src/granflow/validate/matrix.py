"""``granflow validate``: the new and the old wall condition against the particles over a
matrix of drive strengths Gamma and layer sizes N (docs/validate.md).

Both models run with the *calibrated* dissipation (the overlay of ``granflow calibrate``,
checked against the DEM config by its calibration key). The work is two sweeps on the sweep
engine, so finished points are reused exactly as ``granflow sweep`` reuses them::

    OUT/dem/        engine = "dem": Gamma x N, ``repeats`` seeded DEM runs per point -> fields
    OUT/continuum/  Gamma x N x bc (new, old), the calibrated overlay in ``[set]``
    OUT/validate.nc one NetCDF of the whole matrix (``assemble``)
    OUT/figures/    take-off and landing against Gamma and against N, field distances
    OUT/summary.json, OUT/report.html

The per-point comparison is compare's: ``compare.reproduce.source_summary`` (summarize +
plate emptying), ``compare.reproduce.field_comparison`` (L1 of nu, w, T) and
``compare.verdict.verdicts`` (the two vibrated claims, with the same thresholds).
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import GranflowError

GAMMAS = (2.0, 2.5, 3.0, 4.0)
N_BALLS = (51, 85, 117)
REPEATS = 8
QUICK_GAMMAS = (2.5, 4.0)
QUICK_N_BALLS = (51, 85)
QUICK_REPEATS = 2
#: the two claims judged per point (compare.verdict)
CLAIMS = ("vibrated_new", "vibrated_old")
MODELS = ("new", "old")
EVENT_KEYS = ("takeoff_phase", "landing_phase", "flight_fraction")
STATUS_CODE = {"confirmed": 1, "not confirmed": 0, "undetermined": -1}


def default_overlay() -> Path:
    from ..particles.calibrate import DEFAULT_OVERLAY

    return DEFAULT_OVERLAY


@dataclass
class Plan:
    """What one validate run does."""

    out: Path
    gammas: tuple = GAMMAS
    n_balls: tuple = N_BALLS
    repeats: int = REPEATS
    quick: bool = False
    workers: int = 2
    overlay: Path = field(default_factory=default_overlay)
    progress: bool = True

    @classmethod
    def make(cls, out, quick: bool = False, repeats: int | None = None, workers: int | None = None,
             overlay=None, progress: bool = True, gammas=None, n_balls=None) -> "Plan":
        if repeats is not None and repeats < 1:
            raise GranflowError(f"invalid value --repeats = {repeats}: allowed: >= 1")
        if workers is not None and workers < 1:
            raise GranflowError(f"invalid value --workers = {workers}: allowed: >= 1")
        p = cls(Path(out), quick=quick, progress=progress,
                workers=workers or max(1, min(os.cpu_count() or 1, 8)),
                overlay=Path(overlay) if overlay is not None else default_overlay())
        if quick:
            p.gammas, p.n_balls = QUICK_GAMMAS, QUICK_N_BALLS
        if gammas:  # a sub-matrix (its points are the full matrix's: same names, same hashes)
            p.gammas = tuple(float(g) for g in gammas)
        if n_balls:
            p.n_balls = tuple(int(n) for n in n_balls)
        p.repeats = repeats or (QUICK_REPEATS if quick else REPEATS)
        return p

    # the overrides --quick adds (the same as reproduce --quick: docs/reproduce.md)
    def dem_overrides(self) -> list[str]:
        from ..compare.reproduce import QUICK_ANALYSIS, QUICK_DEM

        return QUICK_DEM + QUICK_ANALYSIS if self.quick else []

    def continuum_overrides(self) -> list[str]:
        from ..compare.reproduce import QUICK_ANALYSIS, QUICK_CONTINUUM

        return QUICK_CONTINUUM["vibrated"] + QUICK_ANALYSIS if self.quick else []

    def dem_set(self) -> dict:
        return _as_set(self.dem_overrides())

    def continuum_set(self) -> dict:
        return _as_set(self.continuum_overrides())

    def grid(self) -> dict:
        return {"vibration.gamma": [float(g) for g in self.gammas], "cell.n_balls": [int(n) for n in self.n_balls]}


def _as_set(items: list[str]) -> dict:
    """``["a.b=1", ...]`` -> the nested ``[set]`` table of a sweep."""
    from ..config.loading import parse_overrides

    return parse_overrides(items)


def dem_spec(plan: Plan):
    from ..sweep import parse_sweep

    return parse_sweep({"base": "vibrated", "engine": "dem", "repeats": plan.repeats,
                        "set": plan.dem_set(), "grid": plan.grid()})


def continuum_spec(plan: Plan, overrides: dict):
    from ..sweep import parse_sweep

    grid = dict(plan.grid(), bc=list(MODELS))
    return parse_sweep({"base": "vibrated", "set": _as_set(plan.continuum_overrides()
                                                           + [f"{k}={v}" for k, v in overrides.items()]),
                        "grid": grid})


def check_calibration(plan: Plan):
    """The overlay, checked against the matrix's DEM config; a mismatch is an error here (the
    matrix is defined as both models under the particles' dissipation)."""
    from ..config import load_config
    from ..particles.calibrate import check_overlay

    dem_cfg = load_config("vibrated", plan.dem_overrides())
    ov = check_overlay(plan.overlay, dem_cfg)
    if not ov.available:
        raise GranflowError(ov.message)
    return ov


# --------------------------------------------------------------------------- per point


def point_files(spec) -> dict:
    """values tuple -> point file path (the sweep engine's layout)."""
    return {tuple(p.values.values()): p for p in spec.points}


def compare_point(particles, models: dict, n_balls: int, cfgs: dict, thresholds=None) -> dict:
    """One matrix point: summaries of the particles and of each model, field distances and the
    two vibrated verdicts (compare's functions, pure on the datasets)."""
    from ..analysis import event_settings
    from ..compare.reproduce import field_comparison, source_summary
    from ..compare.verdict import Thresholds, verdicts

    th = thresholds or Thresholds()
    summ = {"experiment": {}, "new": {}, "old": {}}
    e = source_summary(particles, "vibrated", n_balls, th.plate_layer, event_settings(cfgs["experiment"].analysis))
    e["stderr"] = {k: e.get(f"{k}_se") for k in EVENT_KEYS}
    summ["experiment"]["vibrated"] = e
    for bc in MODELS:
        summ[bc]["vibrated"] = source_summary(models[bc], "vibrated", n_balls, th.plate_layer,
                                              event_settings(cfgs[bc].analysis))
    fl = field_comparison({"experiment": particles, **models}, "vibrated")
    vs = {v["claim"]: v for v in verdicts(summ, th) if v["claim"] in CLAIMS}
    # the timing part of the new claim on its own (its take-off and landing checks): the claim
    # also asks that the plate region empties, which the particles themselves need not do
    timing = [c["passed"] for c in vs["vibrated_new"]["checks"][:2]]
    events_ok = None if any(t is None for t in timing) else all(timing)
    ratio = e.get("nu_plate_ratio")
    leaves = None if ratio is None or not np.isfinite(float(ratio)) else bool(float(ratio) < th.release_ratio)
    return {"experiment": e, "new": summ["new"]["vibrated"], "old": summ["old"]["vibrated"],
            "field_l1": fl, "verdicts": vs, "new_events_within_tolerance": events_ok,
            "particles_leave_plate": leaves}


# --------------------------------------------------------------------------- the matrix dataset

PARTICLE_VARS = tuple(f"{k}{s}" for k in EVENT_KEYS for s in ("", "_sd", "_se", "_n", "_pooled"))
MODEL_VARS = EVENT_KEYS + ("released", "tension_start", "tension_end", "tension_fraction", "min_a_b")
COMMON_VARS = ("min_a_b", "nu_plate_ratio")


def assemble(points: dict, gammas, n_balls, attrs: dict | None = None):
    """The matrix as one dataset, dims (vibration.gamma, cell.n_balls).

    ``points``: (gamma, N) -> the dict of :func:`compare_point`. Variables ``particles_*``
    (per-cycle mean, sd, se, n, pooled), ``new_*``, ``old_*``, ``l1_{nu,w,T}_{new,old}`` and
    ``verdict_{new,old}`` (1 confirmed, 0 not confirmed, -1 undetermined; NaN: point missing).
    """
    import xarray as xr

    shape = (len(gammas), len(n_balls))
    dims = ("vibration.gamma", "cell.n_balls")
    data: dict = {}

    def put(name, i, j, v):
        arr = data.setdefault(name, np.full(shape, np.nan))
        try:
            arr[i, j] = float(v) if v is not None else np.nan
        except (TypeError, ValueError):
            arr[i, j] = np.nan

    for i, g in enumerate(gammas):
        for j, n in enumerate(n_balls):
            r = points.get((float(g), int(n)))
            for k in PARTICLE_VARS + COMMON_VARS:
                put(f"particles_{k}", i, j, None if r is None else r["experiment"].get(k))
            for bc in MODELS:
                for k in MODEL_VARS + ("nu_plate_ratio",):
                    put(f"{bc}_{k}", i, j, None if r is None else r[bc].get(k))
                for f in ("nu", "w", "T"):
                    put(f"l1_{f}_{bc}", i, j, None if r is None else r["field_l1"][f"{bc}_vs_experiment"].get(f))
            for claim, bc in zip(CLAIMS, MODELS):
                put(f"verdict_{bc}", i, j, None if r is None else STATUS_CODE[r["verdicts"][claim]["status"]])
            for k in ("new_events_within_tolerance", "particles_leave_plate"):
                put(k, i, j, None if r is None or r.get(k) is None else int(r[k]))
    long = {"verdict_new": "claim vibrated_new (new leaves the plate like the particles): 1 confirmed, "
                           "0 not confirmed, -1 undetermined",
            "verdict_old": "claim vibrated_old (old sticks: no release, tension): 1 confirmed, 0 not confirmed, "
                           "-1 undetermined",
            "new_events_within_tolerance": "1 if the new condition's take-off and landing are both within "
                                           "tolerance of the particles' per-cycle mean (the claim's timing checks)",
            "particles_leave_plate": "1 if the particles' nu within 1 D of the plate falls below the release "
                                     "ratio (the claim's plate-emptying test applied to the particles)"}
    dvars = {}
    for k, v in data.items():
        a = {"units": "g" if k.endswith("min_a_b") else "1"}
        if k in long:
            a["long_name"] = long[k]
        elif k.startswith("l1_"):
            a["long_name"] = "L1 of model - particles over the particles' (phase, z) grid / L1 of particles"
        dvars[k] = xr.Variable(dims, v, a)
    coords = {"vibration.gamma": xr.Variable("vibration.gamma", np.asarray(gammas, float),
                                             {"units": "1", "long_name": "dimensionless drive acceleration"}),
              "cell.n_balls": xr.Variable("cell.n_balls", np.asarray(n_balls, np.int64),
                                          {"units": "1", "long_name": "number of balls"})}
    return xr.Dataset(dvars, coords=coords, attrs=dict(attrs or {}, kind="validate"))


def counts(ds) -> dict:
    """How many points each claim confirmed / did not / could not decide."""
    out = {}
    for bc in MODELS:
        v = ds[f"verdict_{bc}"].values.ravel()
        out[bc] = {s: int(np.sum(v == c)) for s, c in STATUS_CODE.items()}
        out[bc]["missing"] = int(np.sum(~np.isfinite(v)))
    for k in ("new_events_within_tolerance", "particles_leave_plate"):
        if k in ds:
            v = ds[k].values.ravel()
            out[k] = {"yes": int(np.sum(v == 1)), "no": int(np.sum(v == 0)), "undefined": int(np.sum(~np.isfinite(v)))}
    return out


# --------------------------------------------------------------------------- the driver


def validate(out, quick: bool = False, repeats: int | None = None, workers: int | None = None,
             overlay=None, progress: bool = True, gammas=None, n_balls=None) -> dict:
    """Run (or resume) the matrix; returns the summary dict (also OUT/summary.json).
    ``gammas``, ``n_balls``: a sub-matrix instead of the default (or --quick) one."""
    import xarray as xr

    from ..atomic import json_safe, write_json, write_netcdf
    from ..compare.reproduce import create_output_folder, say
    from ..compare.verdict import Thresholds
    from ..sweep.run import run_sweep

    plan = Plan.make(out, quick, repeats, workers, overlay, progress, gammas, n_balls)
    ov = check_calibration(plan)
    create_output_folder(plan.out)
    t0 = time.perf_counter()
    started = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    dspec, cspec = dem_spec(plan), continuum_spec(plan, ov.overrides)
    stages = []
    echo = (lambda s: say(s, progress))
    t = time.perf_counter()
    _, _, cc = run_sweep(cspec, plan.out / "continuum", workers=plan.workers, progress=progress, echo=echo)
    stages.append({"stage": "continuum sweep", "seconds": round(time.perf_counter() - t, 2), **cc})
    t = time.perf_counter()
    _, _, dc = run_sweep(dspec, plan.out / "dem", workers=plan.workers, progress=progress, echo=echo)
    stages.append({"stage": "DEM sweep", "seconds": round(time.perf_counter() - t, 2), **dc})

    t = time.perf_counter()
    th = Thresholds()
    dfiles, cfiles = point_files(dspec), point_files(cspec)
    points = {}
    for g in plan.gammas:
        for n in plan.n_balls:
            dp = dfiles[(float(g), int(n))]
            models, cfgs = {}, {"experiment": dp.cfg}
            for bc in MODELS:
                cp = cfiles[(float(g), int(n), bc)]
                models[bc] = xr.load_dataset(plan.out / "continuum" / "points" / cp.file_name, engine="h5netcdf")
                cfgs[bc] = cp.cfg
            parts = xr.load_dataset(plan.out / "dem" / "points" / dp.file_name, engine="h5netcdf")
            points[(float(g), int(n))] = compare_point(parts, models, int(n), cfgs, th)
    stages.append({"stage": "compare", "seconds": round(time.perf_counter() - t, 2)})
    meta = {"started": started, "quick": plan.quick, "repeats": plan.repeats, "workers": plan.workers,
            "cpu_count": os.cpu_count(), "overlay": ov.path, "overlay_key": ov.key,
            "calibrated": ov.overrides, "dem_set": plan.dem_set(), "continuum_set": plan.continuum_set(),
            "thresholds": th.as_dict()}
    import json

    ds = assemble(points, plan.gammas, plan.n_balls,
                  {"title": "granflow validate: new and old wall condition vs particles over Gamma x N",
                   "metadata": json.dumps(json_safe(meta), sort_keys=True)})
    nc = write_netcdf(ds, plan.out / "validate.nc")
    t = time.perf_counter()
    from .report import figures, write_report

    figs = figures(ds, plan.out / "figures")
    summary = {"schema": "granflow.validate/1", "counts": counts(ds),
               "points": [{"gamma": g, "n_balls": n, **points[(float(g), int(n))]}
                          for g in plan.gammas for n in plan.n_balls],
               "metadata": dict(meta, stages=stages)}
    summary["metadata"]["stages"].append({"stage": "figures", "seconds": round(time.perf_counter() - t, 2)})
    summary["metadata"]["wall_seconds"] = round(time.perf_counter() - t0, 2)
    summary = json_safe(summary)
    rep = write_report(plan.out / "report.html", summary, figs)
    write_json(plan.out / "summary.json", summary, sort_keys=False)
    say(f"wrote '{nc}', '{rep}' and '{plan.out / 'summary.json'}' in {summary['metadata']['wall_seconds']:.1f} s",
         progress)
    return summary
