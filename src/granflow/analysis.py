"""Key figures of a run or fields dataset (SPEC §10 ``summary.json`` keys).

One definition for continuum runs, particle fields, sweep points and ``granflow reproduce``:
take-off and landing phase [cycles], flight fraction [1], minimum a_b [g], and the times [s]
at which 50 % and 90 % of the mass has passed the flux line. ``summarize_run(ds, cfg)``
takes the event thresholds and smoothing from the run's ``analysis`` section.
"""

from __future__ import annotations

import math

import numpy as np

from .observables import flight_events, passage_times

KEYS = ("takeoff_phase", "landing_phase", "flight_fraction", "min_a_b", "t50", "t90")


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


def summarize(ds, smoothing: float = 5e-3, takeoff: float = 0.05, landing: float = 0.25,
              n_balls: float | None = None) -> dict:
    """Summary dict of a dataset (continuum run, particle fields): NaN where undefined.

    ``smoothing`` [s]: top-hat width for a_b before timing; ``takeoff`` / ``landing`` [g]:
    the a_b thresholds of the flight events; ``n_balls``: the total for the passage times
    (default: the dataset's ``N`` or ``n_balls`` attribute).
    """
    out = {k: _nan() for k in KEYS}
    scen = ds.attrs.get("scenario")
    a_name = "a_b" if "a_b" in ds else "a_b_cm"
    t = ds.time.values
    a = ds[a_name].values
    if scen == "vibrated":
        f = float(ds.attrs.get("frequency", 10.0))
        if ds.attrs.get("source") == "particles" and "phase" in ds.coords:
            ev = _events_periodic(ds.phase.values, a, f, smoothing, takeoff, landing)
            sel = np.ones(t.size, bool)
        else:
            ev = flight_events(t, a, 1.0 / f, smoothing, takeoff, landing)
            n_cyc = int(math.floor(t[-1] * f + 1e-9))
            last = n_cyc - 1
            # the last full cycle that has a take-off (landing may fall in the next one)
            ev = ev[ev.cycle <= last]
            if len(ev):
                ev = ev[ev.cycle == ev.cycle.max()]
            sel = (t >= last / f - 1e-9) & (t <= (last + 1) / f + 1e-9)
        if len(ev):
            r = ev.iloc[-1]
            out["takeoff_phase"] = float(r.takeoff_phase)
            out["landing_phase"] = float(r.landing_phase)
            out["flight_fraction"] = float(r.flight_fraction)
        else:
            out["flight_fraction"] = 0.0
        out["min_a_b"] = float(np.nanmin(a[sel]))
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
