"""Running a sweep on dask.distributed: one task per point, one file per point, resumable.

Layout of the output folder ``DIR``::

    DIR/points/<key=value,...>.nc        one continuum run per point (written atomically)
    DIR/points/<key=value,...>.json      its receipt: config hash, sha256 of the .nc, summary
    DIR/points/<key=value,...>.nc.ckpt.npz   checkpoint while the point runs (resumed on retry)
    DIR/points/<key=value,...>.nc.worker     in-progress marker: pid and host of the worker
    DIR/index.json                       the points: values, file, hash, status, summary
    DIR/sweep.nc                         combined summaries, attrs kind="sweep"

A point is *finished* when its receipt exists, the sha256 of its ``.nc`` matches the
receipt, the file opens, and its ``config_hash`` attribute matches the point's resolved
configuration. Anything else (missing, truncated, corrupted, stale config) is recomputed.
"""

from __future__ import annotations

import json
import math
import os
import socket
import sys
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..atomic import CF_CONVENTIONS, json_text, probe_writable, write_json, write_netcdf
from ..hashing import file_sha256
from ..units import variable_attrs
from ..errors import GranflowError
from .spec import Point, SweepSpec, load_sweep

SUMMARY_KEYS = ("takeoff_phase", "landing_phase", "flight_fraction", "min_a_b", "t50", "t90",
                "released", "tension_start", "tension_end", "tension_fraction",
                "takeoff_phase_pooled", "landing_phase_pooled", "flight_fraction_pooled",
                "takeoff_phase_sd", "landing_phase_sd", "flight_fraction_sd", "flight_fraction_n")
COST_KEYS = ("solver_wall_seconds", "steps", "point_wall_seconds")
UNITS = {"takeoff_phase": "1", "landing_phase": "1", "flight_fraction": "1", "min_a_b": "g",
         "t50": "s", "t90": "s", "solver_wall_seconds": "s", "steps": "1", "point_wall_seconds": "s",
         "released": "1", "tension_start": "1", "tension_end": "1", "tension_fraction": "1",
         "takeoff_phase_pooled": "1", "landing_phase_pooled": "1", "flight_fraction_pooled": "1",
         "takeoff_phase_sd": "1", "landing_phase_sd": "1", "flight_fraction_sd": "1", "flight_fraction_n": "1"}
LONG_NAMES = {"takeoff_phase": "take-off phase (per-cycle mean; continuum: last cycle; NaN if the wall never released)",
              "landing_phase": "landing phase (per-cycle mean; continuum: last cycle; NaN if the wall never released)",
              "flight_fraction": "fraction of the cycle in flight (NaN if the wall never released)",
              "released": "1 if the reference wall released (contact state; particles: a_b events)",
              "tension_start": "phase where the longest interval of a_b < 0 starts",
              "tension_end": "phase where the longest interval of a_b < 0 ends",
              "tension_fraction": "fraction of the cycle with a_b < 0 (tension)",
              "takeoff_phase_pooled": "take-off phase of the phase-binned a_b (pooled)",
              "landing_phase_pooled": "landing phase of the phase-binned a_b (pooled)",
              "flight_fraction_pooled": "flight fraction of the phase-binned a_b (pooled)",
              "takeoff_phase_sd": "standard deviation of the per-cycle take-off phase",
              "landing_phase_sd": "standard deviation of the per-cycle landing phase",
              "flight_fraction_sd": "standard deviation of the per-cycle flight fraction",
              "flight_fraction_n": "number of cycles in the per-cycle flight statistics",
              "min_a_b": "minimum boundary acceleration of the last cycle",
              "t50": "time at which 50 % of the mass has passed the flux line",
              "t90": "time at which 90 % of the mass has passed the flux line",
              "solver_wall_seconds": "wall time spent stepping the solver",
              "steps": "solver steps",
              "point_wall_seconds": "wall time of the point's task (set-up, run, writing)"}


# --------------------------------------------------------------------------- files




def _write_json_atomic(path: Path, obj: Any) -> None:
    """Strict JSON (granflow.atomic.write_json): an undefined summary value (NaN) is null."""
    write_json(path, obj)


def _num(x) -> float:
    """A number read back from a receipt: null (undefined) -> NaN."""
    return math.nan if x is None else float(x)


def _summary_of(ds, cfg) -> dict[str, float]:
    from ..analysis import summarize_run

    s = summarize_run(ds, cfg)
    out = {k: float(s[k]) for k in SUMMARY_KEYS}
    out["solver_wall_seconds"] = float(ds.attrs.get("solver_wall_seconds", math.nan))
    out["steps"] = float(ds.attrs.get("steps", math.nan))
    return out


def check_point(path: Path, config_hash: str, cfg) -> dict | None:
    """The summary of a finished point file, or None if it must be (re)computed."""
    receipt = path.with_suffix(".json")
    if not path.is_file() or not receipt.is_file():
        return None
    try:
        rec = json.loads(receipt.read_text(encoding="utf-8"))
        if rec.get("config_hash") != config_hash or rec.get("sha256") != file_sha256(path):
            return None
        import xarray as xr

        with xr.open_dataset(path, engine="h5netcdf") as ds:
            if ds.attrs.get("config_hash") != config_hash:
                return None
            ds = ds.load()
        out = _summary_of(ds, cfg)
        out["point_wall_seconds"] = _num((rec.get("summary") or {}).get("point_wall_seconds"))
        return out
    except Exception:  # noqa: BLE001 - any failure to read means: recompute
        return None


# --------------------------------------------------------------------------- the task


def run_point(cfg_json: str, path: str, config_hash: str, values: dict, engine: str = "continuum",
              repeats: int = 1) -> dict:
    """One sweep point (runs on a dask worker) -> ``path`` + receipt; returns its summary.

    continuum: one run; resumes from the point's checkpoint if an earlier attempt (e.g. on a
    worker that was killed) left one. dem: ``repeats`` seeded particle runs into
    ``NAME.tracks-<hash>/`` (finished repeats are kept across attempts), then their fields.
    """
    from ..config import RunConfig

    t_start = time.perf_counter()
    cfg = RunConfig.model_validate_json(cfg_json)
    p = Path(path)
    ckpt = p.with_name(p.name + ".ckpt.npz")
    tdir = p.with_name(f"{p.stem}.tracks-{config_hash[:16]}")
    marker = p.with_name(p.name + ".worker")
    resumed = ckpt.exists() if engine == "continuum" else tdir.exists() and any(tdir.glob("repeat-[0-9][0-9][0-9][0-9].parquet"))
    _write_json_atomic(marker, {"pid": os.getpid(), "host": socket.gethostname(),
                                "started": time.time(), "resumed": resumed})
    try:
        if engine == "dem":
            ds = _dem_fields(cfg, tdir, repeats)
        else:
            from ..scenarios.runner import run

            ds, _ = run(cfg, progress=None, checkpoint=ckpt, resume=True)
        ds.attrs["config_hash"] = config_hash
        ds.attrs["sweep_point"] = json_text(values, indent=None)
        ds.attrs["sweep_resumed"] = int(resumed)
        ds.attrs["sweep_engine"] = engine
        write_netcdf(ds, p)
        summary = _summary_of(ds, cfg)
        summary["point_wall_seconds"] = time.perf_counter() - t_start
        _write_json_atomic(p.with_suffix(".json"), {"config_hash": config_hash, "sha256": file_sha256(p),
                                                    "values": values, "summary": summary,
                                                    "resumed": resumed})
        if ckpt.exists():
            ckpt.unlink()
    finally:
        if marker.exists():
            marker.unlink()
    summary["resumed"] = resumed
    return summary


def _dem_fields(cfg, tdir: Path, repeats: int):
    """Particle repeats 0..repeats-1 (skipping finished ones) -> fields dataset."""
    from ..fields.pipeline import Settings
    from ..fields.run import compute_fields
    from ..particles.repeats import repeat_path, run_one

    tdir.mkdir(parents=True, exist_ok=True)
    paths = [repeat_path(tdir, k) for k in range(repeats)]
    for k, rp in enumerate(paths):
        if not rp.exists():  # write_tracks writes the main file last: present = finished
            run_one(cfg, k, tdir)
    ds = compute_fields(paths, Settings.from_config(cfg), workers=1, report=lambda s: None)
    wall = 0.0
    for rp in paths:  # the particle solver's cost, from each repeat's metadata
        try:
            meta = json.loads(rp.with_suffix(".json").read_text())
            wall += _num((meta.get("extra") or {}).get("solver_wall_seconds"))
        except (OSError, ValueError, TypeError):
            wall = math.nan
    ds.attrs.setdefault("solver_wall_seconds", wall)
    ds.attrs["n_repeats"] = repeats
    return ds


# --------------------------------------------------------------------------- the cluster


WORKER_ENV = {
    # one thread per worker process: no oversubscription of the cores by BLAS/numba
    "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
    "NUMBA_NUM_THREADS": "1",
}


def _worker_env() -> dict[str, str]:
    env = dict(WORKER_ENV)
    # numba's on-disk cache (cache=True) lives beside the sources unless NUMBA_CACHE_DIR says
    # otherwise; pass the parent's choice on so workers load, not recompile, the kernels.
    if os.environ.get("NUMBA_CACHE_DIR"):
        env["NUMBA_CACHE_DIR"] = os.environ["NUMBA_CACHE_DIR"]
    return env


def _client(scheduler: str | None, workers: int | None, n_tasks: int):
    """A client of the given scheduler, or of a new local cluster (then also returned)."""
    import dask
    import distributed

    if scheduler:
        try:
            return distributed.Client(scheduler, timeout="20s"), None
        except (OSError, TimeoutError) as exc:
            raise GranflowError(f"cannot connect to dask scheduler '{scheduler}': {exc}") from None
    n = workers or max(1, min(os.cpu_count() or 1, 8, n_tasks))
    # a task whose worker dies is retried on another (or the restarted) worker; after the
    # 4th death it is reported as failed (KilledWorker). Read when the scheduler starts.
    with dask.config.set({"distributed.scheduler.allowed-failures": 3}):
        cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           dashboard_address=":0", env=_worker_env(),
                                           silence_logs=50)  # task errors: reported by the sweep
    return distributed.Client(cluster), cluster


# --------------------------------------------------------------------------- the sweep


def _check_out_dir(out: Path) -> None:
    try:
        probe_writable(out / "points")
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
        raise GranflowError(f"cannot write sweep output folder '{out}': {why}") from None


def _default_out(spec: SweepSpec) -> Path:
    return Path(spec.path.stem if spec.path is not None else "sweep")


def _key_unit(key: str) -> str:
    """The unit of a dotted config key, from the schema ("1" if it names none)."""
    from ..config import RunConfig

    cls, info = RunConfig, None
    for part in key.split("."):
        fields = getattr(cls, "model_fields", {})
        if part not in fields:
            return "1"
        info = fields[part]
        cls = info.annotation
    extra = info.json_schema_extra if info is not None else None
    return str(extra.get("unit", "1")) if isinstance(extra, dict) else "1"


def _gd(cfg) -> dict:
    return {"g": cfg.cell.g, "diameter_mm": cfg.cell.diameter_mm}


def combine(spec: SweepSpec, results: dict[tuple, dict], errors: dict[tuple, str], out: Path):
    """The combined dataset: one dim per swept key, per-point summary variables."""
    import xarray as xr

    from .. import __version__

    shape = spec.shape
    data = {k: np.full(shape, np.nan) for k in SUMMARY_KEYS + COST_KEYS}
    files = np.full(shape, "", dtype=object)
    status = np.full(shape, "failed", dtype=object)
    for p in spec.points:
        files[p.index] = f"points/{p.file_name}"
        r = results.get(p.index)
        if r is not None:
            status[p.index] = "done"
            for k in data:
                data[k][p.index] = r.get(k, math.nan)  # older receipts lack newer keys
    dims = spec.dims
    base_cfg = spec.base_config()
    coords = {}
    for k, vals in spec.grid.items():
        arr = np.array(vals, dtype=object if isinstance(vals[0], str) else float)
        if not isinstance(vals[0], str) and all(isinstance(v, int) for v in vals):
            arr = np.array(vals, dtype=np.int64)
        if arr.dtype == object:  # a string-valued key (bc): labels, no unit
            coords[k] = xr.Variable(k, arr.astype(str), {"long_name": f"swept config key {k}"})
        else:
            coords[k] = xr.Variable(k, arr, variable_attrs(_key_unit(k), f"swept config key {k}",
                                                           **_gd(base_cfg)))
    dvars = {k: xr.Variable(dims, v, variable_attrs(UNITS[k], LONG_NAMES[k], **_gd(base_cfg)))
             for k, v in data.items()}
    dvars["point_file"] = xr.Variable(dims, files.astype(str), {"long_name": "point file, relative to the sweep folder"})
    dvars["status"] = xr.Variable(dims, status.astype(str), {"long_name": "done or failed"})
    attrs = {"kind": "sweep", "title": "granflow parameter sweep: per-point summaries",
             "engine": spec.engine, "repeats": spec.repeats, "base": spec.base, "swept_keys": json_text(dims, indent=None),
             "fixed": json_text(spec.fixed, indent=None),
             "grid": json_text(spec.grid, indent=None, sort_keys=False), "base_config": base_cfg.model_dump_json(),
             "scenario": base_cfg.scenario, "frequency": base_cfg.vibration.frequency,
             "n_points": len(spec.points), "n_failed": len(errors),
             "errors": json_text({",".join(map(str, k)): v for k, v in errors.items()}, indent=None),
             "history": f"granflow {__version__}: sweep of {len(spec.points)} point(s)",
             "granflow_version": __version__, "Conventions": CF_CONVENTIONS}
    return xr.Dataset(dvars, coords=coords, attrs=attrs)


def run_sweep(spec_or_path: SweepSpec | str | Path, out: str | Path | None = None,
              scheduler: str | None = None, workers: int | None = None, progress: bool = True,
              echo: Callable[[str], None] | None = None):
    """Run (or resume) a sweep; returns (path of sweep.nc, dataset, counts dict).

    Raises GranflowError after writing ``sweep.nc`` if any point failed."""
    from ..progress import progress_bar

    echo = echo or (lambda s: print(s, file=sys.stderr))
    spec = spec_or_path if isinstance(spec_or_path, SweepSpec) else load_sweep(spec_or_path)
    out = Path(out) if out is not None else _default_out(spec)
    _check_out_dir(out)
    out = out.resolve()
    pdir = out / "points"
    results: dict[tuple, dict] = {}
    todo: list[Point] = []
    for p in spec.points:
        s = check_point(pdir / p.file_name, p.config_hash, p.cfg)
        if s is None:
            todo.append(p)
        else:
            results[p.index] = s
    n_skip = len(results)
    errors: dict[tuple, str] = {}
    try:
        _write_index(out, spec, results, errors)
    except OSError as exc:
        raise GranflowError(f"cannot write the sweep index: {_os_text(exc, out / 'index.json')}") from None
    echo(f"sweep: {len(spec.points)} point(s), {n_skip} already finished, {len(todo)} to run")
    t0 = time.perf_counter()
    if todo:
        client, cluster = _client(scheduler, workers, len(todo))
        try:
            import distributed

            try:
                import bokeh  # noqa: F401 - the dashboard needs it

                echo(f"dask dashboard: {client.dashboard_link}")
            except ImportError:
                echo(f"dask scheduler: {client.scheduler.address} (dashboard needs bokeh: pip install bokeh)")
            futs = {}
            for p in todo:
                f = client.submit(run_point, p.cfg.model_dump_json(), str(pdir / p.file_name),
                                  p.config_hash, p.values, spec.engine, spec.repeats,
                                  key=f"point-{p.config_hash[:20]}", pure=False, retries=0)
                futs[f] = p
            done = n_skip
            with progress_bar("sweep", unit="points", enabled=progress) as bar:
                bar(done, len(spec.points))
                for f in distributed.as_completed(futs):
                    p = futs[f]
                    try:
                        results[p.index] = f.result()
                    except GranflowError as exc:
                        errors[p.index] = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
                    except distributed.KilledWorker as exc:
                        errors[p.index] = f"worker died repeatedly running this point ({exc})".splitlines()[0]
                    except OSError as exc:  # disk full, folder gone, ...
                        errors[p.index] = _os_text(exc, pdir / p.file_name)
                    except Exception as exc:  # noqa: BLE001 - a bug in one point must not lose the others
                        errors[p.index] = f"{type(exc).__name__}: {exc}".splitlines()[0]
                    done += 1
                    bar(done, len(spec.points))
                    try:  # best effort while running; the final index below must succeed
                        _write_index(out, spec, results, errors)
                    except OSError:
                        pass
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    ds = combine(spec, results, errors, out)
    ds.attrs["sweep_wall_seconds"] = time.perf_counter() - t0
    try:
        path = write_netcdf(ds, out / "sweep.nc")
        _write_index(out, spec, results, errors)
    except OSError as exc:
        raise GranflowError(f"cannot write the combined file: {_os_text(exc, out / 'sweep.nc')}") from None
    counts = {"points": len(spec.points), "skipped": n_skip, "ran": len(todo) - len(errors),
              "failed": len(errors)}
    if errors:
        first = next(iter(errors.items()))
        where = ", ".join(f"{k}={v}" for k, v in spec.points[_flat_index(spec, first[0])].values.items())
        raise GranflowError(f"{len(errors)} of {len(spec.points)} sweep point(s) failed, e.g. ({where}): "
                            f"{first[1]}; see {out / 'index.json'} (rerun to retry them)")
    return path, ds, counts


def _os_text(exc: OSError, path: Path) -> str:
    """One line for an OSError: what went wrong and where (h5py often leaves no filename)."""
    why = exc.strerror or (str(exc).splitlines()[0] if str(exc) else type(exc).__name__)
    if exc.errno == 28 or "No space left" in str(exc) or "errno = 28" in str(exc):
        why = "no space left on device"
    return f"{why} writing '{exc.filename or path}'"


def _flat_index(spec: SweepSpec, idx: tuple) -> int:
    return int(np.ravel_multi_index(idx, spec.shape))


def _write_index(out: Path, spec: SweepSpec, results, errors) -> None:
    rows = []
    for p in spec.points:
        st = "done" if p.index in results else "failed" if p.index in errors else "pending"
        rows.append({"values": p.values, "file": f"points/{p.file_name}", "config_hash": p.config_hash,
                     "status": st, "error": errors.get(p.index), "summary": results.get(p.index)})
    _write_json_atomic(out / "index.json", {"dims": spec.dims, "grid": spec.grid, "engine": spec.engine,
                                            "points": rows})
