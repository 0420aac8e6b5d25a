"""Key figures of a run or fields dataset (SPEC §7, §10 ``summary.json`` keys).

One definition for continuum runs, particle fields, sweep points and ``granflow reproduce``.
``summarize_run(ds, cfg)`` takes the event thresholds and smoothing from the run's
``analysis`` section. Keys (NaN where undefined):

* ``takeoff_phase``, ``landing_phase``, ``flight_fraction`` [cycles]: the **per-cycle**
  reduction (SPEC §7). Particles: the mean over every analysed cycle of every repeat of the
  events of each cycle's own a_b (the wall force where recorded, else the centre of mass);
  ``*_sd``, ``*_se``, ``*_n`` beside each. Continuum (deterministic): the last cycle (n = 1).
* ``takeoff_phase_pooled``, ``landing_phase_pooled``, ``flight_fraction_pooled``: the
  **pooled** reduction, the paper's method: the events of the phase-binned average a_b
  (particles); for the continuum the same last cycle (one periodic cycle pools to itself).
* ``period_cycles``: the period k the run was reported with (continuum vibrated; NaN
  otherwise) and ``period``: a list of the last k cycles, each a dict with ``cycle`` (its
  index, 0 = the first drive cycle), ``of_period`` (1..k) and the ``takeoff_phase``,
  ``landing_phase``, ``flight_fraction`` of the flight taking off in it (NaN where none does:
  a flight longer than a cycle). A period-k state is so reported cycle by cycle, not averaged;
  ``takeoff_phase`` etc. above are those of the last flight of the period.
* ``released`` (1/0): did the reference wall release? Continuum: its contact state
  (``contact_bottom`` falls below 0.5 in the analysed cycle); particles: the a_b events
  themselves (grains cannot be pulled, so a_b below the take-off threshold is a release).
  Take-off, landing and flight (both reductions) are NaN for a wall that never released.
* ``tension_start``, ``tension_end``, ``tension_fraction``: the interval of the analysed
  cycle where the smoothed a_b < 0 (the wall pulls; ``observables.tension_interval``).
* ``min_a_b`` [g]; free fall: ``t50``, ``t90`` [s], the times at which 50 % and 90 % of the
  mass has passed the flux line.
* particles with a wall force also: ``takeoff_phase_cm`` etc. (per-cycle means from the
  centre of mass) and ``takeoff_phase_force_minus_cm`` etc. (mean of the per-cycle
  differences), with ``*_sd`` beside.
"""

from __future__ import annotations

import math

import numpy as np

from .observables import event_stats, flight_events, passage_times, tension_interval
from .signal import tophat

EVENTS = ("takeoff_phase", "landing_phase", "flight_fraction")
KEYS = (EVENTS + ("min_a_b", "t50", "t90", "released", "tension_start", "tension_end", "tension_fraction",
                  "period_cycles")
        + tuple(f"{k}_pooled" for k in EVENTS)
        + tuple(f"{k}_{x}" for k in EVENTS for x in ("sd", "se", "n")))
CM_KEYS = (tuple(f"{k}_cm" for k in EVENTS) + tuple(f"{k}_cm_sd" for k in EVENTS)
           + tuple(f"{k}_force_minus_cm" for k in EVENTS) + tuple(f"{k}_force_minus_cm_sd" for k in EVENTS))
#: a continuum wall has released where its contact fraction falls below this
RELEASED_CONTACT = 0.5


def _nan() -> float:
    return float("nan")


def _events_periodic(phase: np.ndarray, a_b: np.ndarray, frequency: float, smoothing: float,
                     takeoff: float, landing: float):
    """Flight events of one phase-binned cycle: tile it three times, keep the middle cycle."""
    o = np.argsort(phase, kind="stable")
    ph, a = phase[o], a_b[o]
    t = np.concatenate([ph, ph + 1, ph + 2]) / frequency
    ev = flight_events(t, np.tile(a, 3), 1.0 / frequency, smoothing, takeoff, landing)
    return ev[ev.cycle == 1]


def _smoothed_periodic(phase: np.ndarray, a: np.ndarray, frequency: float, smoothing: float) -> np.ndarray:
    o = np.argsort(phase, kind="stable")
    dt = 1.0 / (frequency * max(len(a), 1))
    out = np.empty_like(np.asarray(a, float))
    out[o] = tophat(np.asarray(a, float)[o], dt, smoothing, periodic=True)
    return out


def _set_events(out: dict, r, suffix: str = "") -> None:
    for k in EVENTS:
        out[k + suffix] = float(r[k])


def _particles_vibrated(ds, a, f, smoothing, takeoff, landing, out: dict) -> None:
    ph = ds.phase.values
    pooled = _events_periodic(ph, a, f, smoothing, takeoff, landing)
    has_cycles = "takeoff_phase" in ds and ds.takeoff_phase.size > 0
    out["released"] = 1.0 if (len(pooled) or has_cycles) else 0.0
    if len(pooled):
        _set_events(out, pooled.iloc[-1], "_pooled")
    if not has_cycles:
        for k in EVENTS:
            out[f"{k}_n"] = 0.0
    else:
        for k in EVENTS:
            st = event_stats(ds[k].values)
            out[k], out[f"{k}_sd"], out[f"{k}_se"], out[f"{k}_n"] = st["mean"], st["sd"], st["se"], float(st["n"])
            if f"{k}_cm" in ds and ds[k].attrs.get("source") != "centre of mass":
                cm = ds[f"{k}_cm"].values
                out[f"{k}_cm"] = event_stats(cm)["mean"]
                out[f"{k}_cm_sd"] = event_stats(cm)["sd"]
                d = event_stats(ds[k].values - cm)
                out[f"{k}_force_minus_cm"], out[f"{k}_force_minus_cm_sd"] = d["mean"], d["sd"]
    out.update(tension_interval(ph, _smoothed_periodic(ph, a, f, smoothing)))
    out["min_a_b"] = float(np.nanmin(a))


def _continuum_vibrated(ds, t, a, f, smoothing, takeoff, landing, out: dict) -> None:
    ev_all = flight_events(t, a, 1.0 / f, smoothing, takeoff, landing)
    n_cyc = int(math.floor(t[-1] * f + 1e-9))
    last = n_cyc - 1
    # the last full cycle that has a take-off (landing may fall in the next one)
    ev = ev_all[ev_all.cycle <= last]
    if len(ev):
        ev = ev[ev.cycle == ev.cycle.max()]
    sel = (t >= last / f - 1e-9) & (t <= (last + 1) / f + 1e-9)
    if "contact_bottom" in ds:
        released = bool(np.nanmin(ds.contact_bottom.values[sel]) < RELEASED_CONTACT)
    else:  # no contact state recorded: the a_b events decide, as for particles
        released = bool(len(ev))
    out["released"] = 1.0 if released else 0.0
    if released and len(ev):
        r = ev.iloc[-1]
        _set_events(out, r)
        _set_events(out, r, "_pooled")
        for k in EVENTS:
            out[f"{k}_n"] = 1.0
    k = int(ds.attrs.get("period_cycles", 0))
    if k >= 1:  # every cycle of the reported period, in cycle order (the last is the one above)
        out["period_cycles"] = float(k)
        out["period"] = _period_cycles(ev_all, n_cyc, k, released)
    one = sel & (t < (last + 1) / f - 1e-9)
    dt = float(np.median(np.diff(t)))
    out.update(tension_interval((t[one] * f) % 1.0, tophat(a, dt, smoothing)[one]))
    out["min_a_b"] = float(np.nanmin(a[sel]))


def _period_cycles(ev, n_cyc: int, k: int, released: bool) -> list[dict]:
    """The last ``k`` full cycles of a period-k run: for each, its index in the run
    (``cycle``, 0 = the first drive cycle), its place in the period (``of_period``, 1..k) and
    the flight taking off in it (NaN where none takes off: a flight longer than a cycle)."""
    rows = []
    for i, c in enumerate(range(n_cyc - k, n_cyc)):
        row = {"cycle": float(c), "of_period": float(i + 1)}
        e = ev[ev.cycle == c] if released else ev.iloc[:0]
        for key in EVENTS:
            row[key] = float(e[key].iloc[-1]) if len(e) else _nan()
        rows.append(row)
    return rows


def summarize(ds, smoothing: float = 5e-3, takeoff: float = 0.05, landing: float = 0.25,
              n_balls: float | None = None) -> dict:
    """Summary dict of a dataset (continuum run, particle fields): NaN where undefined.

    ``smoothing`` [s]: top-hat width for a_b before timing; ``takeoff`` / ``landing`` [g]:
    the a_b thresholds of the flight events; ``n_balls``: the total for the passage times
    (default: the dataset's ``N`` or ``n_balls`` attribute). Keys: see the module doc.
    """
    out = {k: _nan() for k in KEYS}
    scen = ds.attrs.get("scenario")
    a_name = "a_b" if "a_b" in ds else "a_b_cm"
    t = ds.time.values
    a = ds[a_name].values
    if scen == "vibrated":
        f = float(ds.attrs.get("frequency", 10.0))
        if ds.attrs.get("source") == "particles" and "phase" in ds.coords:
            if "takeoff_phase_cm" in ds and ds.takeoff_phase.attrs.get("source") != "centre of mass":
                out.update({k: _nan() for k in CM_KEYS})
            _particles_vibrated(ds, a, f, smoothing, takeoff, landing, out)
        else:
            _continuum_vibrated(ds, t, a, f, smoothing, takeoff, landing, out)
    elif scen == "freefall":
        after = t >= 0.0
        out["min_a_b"] = float(np.nanmin(a[after])) if after.any() else _nan()
        if "flux" in ds:
            total = n_balls or float(ds.attrs.get("N", ds.attrs.get("n_balls", np.nan)))
            pt = passage_times(t, ds.flux.values, total, (0.5, 0.9), t_start=0.0)
            out["t50"], out["t90"] = pt[0.5], pt[0.9]
    return out


def event_settings(analysis) -> dict[str, float]:
    """``summarize`` keywords from a config ``analysis`` section: ``smoothing`` [s],
    ``takeoff`` and ``landing`` thresholds [g]."""
    return {"smoothing": analysis.smoothing, "takeoff": analysis.takeoff_threshold,
            "landing": analysis.landing_threshold}


def summarize_run(ds, cfg) -> dict:
    """``summarize`` with the event settings of ``cfg.analysis`` and ``cfg.cell.n_balls``."""
    return summarize(ds, n_balls=cfg.cell.n_balls, **event_settings(cfg.analysis))
