"""``granflow reproduce``: the paper's comparison end to end (docs/reproduce.md).

Both scenarios x {particles (DEM -> fields), continuum new BC, continuum old BC}, then the
figures, ``summary.json`` and a self-contained ``report.html``. Output folder::

    OUT/continuum/{freefall,vibrated}-{new,old}.nc   continuum runs (attr reproduce_config_hash)
    OUT/dem/{freefall,vibrated}/repeat-XXXX.*         DEM repeats (+ .sums.pkl: cached field sums)
    OUT/fields/{freefall,vibrated}.nc                 pooled particle fields (attr reproduce_config_hash)
    OUT/figures/{spacetime,flux,a_b,velocity,plate}.{png,pdf}
    OUT/summary.json, OUT/report.html

A rerun on the same folder reuses every finished piece whose stored hash matches.
"""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path


from ..atomic import json_safe, write_json, write_netcdf
from ..config import RunConfig, load_config
from ..errors import GranflowError
from ..hashing import config_hash as _hash
from ..progress import progress_bar
from ..analysis import EVENTS, event_settings, summarize
from ..observables import last_cycle
from .verdict import (FIELD_NU_MIN, Thresholds, agreement, closer, field_distances, mean_sem_n,
                      plate_emptying, verdicts)

SCENARIOS = ("freefall", "vibrated")
DEFAULT_REPEATS = 16
QUICK_REPEATS = 2

#: exactly what --quick changes (docs/reproduce.md)
QUICK_DEM = ["dem.fall_time=0.07", "dem.cycles=2", "dem.settle_time=0.05"]
QUICK_CONTINUUM = {"freefall": ["freefall.fall_time=0.1"], "vibrated": ["vibration.cycles=3"]}
QUICK_ANALYSIS = ["analysis.pixels_per_diameter=10", "analysis.transient_min_cycles=1"]


@dataclass
class Plan:
    """What one reproduce run does (resolved from the command's options)."""

    out: Path
    repeats: int
    workers: int
    quick: bool = False
    dem_overrides: list[str] = field(default_factory=list)
    continuum_overrides: dict = field(default_factory=lambda: {"freefall": [], "vibrated": []})
    progress: bool = True

    @classmethod
    def make(cls, out, repeats: int | None = None, quick: bool = False, workers: int | None = None,
             progress: bool = True, extra: list[str] | None = None) -> "Plan":
        if repeats is not None and repeats < 1:
            raise GranflowError(f"invalid value --repeats = {repeats}: allowed: >= 1")
        if workers is not None and workers < 1:
            raise GranflowError(f"invalid value --workers = {workers}: allowed: >= 1")
        n = repeats or (QUICK_REPEATS if quick else DEFAULT_REPEATS)
        p = cls(Path(out), n, workers or os.cpu_count() or 1, quick, progress=progress)
        if quick:
            p.dem_overrides = QUICK_DEM + QUICK_ANALYSIS
            p.continuum_overrides = {k: v + QUICK_ANALYSIS for k, v in QUICK_CONTINUUM.items()}
        if extra:  # programmatic overrides for both the DEM and the continuum (tests, studies)
            p.dem_overrides = p.dem_overrides + list(extra)
            p.continuum_overrides = {k: v + list(extra) for k, v in p.continuum_overrides.items()}
        return p

    def dem_config(self, scenario: str) -> RunConfig:
        return load_config(scenario, self.dem_overrides)

    def continuum_config(self, scenario: str, bc: str, calibrated: dict | None = None) -> RunConfig:
        """The continuum config; ``calibrated``: the overlay's dotted keys, applied last."""
        extra = [f"{k}={v}" for k, v in (calibrated or {}).items()]
        return load_config(scenario, self.continuum_overrides[scenario] + extra, bc=bc)


def config_hash(*parts) -> str:
    """16-character hash of ``parts`` (what a reused output must match)."""
    return _hash(parts, length=16)


def _cfg_hash(cfg: RunConfig, **extra) -> str:
    return config_hash(cfg.model_dump(mode="json"), extra)


def _open_matching(path: Path, want: str):
    """The dataset at ``path`` if it opens and its reproduce_config_hash is ``want``."""
    import xarray as xr

    if not path.exists():
        return None
    try:
        ds = xr.load_dataset(path, engine="h5netcdf")
    except Exception:  # noqa: BLE001 - damaged or foreign file: recompute
        return None
    if ds.attrs.get("reproduce_config_hash") != want:
        return None
    return ds


def say(msg: str, enabled: bool) -> None:
    """A progress line on stderr (nothing when ``enabled`` is false)."""
    if enabled:
        print(msg, file=sys.stderr, flush=True)


def create_output_folder(out: Path) -> None:
    """Create the output folder (and parents); a one-line GranflowError if that fails."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise GranflowError(f"cannot create output folder '{out}': {exc.strerror}") from None


class Stages:
    """Wall time and status of each stage (for summary.json and the report)."""

    def __init__(self):
        self.rows: list[dict] = []

    def add(self, name: str, seconds: float, status: str, detail: str = ""):
        self.rows.append({"stage": name, "seconds": round(seconds, 3), "status": status, "detail": detail})


# --------------------------------------------------------------------------- stages


def run_continuum(plan: Plan, scenario: str, bc: str, stages: Stages, calibrated: dict | None = None):
    """One continuum run (reused if its file matches); ``calibrated``: the overlay's keys
    (file ``{scenario}-{bc}-calibrated.nc``)."""
    from ..scenarios.runner import prepare, run

    cfg = plan.continuum_config(scenario, bc, calibrated)
    want = _cfg_hash(cfg)
    tag = "-calibrated" if calibrated else ""
    name = f"continuum {scenario} {bc}{' calibrated' if calibrated else ''}"
    path = plan.out / "continuum" / f"{scenario}-{bc}{tag}.nc"
    t = time.perf_counter()
    ds = _open_matching(path, want)
    if ds is not None:
        stages.add(name, time.perf_counter() - t, "reused", str(path))
        return ds, cfg
    prepared = prepare(cfg)
    with progress_bar(f"{name}", unit="s simulated", enabled=plan.progress) as bar:
        ds, _ = run(cfg, progress=bar, prepared=prepared)
    ds.attrs["reproduce_config_hash"] = want
    ds.attrs["config_json"] = cfg.model_dump_json()
    write_netcdf(ds, path)
    stages.add(name, time.perf_counter() - t, "ran",
               f"{ds.attrs['steps']} steps, {ds.attrs['solver_wall_seconds']:.2f} s solver")
    return ds, cfg


def run_dem(plan: Plan, scenario: str, stages: Stages):
    from ..particles import run_repeats

    cfg = plan.dem_config(scenario)
    out = plan.out / "dem" / scenario
    t = time.perf_counter()
    say(f"DEM {scenario}: {plan.repeats} repeat(s) in '{out}'", plan.progress)
    s = run_repeats(cfg, plan.repeats, out, plan.workers, progress=plan.progress)
    stages.add(f"DEM {scenario}", time.perf_counter() - t, "ran" if s.ran else "reused",
               f"{len(s.ran)} run, {len(s.skipped)} reused")
    paths = [out / f"repeat-{k:04d}.parquet" for k in range(plan.repeats)]
    return cfg, paths


def run_fields(plan: Plan, scenario: str, cfg: RunConfig, paths: list[Path], stages: Stages):
    """Pooled particle field (written) and per-repeat datasets."""
    from ..fields.pipeline import Settings
    from ..particles.output import config_digest
    from .particles import pooled_and_per_repeat, repeat_parts, sums_key

    settings = Settings.from_config(cfg)
    key = sums_key(config_digest(cfg), settings)
    t = time.perf_counter()
    with progress_bar(f"fields {scenario}", unit="repeats", enabled=plan.progress) as bar:
        parts, metas, cached = repeat_parts(paths, settings, key, plan.workers, bar)
    pooled, singles = pooled_and_per_repeat(parts, metas, settings)
    pooled.attrs["reproduce_config_hash"] = config_hash(key, [p.name for p in paths])
    pooled.attrs["config_json"] = cfg.model_dump_json()
    path = plan.out / "fields" / f"{scenario}.nc"
    write_netcdf(pooled, path)
    stages.add(f"fields {scenario}", time.perf_counter() - t, "ran" if cached < len(paths) else "reused",
               f"{len(paths) - cached} repeat(s) analysed, {cached} from cache")
    return pooled, singles


# --------------------------------------------------------------------------- summary


def _clean(x):
    """JSON-safe: NaN/inf -> None, numpy scalars -> Python (``atomic.json_safe``)."""
    return json_safe(x)


def _unclean(x):
    """None -> NaN in the numeric leaves (for the verdict functions)."""
    if isinstance(x, dict):
        return {k: _unclean(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_unclean(v) for v in x]
    return float("nan") if x is None else x


def source_summary(ds, scenario: str, n_balls: float, layer: float = 1.0, events: dict | None = None) -> dict:
    """summarize() plus, for vibrated, the plate-emptying figure (one cycle).

    ``events``: the ``summarize`` keywords ``smoothing`` [s], ``takeoff``, ``landing`` [g]
    (``analysis.event_settings(cfg.analysis)``); None: summarize's defaults.
    """
    s = summarize(ds, n_balls=n_balls, **(events or {}))
    if scenario == "vibrated":
        one = ds if ds.attrs.get("source") == "particles" else last_cycle(ds)
        s.update(plate_emptying(one, layer))
    return s


def particle_summary(pooled, singles, scenario: str, n_balls: int, layer: float,
                     events: dict | None = None) -> dict:
    """source_summary() of the pooled field plus the spread over the repeats (``singles``).

    Vibrated: the central take-off, landing and flight are the per-cycle means over every
    analysed cycle of every repeat, and their ``stderr`` is the per-cycle SE (SPEC §7); the
    pooled (phase-binned) values are ``*_pooled``, with the SE of the per-repeat pooled values
    in ``stderr``. Other keys: the pooled value with the SE over the repeats. ``events`` as
    in source_summary.
    """
    s = source_summary(pooled, scenario, n_balls, layer, events)
    per = [summarize(d, n_balls=n_balls, **(events or {})) for d in singles]
    if scenario == "vibrated":
        keys = ("min_a_b",) + tuple(f"{k}_pooled" for k in EVENTS)
    else:
        keys = ("t50", "t90", "min_a_b")
    s["stderr"], s["repeat_mean"], s["n_valid"] = {}, {}, {}
    for k in keys:
        mean, sem, n = mean_sem_n([p[k] for p in per])
        s["stderr"][k], s["repeat_mean"][k], s["n_valid"][k] = sem, mean, n
    s["per_repeat"] = {k: [p[k] for p in per] for k in keys + (EVENTS if scenario == "vibrated" else ())}
    s["n_repeats"] = len(singles)
    if scenario == "vibrated":
        s["per_cycle"] = {}
        for k in EVENTS:
            s["stderr"][k] = s[f"{k}_se"]
            s["per_cycle"][k] = {"mean": s[k], "sd": s[f"{k}_sd"], "se": s[f"{k}_se"], "n": s[f"{k}_n"]}
        s["reduction"] = ("take-off, landing, flight: per-cycle mean (the continuum is deterministic; SPEC §7); "
                          "*_pooled: the phase-binned a_b (the paper's method)")
    return s


def transient_metadata(vib_fields, cfg) -> dict:
    """The transient rule and what it dropped (from the pooled vibrated field's attributes)."""
    a = vib_fields.attrs
    return {"rule": a.get("transient_rule"), "min_cycles": cfg.analysis.transient_min_cycles,
            "tolerance_D": cfg.analysis.transient_tolerance,
            "dropped_per_repeat": json.loads(a.get("transient_cycles_dropped", "[]")),
            "analysed_per_repeat": json.loads(a.get("analysed_cycles", "[]")),
            "not_settled": a.get("transient_not_settled"), "dem_cycles": cfg.dem.cycles}


def field_comparison(runs: dict, scenario: str) -> dict:
    """L1 distances of nu, w, T between each model and the particles (normalised by the
    particles' L1; ``verdict.field_distances``)."""
    from ..plotting import one_cycle

    p = runs["experiment"]
    out = {}
    for bc in ("new", "old"):
        m = runs[bc]
        win = one_cycle(m) if scenario == "vibrated" else m
        out[f"{bc}_vs_experiment"] = field_distances(p, m, model_window=win)
    out["nu_min_for_w_T"] = FIELD_NU_MIN
    return out


def bouncing_ball(cfg: RunConfig) -> dict:
    from ..observables import bouncing_ball_flight
    from ..drive import drive_from_config

    bb = bouncing_ball_flight(cfg.vibration.gamma, drive=drive_from_config(cfg))
    return {"vibrated": dict(bb, min_a_b=0.0)}


def versions() -> dict:
    from importlib import metadata

    out = {"python": sys.version.split()[0], "platform": platform.platform()}
    for d in ("granflow", "numpy", "scipy", "xarray", "numba", "matplotlib", "pandas", "h5netcdf",
              "lammps", "mpich"):
        try:
            out[d] = metadata.version(d)
        except metadata.PackageNotFoundError:
            out[d] = None
    return out


def _lammps_engine(paths: list[Path]) -> str | None:
    for p in paths:
        side = p.with_suffix(".json")
        try:
            return json.loads(side.read_text())["extra"].get("engine")
        except (OSError, ValueError, KeyError):
            continue
    return None


# --------------------------------------------------------------------------- driver


def calibrated_section(summary: dict, runs: dict, cal_summ: dict, overlay, thresholds: Thresholds) -> dict:
    """``summary["calibrated"]``: the continuum with the calibrated overlay against the same
    particles: rows (``new``, ``old``), ``field_l1``, ``agreement``, ``closer_to_particles``
    and ``verdicts`` computed exactly as the paper's-e0 ones. Unavailable overlay (``overlay.available``
    False): no rows, every verdict ``unavailable`` with the reason."""
    out = {"available": bool(overlay.available), "message": overlay.message, "overlay": overlay.path,
           "dem_key": overlay.key, "recorded_key": overlay.recorded_key, "overrides": overlay.overrides}
    if not overlay.available:
        out["verdicts"] = [{"claim": v["claim"], "title": v["title"], "status": "unavailable",
                            "checks": [{"text": overlay.message, "passed": None}]} for v in summary["verdicts"]]
        return out
    pseudo = {"experiment": summary["experiment"], "new": cal_summ["new"], "old": cal_summ["old"]}
    out["new"], out["old"] = cal_summ["new"], cal_summ["old"]
    out["field_l1"] = {scen: field_comparison({"experiment": runs[scen]["experiment"],
                                                "new": runs[scen]["new calibrated"],
                                                "old": runs[scen]["old calibrated"]}, scen) for scen in SCENARIOS}
    out["agreement"] = agreement(pseudo)
    out["closer_to_particles"] = closer(pseudo)
    out["verdicts"] = verdicts(pseudo, thresholds)
    return out


def reproduce(out, repeats: int | None = None, quick: bool = False, workers: int | None = None,
              progress: bool = True, extra: list[str] | None = None,
              thresholds: Thresholds = Thresholds(), overlay=None) -> dict:
    """Run everything; returns the summary dict (also written to OUT/summary.json).

    ``overlay``: the calibration overlay for the calibrated rows (default: the checked-in steel
    one, ``particles.calibrate.DEFAULT_OVERLAY``); one whose record does not match the DEM config
    in use leaves the calibrated rows unavailable (docs/reproduce.md)."""
    from ..particles.calibrate import DEFAULT_OVERLAY, check_overlay

    plan = Plan.make(out, repeats, quick, workers, progress, extra)
    create_output_folder(plan.out)
    t_all = time.perf_counter()
    started = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    stages = Stages()
    # validate every config before any work
    for scen in SCENARIOS:
        plan.dem_config(scen)
        for bc in ("new", "old"):
            plan.continuum_config(scen, bc)
    cal = check_overlay(overlay if overlay is not None else DEFAULT_OVERLAY, plan.dem_config("vibrated"))
    if not cal.available:
        say(f"calibrated rows unavailable: {cal.message}", progress)
    else:
        for scen in SCENARIOS:
            for bc in ("new", "old"):
                plan.continuum_config(scen, bc, cal.overrides)

    runs: dict = {s: {} for s in SCENARIOS}
    cfgs: dict = {}
    for scen in SCENARIOS:
        for bc in ("new", "old"):
            say(f"continuum {scen} bc={bc}", progress)
            runs[scen][bc], cfgs[f"continuum {scen} {bc}"] = run_continuum(plan, scen, bc, stages)
    if cal.available:
        for scen in SCENARIOS:
            for bc in ("new", "old"):
                say(f"continuum {scen} bc={bc} calibrated", progress)
                runs[scen][f"{bc} calibrated"], cfgs[f"continuum {scen} {bc} calibrated"] = run_continuum(
                    plan, scen, bc, stages, cal.overrides)
    dem_paths: dict = {}
    for scen in SCENARIOS:
        cfgs[f"dem {scen}"], dem_paths[scen] = run_dem(plan, scen, stages)
    singles: dict = {}
    for scen in SCENARIOS:
        runs[scen]["experiment"], singles[scen] = run_fields(plan, scen, cfgs[f"dem {scen}"],
                                                            dem_paths[scen], stages)

    # ----- summary
    t = time.perf_counter()
    summary: dict = {"schema": "granflow.reproduce/1", "experiment": {}, "new": {}, "old": {}}
    for scen in SCENARIOS:
        cfg = cfgs[f"dem {scen}"]
        summary["experiment"][scen] = particle_summary(runs[scen]["experiment"], singles[scen], scen,
                                                       cfg.cell.n_balls, thresholds.plate_layer,
                                                       event_settings(cfg.analysis))
        for bc in ("new", "old"):
            ccfg = cfgs[f"continuum {scen} {bc}"]
            summary[bc][scen] = source_summary(runs[scen][bc], scen, ccfg.cell.n_balls, thresholds.plate_layer,
                                               event_settings(ccfg.analysis))
    summary["field_l1"] = {scen: field_comparison(runs[scen], scen) for scen in SCENARIOS}
    summary["bouncing_ball"] = bouncing_ball(cfgs["continuum vibrated new"])
    summary["agreement"] = agreement(summary)
    summary["closer_to_particles"] = closer(summary)
    summary["verdicts"] = verdicts(summary, thresholds)
    cal_summ: dict = {"new": {}, "old": {}}
    if cal.available:
        for scen in SCENARIOS:
            for bc in ("new", "old"):
                ccfg = cfgs[f"continuum {scen} {bc} calibrated"]
                cal_summ[bc][scen] = source_summary(runs[scen][f"{bc} calibrated"], scen, ccfg.cell.n_balls,
                                                    thresholds.plate_layer, event_settings(ccfg.analysis))
    summary["calibrated"] = calibrated_section(summary, runs, cal_summ, cal, thresholds)
    summary["thresholds"] = thresholds.as_dict()
    stages.add("summary", time.perf_counter() - t, "ran")

    # ----- figures
    t = time.perf_counter()
    from ..drive import drive_from_config
    from . import figures as F
    from .particles import plate_traces

    fig_dir = plan.out / "figures"
    vcfg = cfgs["dem vibrated"]
    figs = {
        "spacetime": F.spacetime_figure(runs["freefall"], runs["vibrated"], fig_dir),
        "flux": F.flux_figure(runs["freefall"], summary, fig_dir),
        "a_b": F.ab_figure(runs["freefall"], runs["vibrated"], summary, fig_dir),
        "velocity": F.velocity_figure(runs["vibrated"], fig_dir),
    }
    plate_paths, n_cycles = F.plate_figure(plate_traces(dem_paths["vibrated"]), vcfg.vibration.frequency,
                                           drive_from_config(vcfg), vcfg.cell.diameter_mm, fig_dir)
    figs["plate"] = plate_paths
    stages.add("figures", time.perf_counter() - t, "ran", f"plate: {n_cycles} cycles overlaid")

    # ----- metadata
    summary["metadata"] = {
        "started": started, "quick": plan.quick, "repeats": plan.repeats, "workers": plan.workers,
        "cpu_count": os.cpu_count(), "transient": transient_metadata(runs["vibrated"]["experiment"], vcfg),
        "dem_seed": int(vcfg.dem.seed),
        "seed_rule": "repeat k: numpy.random.SeedSequence(dem.seed, spawn_key=(k,))",
        "continuum_overrides": plan.continuum_overrides, "dem_overrides": plan.dem_overrides,
        "versions": dict(versions(), lammps_engine=_lammps_engine(dem_paths["vibrated"])),
        "configs": {k: json.loads(c.model_dump_json()) for k, c in cfgs.items()},
        "stages": stages.rows,
        "figures": {k: [str(p.relative_to(plan.out)) for p in v] for k, v in figs.items()},
    }
    t = time.perf_counter()
    from .report import write_report

    summary["metadata"]["wall_seconds_before_report"] = round(time.perf_counter() - t_all, 3)
    report = write_report(plan.out / "report.html", _clean(summary), {k: v[0] for k, v in figs.items()})
    stages.add("report", time.perf_counter() - t, "ran", str(report.name))
    summary["metadata"]["wall_seconds"] = round(time.perf_counter() - t_all, 3)
    clean = _clean(summary)
    p = write_json(plan.out / "summary.json", clean, sort_keys=False)
    say(f"wrote '{p}' and '{report}' in {summary['metadata']['wall_seconds']:.1f} s", progress)
    return clean
