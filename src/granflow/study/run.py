"""``granflow study waves|leidenfrost``: scan the drive, run the three sources (particles,
continuum new and old), measure, write figures, ``summary.json`` and ``report.html``.

The full studies (presets ``waves`` and ``leidenfrost``):

* waves: Gamma = 2, 3, 4, 5, 6 at f = 12 and 20 Hz, 32 cycles (the first 8 dropped);
* leidenfrost: S = A^2 omega^2 / (g D) = 10, 20, 40, 70, 100 at f = 15 Hz, 12 cycles.

``--quick`` shrinks everything (a 20 D cell, a few balls, two scan points, 4 cycles) to
check the pipeline end to end in well under a minute; its numbers mean nothing.
"""

from __future__ import annotations

import json
import math
import os
import time as _time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..atomic import json_text, write_text
from ..config import RunConfig, load_config
from ..drive import drive_numbers
from ..errors import GranflowError
from . import measure
from .sources import PERTURBATION, SourceRecord, has_x_boundary_key, run_continuum, run_particles

SOURCES = ("particles", "new", "old")
#: the full waves plan: cycles simulated and dropped (issue 15: 24 measured cycles, >= 16)
WAVES_CYCLES, WAVES_TRANSIENT = 32, 8


@dataclass(frozen=True)
class Plan:
    """One study: the preset, the scanned values at each frequency, the sizes."""

    study: str  # "waves" or "leidenfrost"
    preset: str
    scan: str  # "gamma" or "S"
    values: tuple[float, ...]
    frequencies: tuple[float, ...]
    cycles: int
    transient: int
    frames_per_cycle: int
    overrides: tuple[str, ...] = ()
    sources: tuple[str, ...] = SOURCES
    quick: bool = False


def plan_of(study: str, quick: bool = False, sources: tuple[str, ...] = SOURCES) -> Plan:
    """The plan of ``study`` (full, or the ``--quick`` smoke version)."""
    if study == "waves":
        if quick:
            return Plan("waves", "waves", "gamma", (2.0, 4.5), (15.0,), 4, 2, 20,
                        ("cell.width=24", "cell.height=12", "cell.n_balls=60", "grid.nx=24", "grid.nz=25",
                         "dem.settle_time=0.05"), sources, True)
        # 32 cycles, 8 dropped: the f/2 test compares against a noise floor that falls as
        # 1/sqrt(cycles); with 12 (6 dropped) it was 0.6-1.25 D, with 24 measured 0.2-0.6 D
        return Plan("waves", "waves", "gamma", (2.0, 3.0, 4.0, 5.0, 6.0), (12.0, 20.0), WAVES_CYCLES,
                    WAVES_TRANSIENT, 20, sources=sources)
    if study == "leidenfrost":
        if quick:
            return Plan("leidenfrost", "leidenfrost", "S", (10.0, 40.0), (15.0,), 4, 2, 20,
                        ("cell.width=16", "cell.height=40", "cell.n_balls=80", "grid.nx=16", "grid.nz=41",
                         "dem.settle_time=0.05"), sources, True)
        return Plan("leidenfrost", "leidenfrost", "S", (10.0, 20.0, 40.0, 70.0, 100.0), (15.0,), 12, 6, 20,
                    sources=sources)
    raise GranflowError(f"study {study!r}: allowed: waves, leidenfrost")


def _numbers(text: str, flag: str) -> tuple[float, ...]:
    try:
        vals = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise GranflowError(f"{flag} {text!r}: allowed: comma-separated numbers") from None
    if not vals or any(not (math.isfinite(v) and v > 0) for v in vals):
        raise GranflowError(f"{flag} {text!r}: allowed: positive numbers")
    return vals


def with_choices(plan: Plan, values: str | None = None, frequencies: str | None = None,
                 cycles: int | None = None, transient: int | None = None,
                 overrides: list[str] | None = None) -> Plan:
    """``plan`` with the CLI's choices (one-line errors for impossible ones)."""
    import dataclasses

    kw: dict = {}
    if values:
        kw["values"] = _numbers(values, "--values")
    if frequencies:
        kw["frequencies"] = _numbers(frequencies, "--frequencies")
    if cycles is not None:
        if not 4 <= cycles <= 10000:
            raise GranflowError(f"--cycles {cycles}: allowed: 4 to 10000")
        kw["cycles"] = cycles
    if transient is not None:
        kw["transient"] = transient
    if overrides:
        kw["overrides"] = tuple(plan.overrides) + tuple(overrides)
    new = dataclasses.replace(plan, **kw)
    if overrides:
        config_for(new, new.values[0], new.frequencies[0])  # a bad key or value: a one-line error now
    if not 0 <= new.transient <= new.cycles - 2:
        raise GranflowError(f"--transient {new.transient}: allowed: 0 to cycles - 2 = {new.cycles - 2}")
    return new


def gamma_of(plan: Plan, value: float, frequency: float, diameter_mm: float, g: float) -> float:
    """Gamma of a scan value: itself, or from S = Gamma^2 g / (omega^2 D)."""
    if plan.scan == "gamma":
        return value
    omega = 2.0 * math.pi * frequency
    return math.sqrt(value * omega**2 * diameter_mm * 1e-3 / g)


def config_for(plan: Plan, value: float, frequency: float, bc: str = "new") -> RunConfig:
    """The resolved config of one scan point (continuum ``bc``; the DEM ignores it)."""
    base = load_config(plan.preset, list(plan.overrides))
    gamma = gamma_of(plan, value, frequency, base.cell.diameter_mm, base.cell.g)
    rate = plan.frames_per_cycle * frequency
    sets = list(plan.overrides) + [
        f"vibration.gamma={gamma!r}", f"vibration.frequency={frequency!r}",
        f"vibration.cycles={plan.cycles}", f"dem.cycles={plan.cycles}",
        f"vibration.output_rate={rate!r}", f"dem.frame_rate={rate!r}", "analysis.smoothing=0.0",
        f"vibration.max_cycles={plan.cycles}"]
    if has_x_boundary_key() and not _x_boundary_set(plan):
        sets.append("grid.x_boundary=walls")
    return load_config(plan.preset, sets, bc=bc)


def _x_boundary_set(plan: Plan) -> str | None:
    """The continuum's x boundary given with ``--set grid.x_boundary=...`` (None: not given)."""
    given = [o.split("=", 1)[1].strip() for o in plan.overrides if o.split("=", 1)[0].strip() == "grid.x_boundary"]
    return given[-1] if given else None


def continuum_x_boundary(plan: Plan) -> str:
    """The continuum's x boundary in this plan: side walls when the schema has them, unless
    ``--set grid.x_boundary=periodic`` asks for periodic x."""
    if not has_x_boundary_key():
        return "periodic"
    return _x_boundary_set(plan) or "walls"


def _load() -> float:
    try:
        return os.getloadavg()[0]
    except OSError:  # pragma: no cover
        return math.nan


def record_path(out: Path, plan: Plan, value: float, frequency: float, source: str) -> Path:
    return Path(out) / f"record-{source}-{frequency:g}Hz-{plan.scan}{value:g}.npz"


def _digest(cfg: RunConfig, source: str) -> str:
    from ..hashing import config_hash

    return config_hash({"source": source, "config": cfg.model_dump(mode="json")}, length=16)


def run_point(plan: Plan, value: float, frequency: float, source: str,
              out: Path | None = None) -> tuple[SourceRecord, RunConfig]:
    """One run, or its saved record in ``out`` if that was made from the same config."""
    cfg = config_for(plan, value, frequency, "new" if source == "particles" else source)
    if out is not None:
        rec = load_record(record_path(out, plan, value, frequency, source), _digest(cfg, source))
        if rec is not None:
            return rec, cfg
    rec = run_particles(cfg) if source == "particles" else run_continuum(cfg)
    if out is not None:
        save_record(record_path(out, plan, value, frequency, source), rec, _digest(cfg, source))
    return rec, cfg


def measure_point(plan: Plan, rec: SourceRecord, cfg: RunConfig) -> dict:
    f = cfg.vibration.frequency
    if plan.study == "waves":
        return measure.waves(rec, f, plan.transient)
    return measure.leidenfrost(rec, f, plan.transient, cfg.cell.diameter_mm, cfg.cell.g,
                               periodic=rec.x_boundary == "periodic")


def run_study(plan: Plan, out: Path, say: Callable[[str], None] = print) -> dict:
    """Run every scan point of every source, write the figures, summary.json, report.html."""
    from .report import write_figures, write_report

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    started = _time.time()
    points, keep = [], {}
    for f in plan.frequencies:
        for v in plan.values:
            for src in plan.sources:
                load0 = _load()
                t_run = _time.perf_counter()
                try:
                    rec, cfg = run_point(plan, v, f, src, out)
                except GranflowError as exc:  # a run the model or solver refuses: reported, not hidden
                    cfg = config_for(plan, v, f, "new" if src == "particles" else src)
                    dn = drive_numbers(cfg)
                    msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
                    points.append({"study": plan.study, "source": src, "frequency": f,
                                   "gamma": dn["gamma"], "S": dn["shaking_parameter"], plan.scan: v,
                                   "waveform": dn["waveform"],
                                   "x_boundary": "walls" if src == "particles" else
                                   getattr(cfg.grid, "x_boundary", "periodic"),
                                   "n_balls": cfg.cell.n_balls, "width_D": cfg.cell.width,
                                   "wall_seconds": _time.perf_counter() - t_run, "load_before": load0,
                                   "load_after": _load(), "failed": msg})
                    write_text(out / "points.partial.json", json_text(_clean(points)))
                    say(f"study {plan.study}: f = {f:g} Hz, {plan.scan} = {v:g}, {src}: FAILED: {msg}")
                    continue
                m = measure_point(plan, rec, cfg)
                dn = drive_numbers(cfg)
                p = {"study": plan.study, "source": src, "frequency": f,
                     "gamma": dn["gamma"], "S": dn["shaking_parameter"], plan.scan: v,  # the scan value wins
                     "amplitude_mm": dn["amplitude_mm"],
                     "waveform": dn["waveform"], "x_boundary": rec.x_boundary, "n_balls": cfg.cell.n_balls,
                     "width_D": cfg.cell.width, "wall_seconds": rec.wall_seconds, "load_before": load0,
                     "load_after": _load(), **m}
                if rec.note.endswith("(saved record)"):  # measured again from a saved run: its load is not known
                    p.update(load_before=None, load_after=None, reused_record=True)
                points.append(p)
                keep[(f, v, src)] = rec
                write_text(out / "points.partial.json", json_text(_clean(points)))  # survives a stop
                say(f"study {plan.study}: f = {f:g} Hz, {plan.scan} = {v:g} (Gamma {dn['gamma']:.3g}, "
                    f"S {dn['shaking_parameter']:.3g}), {src}: {rec.wall_seconds:.1f} s; " +
                    _brief(plan, m))
    onsets = onsets_of(plan, points)
    summary = {"study": plan.study, "quick": plan.quick, "plan": asdict(plan), "points": points,
               "onsets": onsets, "perturbation": PERTURBATION,
               "continuum_x_boundary": continuum_x_boundary(plan),
               "thresholds": {"wave_D": measure.WAVE_THRESHOLD, "doubling": measure.DOUBLING_THRESHOLD,
                              "inversion": measure.INVERSION_THRESHOLD,
                              "convection": measure.CONVECTION_THRESHOLD},
               "cpu_count": os.cpu_count(), "wall_seconds": _time.time() - started}
    base = load_config(plan.preset, list(plan.overrides)).cell
    figures = write_figures(plan, keep, points, out, base.diameter_mm, base.g)
    summary["figures"] = {k: str(Path(v).name) for k, v in figures.items()}
    summary["wall_seconds"] = _time.time() - started
    write_text(out / "summary.json", json_text(_clean(summary)))
    write_report(out / "report.html", summary, figures)
    return summary


def save_record(path: Path, rec: SourceRecord, digest: str = "") -> None:
    """The run's reduced record (float32 maps) beside the summary: a rerun of the study with
    the same configs measures it again instead of running it (``load_record``)."""
    import io

    buf = io.BytesIO()
    np.savez_compressed(buf, t=rec.t, x=rec.x, z=rec.z, nu=rec.nu.astype(np.float32),
                        flux=rec.flux.astype(np.float32), force=rec.force,
                        **({} if rec.channels is None else {"channels": rec.channels.astype(np.float32)}),
                        meta=np.array(json.dumps({"source": rec.source, "x_boundary": rec.x_boundary,
                                                  "wall_seconds": rec.wall_seconds, "note": rec.note,
                                                  "digest": digest})))
    from ..atomic import write_bytes

    write_bytes(path, buf.getvalue())


def load_record(path: Path, digest: str | None = None) -> SourceRecord | None:
    """A saved record (None if missing, unreadable, or made from another config than ``digest``)."""
    try:
        with np.load(path) as z:
            meta = json.loads(str(z["meta"]))
            if digest is not None and meta.get("digest") != digest:
                return None
            return SourceRecord(meta["source"], z["t"], z["x"], z["z"], z["nu"].astype(float),
                                z["flux"].astype(float), z["force"], float(meta["wall_seconds"]),
                                meta["x_boundary"], meta.get("note", "") + " (saved record)",
                                z["channels"].astype(float) if "channels" in z.files else None)
    except (OSError, KeyError, ValueError, json.JSONDecodeError):
        return None


def _brief(plan: Plan, m: dict) -> str:
    if plan.study == "waves":
        return (f"f/2 amplitude {m['subharmonic_amplitude']:.3g} D, wavelength {m['wavelength']:.3g} D, "
                f"period doubling {m['period_doubling']:.3g}")
    return (f"inversion {m['density_inversion']:.3g}, convection {m['convection_strength']:.3g} "
            f"(persistence {m['convection_persistence']:.2f}), rolls {m['rolls']}")


def onsets_of(plan: Plan, points: list[dict]) -> dict:
    """Per frequency and source: the onset (first scanned value from which the state
    holds at every larger value; None: not reached) of each state, and the wavelengths."""
    flags = (("waves", "doubled") if plan.study == "waves" else ("leidenfrost", "convection"))
    out: dict = {}
    for f in plan.frequencies:
        for src in plan.sources:
            pts = [p for p in points if p["frequency"] == f and p["source"] == src and "failed" not in p]
            vals = [p[plan.scan] for p in pts]
            d = {k: measure.onset(vals, [bool(p[k]) for p in pts]) for k in flags}
            d["measured"] = sorted(vals)  # the onset is within these (failed runs left out)
            if plan.study == "waves":
                d["wavelengths"] = {str(p[plan.scan]): p["wavelength"] for p in pts}
            else:
                d["rolls"] = {str(p[plan.scan]): p["rolls"] for p in pts}
            d["failed"] = {str(p[plan.scan]): p["failed"] for p in points
                           if p["frequency"] == f and p["source"] == src and "failed" in p}
            out.setdefault(f"{f:g} Hz", {})[src] = d
    return out


def _clean(o):
    """JSON-safe copy: NaN/inf -> None, numpy scalars -> Python."""
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, (np.floating, float)):
        x = float(o)
        return x if math.isfinite(x) else None
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.bool_):
        return bool(o)
    return o
