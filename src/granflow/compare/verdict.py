"""Numbers -> claims: agreement figures and the automatic verdict per claim of the paper.

Everything here is pure (dicts and numpy in, dicts out) so it is unit-tested on synthetic
numbers. The thresholds are a dataclass whose defaults are documented in docs/reproduce.md.

Claims (the paper's §Results):

* ``freefall_new``: free fall, the new condition follows the particles (t50, t90 within the
  time tolerance, no tension).
* ``freefall_old``: free fall, the old condition holds the layer to the lid: it lags the
  particles (t90 later by more than the tolerance) and pulls on the grains (min a_b below
  minus the tension tolerance).
* ``vibrated_new``: vibrated, the new condition leaves the plate like the particles
  (take-off and landing phase within the phase tolerance of the particles' per-cycle mean,
  SPEC §7: the continuum is deterministic, so it is compared with the mean cycle, the
  pooled value shown beside it; and the layer really leaves: the volume fraction next to
  the plate empties).
* ``vibrated_old``: vibrated, the old condition sticks: the layer never empties the region
  next to the plate, and the plate pulls (min a_b below minus the tension tolerance).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

SOURCES = ("experiment", "new", "old")
SOURCE_LABEL = {"experiment": "particles (experiment stand-in)", "new": "continuum, new BC",
                "old": "continuum, old BC", "bouncing_ball": "inelastic bouncing ball"}


@dataclass(frozen=True)
class Thresholds:
    """Verdict thresholds (docs/reproduce.md, 'Verdict')."""

    #: passage times agree within this [s]: the 5 ms top-hat that smooths a_b, i.e. the
    #: time resolution the analysis claims (6 camera frames at 840 Hz)
    time_tol: float = 5e-3
    #: take-off / landing phases agree within this [cycles]: the same 5 ms at 10 Hz
    phase_tol: float = 0.05
    #: ... or within this many standard errors of the particles, whichever is larger
    n_stderr: float = 2.0
    #: a_b below -tension_tol [g] is tension (the take-off threshold of SPEC §7)
    tension_tol: float = 0.05
    #: the layer has left the plate if nu next to the plate (lowest plate_layer D) drops below
    #: this fraction of its maximum over the cycle
    release_ratio: float = 0.1
    plate_layer: float = 1.0  # D

    def as_dict(self) -> dict:
        return asdict(self)


def _as_float(x) -> float:
    """``float(x)``, NaN for None or anything not a number."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        return float("nan")
    return v


def _all_finite(*xs) -> bool:
    return all(math.isfinite(_as_float(x)) for x in xs)


def plate_emptying(ds, layer_diameters: float = 1.0) -> dict:
    """nu averaged over the lowest ``layer_diameters`` D above the plate, over one cycle.

    ``ds`` is a vibrated dataset in the plate frame (one cycle: a particle field or the
    continuum's last cycle). Returns min, max and their ratio (0: the plate region empties,
    the layer has left; ~1: it stays packed).
    """
    D = float(ds.attrs.get("diameter_mm", 3.175))
    z = ds.z.values
    sel = z <= layer_diameters * D
    if not sel.any():
        sel = z <= z.min()
    nu = np.asarray(ds.nu.values, float)[:, sel]
    prof = np.nanmean(nu, axis=1)
    lo, hi = float(np.nanmin(prof)), float(np.nanmax(prof))
    return {"nu_plate_min": lo, "nu_plate_max": hi,
            "nu_plate_ratio": lo / hi if hi > 0 else float("nan")}


#: fields compared between each model and the particles (SPEC §10 names)
FIELD_NAMES = ("nu", "w", "T")
#: w and T are compared only where the particles' nu is at least this (in the dilute fringe
#: the temperature is ill-determined in both models: docs/reproduce.md)
FIELD_NU_MIN = 0.05


def _on_grid(src, name: str, x_target: np.ndarray, z_target: np.ndarray, x_src: np.ndarray) -> np.ndarray:
    """``src[name]`` (x, z) linearly interpolated onto (x_target, z_target); NaN outside."""
    from scipy.interpolate import RegularGridInterpolator

    o = np.argsort(x_src, kind="stable")
    xs, vals = x_src[o], np.asarray(src[name].values, float)[o]
    xs, keep = np.unique(xs, return_index=True)
    vals = vals[keep]
    f = RegularGridInterpolator((xs, src.z.values), vals, bounds_error=False, fill_value=np.nan)
    X, Z = np.meshgrid(x_target, z_target, indexing="ij")
    return f(np.stack([X.ravel(), Z.ravel()], axis=1)).reshape(X.shape)


def field_distances(particles, model, names=FIELD_NAMES, nu_min: float = FIELD_NU_MIN,
                    model_window=None) -> dict:
    """L1 distance of each field between a model and the particles, normalised by the
    particles' L1: sum |model - particles| / sum |particles| over the particle grid.

    Vibrated: over (phase, z) of the particles' phase bins, the model's ``model_window`` (its
    last cycle, phase from that cycle's start) interpolated onto them; free fall: over (time, z)
    where both exist. nu is compared wherever the particles have a value; w and T only where
    the particles' nu >= ``nu_min``. NaN if a field is missing on either side.
    """
    vib = particles.attrs.get("scenario") == "vibrated"
    if "z" not in particles.coords or "nu" not in particles:
        return {name: float("nan") for name in names}
    m = model_window if model_window is not None else model
    if vib:
        xp = particles.phase.values
        xm = m.phase.values
    else:
        xp = particles.time.values
        xm = m.time.values
    zp = particles.z.values
    nu_p = np.asarray(particles.nu.values, float)
    out: dict = {}
    for name in names:
        if name not in particles or name not in m or "z" not in m.coords:
            out[name] = float("nan")
            continue
        p = np.asarray(particles[name].values, float)
        q = _on_grid(m, name, xp, zp, xm)
        ok = np.isfinite(p) & np.isfinite(q)
        if name != "nu":
            ok &= np.nan_to_num(nu_p) >= nu_min
        den = float(np.abs(p[ok]).sum())
        out[name] = float(np.abs(q[ok] - p[ok]).sum() / den) if ok.any() and den > 0 else float("nan")
    return out


def mean_sem_n(values) -> tuple[float, float, int]:
    """(mean, standard error of the mean, n) over the finite values (SE NaN for n < 2)."""
    v = np.asarray([_as_float(x) for x in values], float)
    v = v[np.isfinite(v)]
    n = int(v.size)
    if n == 0:
        return float("nan"), float("nan"), 0
    se = float(np.std(v, ddof=1) / math.sqrt(n)) if n > 1 else float("nan")
    return float(v.mean()), se, n


def agreement(summary: dict) -> dict:
    """Differences (model - particles) per scenario and key, for new and old."""
    keys = {"freefall": ("t50", "t90", "min_a_b"),
            "vibrated": ("takeoff_phase", "landing_phase", "flight_fraction", "min_a_b",
                         "takeoff_phase_pooled", "landing_phase_pooled", "flight_fraction_pooled")}
    out: dict = {}
    exp = summary.get("experiment", {})
    for src in ("new", "old"):
        d: dict = {}
        for scen, ks in keys.items():
            e = exp.get(scen, {})
            m = summary.get(src, {}).get(scen, {})
            d[scen] = {k: _as_float(m.get(k)) - _as_float(e.get(k)) for k in ks}
        out[f"{src}_minus_experiment"] = d
    return out


def _verdict(claim: str, title: str, checks: list[tuple[str, bool | None]]) -> dict:
    """checks: (text, passed); passed None = a number was missing."""
    if any(p is None for _, p in checks):
        status = "undetermined"
    elif all(p for _, p in checks):
        status = "confirmed"
    else:
        status = "not confirmed"
    return {"claim": claim, "title": title, "status": status,
            "checks": [{"text": t, "passed": p} for t, p in checks]}


def _op(ok: bool | None, yes: str, no: str) -> str:
    """The comparison a check's text shows: ``yes`` if it held, ``no`` if not, and "not
    compared with" when a number was missing (ok is None)."""
    return "not compared with" if ok is None else yes if ok else no


def _ms_text(x: float) -> str:
    """A time [s] as text in ms."""
    return "n/a" if not math.isfinite(x) else f"{1e3 * x:.1f} ms"


def _phase_text(x: float) -> str:
    """A phase [cycles] as text."""
    return "n/a" if not math.isfinite(x) else f"{x:.3f}"


def verdicts(summary: dict, th: Thresholds = Thresholds()) -> list[dict]:
    """The automatic verdict per claim, computed from the summary numbers."""

    def value(src, scen, k):
        return _as_float(summary.get(src, {}).get(scen, {}).get(k))

    def particle_sem(scen, k):
        return _as_float(summary.get("experiment", {}).get(scen, {}).get("stderr", {}).get(k))

    out = []

    # --- free fall: new follows the particles
    checks = []
    for k in ("t50", "t90"):
        e, n = value("experiment", "freefall", k), value("new", "freefall", k)
        sem = particle_sem("freefall", k)
        tol = max(th.time_tol, th.n_stderr * sem) if _all_finite(sem) else th.time_tol
        ok = abs(n - e) <= tol if _all_finite(e, n) else None
        checks.append((f"{k}: new {_ms_text(n)} vs particles {_ms_text(e)}, "
                       f"|difference| {_ms_text(abs(n - e))} {_op(ok, '<=', '>')} tolerance {_ms_text(tol)}", ok))
    mn, me = value("new", "freefall", "min_a_b"), value("experiment", "freefall", "min_a_b")
    ok = mn >= -th.tension_tol if _all_finite(mn) else None
    checks.append((f"no tension: min a_b new {mn:.3f} g (particles {me:.3f} g) "
                   f"{_op(ok, '>=', '<')} -{th.tension_tol:g} g", ok))
    out.append(_verdict("freefall_new", "Free fall: the new condition follows the particles", checks))

    # --- free fall: old lags and pulls
    checks = []
    e, o = value("experiment", "freefall", "t90"), value("old", "freefall", "t90")
    if _all_finite(e) and not _all_finite(o):
        checks.append((f"t90: old never reaches 90 % in its record (particles {_ms_text(e)}): lags", True))
    else:
        lag = o - e
        ok = (lag > th.time_tol) if _all_finite(e, o) else None
        checks.append((f"t90 lag: old {_ms_text(o)} - particles {_ms_text(e)} = {_ms_text(lag)} "
                       f"{_op(ok, '>', '<=')} {_ms_text(th.time_tol)}", ok))
    mo = value("old", "freefall", "min_a_b")
    ok = mo < -th.tension_tol if _all_finite(mo) else None
    checks.append((f"tension: min a_b old {mo:.3f} g {_op(ok, '<', '>=')} -{th.tension_tol:g} g "
                   f"(particles {me:.3f} g)", ok))
    out.append(_verdict("freefall_old", "Free fall: the old condition holds the layer to the lid (lags, pulls)",
                        checks))

    # --- vibrated: new leaves the plate like the particles
    checks = []
    for k, name in (("takeoff_phase", "take-off"), ("landing_phase", "landing")):
        e, n = value("experiment", "vibrated", k), value("new", "vibrated", k)
        pooled = value("experiment", "vibrated", f"{k}_pooled")
        sem = particle_sem("vibrated", k)
        tol = max(th.phase_tol, th.n_stderr * sem) if _all_finite(sem) else th.phase_tol
        ok = abs(n - e) <= tol if _all_finite(e, n) else None
        checks.append((f"{name} phase: new {_phase_text(n)} vs particles' per-cycle mean {_phase_text(e)} "
                       f"(± {_phase_text(sem)} s.e.; pooled {_phase_text(pooled)}), |difference| "
                       f"{_phase_text(abs(n - e))} {_op(ok, '<=', '>')} tolerance {_phase_text(tol)}", ok))
    rn, re_ = value("new", "vibrated", "nu_plate_ratio"), value("experiment", "vibrated", "nu_plate_ratio")
    ok = rn < th.release_ratio if _all_finite(rn) else None
    checks.append((f"the layer leaves the plate: min/max of nu within {th.plate_layer:g} D of the plate "
                   f"new {rn:.3f} {_op(ok, '<', '>=')} {th.release_ratio:g} (particles {re_:.3f})", ok))
    out.append(_verdict("vibrated_new", "Vibrated: the new condition leaves the plate like the particles", checks))

    # --- vibrated: old sticks
    checks = []
    ro = value("old", "vibrated", "nu_plate_ratio")
    ok = ro >= th.release_ratio if _all_finite(ro) else None
    checks.append((f"never releases: min/max of nu within {th.plate_layer:g} D of the plate old {ro:.3f} "
                   f"{_op(ok, '>=', '<')} {th.release_ratio:g}", ok))
    rel = value("old", "vibrated", "released")
    if _all_finite(rel):
        checks.append((f"contact state: the old wall {'released' if rel else 'never released'} "
                       f"(tension from phase {_phase_text(value('old', 'vibrated', 'tension_start'))} to "
                       f"{_phase_text(value('old', 'vibrated', 'tension_end'))})", not bool(rel)))
    mo, me = value("old", "vibrated", "min_a_b"), value("experiment", "vibrated", "min_a_b")
    ok = mo < -th.tension_tol if _all_finite(mo) else None
    checks.append((f"tension: min a_b old {mo:.3f} g {_op(ok, '<', '>=')} -{th.tension_tol:g} g "
                   f"(particles {me:.3f} g)", ok))
    out.append(_verdict("vibrated_old", "Vibrated: the old condition sticks to the plate (no release, tension)",
                        checks))
    return out


def closer(summary: dict) -> dict:
    """Which model is closer to the particles, per scenario and key (informational)."""
    ag = agreement(summary)
    out: dict = {}
    for scen, ks in (("freefall", ("t50", "t90")), ("vibrated", ("takeoff_phase", "landing_phase"))):
        out[scen] = {}
        for k in ks:
            dn = abs(ag["new_minus_experiment"][scen][k])
            do = abs(ag["old_minus_experiment"][scen][k])
            if not (math.isfinite(dn) or math.isfinite(do)):
                out[scen][k] = "n/a"
            elif not math.isfinite(do) or (math.isfinite(dn) and dn < do):
                out[scen][k] = "new"
            elif dn == do:
                out[scen][k] = "tie"
            else:
                out[scen][k] = "old"
    return out
