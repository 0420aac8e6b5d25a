"""Observables shared by continuum and particles (SPEC §7): one definition for both.

Plain numpy functions over uniformly sampled time series: flight events, tension intervals,
passage times, the transient rule (:func:`transient_cycles`, the one rule of ``granflow
dem``, ``granflow fields`` and ``granflow reproduce``), the statistics of per-cycle events
(:func:`event_stats`), and ``last_cycle``, the one selection of a run dataset's last cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .signal import tophat
from .units import G_SI


def flight_events(time: np.ndarray, a_b: np.ndarray, period: float, smoothing: float = 5e-3,
                  takeoff: float = 0.05, landing: float = 0.25, phase0: float = 0.0) -> pd.DataFrame:
    """Take-off and landing phase per drive cycle from a_b [g] (SPEC §7).

    a_b is smoothed with a ``smoothing`` s top-hat; take-off is where it drops below
    ``takeoff`` g, landing where it next rises above ``landing`` g (hysteresis). Phase 0 is
    where the plunger emerges (time ``phase0``). Rows: one per cycle that has a take-off;
    ``landing_phase`` is measured from the same cycle's start (may exceed 1 if the layer
    lands in the next cycle), NaN if it never lands in the record. ``flight_fraction`` is
    (landing - takeoff) phase.
    """
    t = np.asarray(time, float)
    if t.size < 3:
        return pd.DataFrame(columns=["cycle", "takeoff_phase", "landing_phase", "flight_fraction"])
    dt = float(np.median(np.diff(t)))
    a = tophat(np.asarray(a_b, float), dt, smoothing)
    phase_abs = (t - phase0) / period
    rows = []
    airborne = a[0] < takeoff
    t_off = None
    for i in range(1, t.size):
        if not airborne and a[i] < takeoff <= a[i - 1]:
            f = (a[i - 1] - takeoff) / (a[i - 1] - a[i])
            t_off = phase_abs[i - 1] + f * (phase_abs[i] - phase_abs[i - 1])
            airborne = True
        elif airborne and a[i] > landing >= a[i - 1]:
            f = (landing - a[i - 1]) / (a[i] - a[i - 1])
            t_on = phase_abs[i - 1] + f * (phase_abs[i] - phase_abs[i - 1])
            if t_off is not None:
                c = math.floor(t_off)
                rows.append((c, t_off - c, t_on - c, t_on - t_off))
            airborne = False
            t_off = None
    if t_off is not None:
        c = math.floor(t_off)
        rows.append((c, t_off - c, float("nan"), float("nan")))
    return pd.DataFrame(rows, columns=["cycle", "takeoff_phase", "landing_phase", "flight_fraction"])


@dataclass(frozen=True)
class Transient:
    """Result of the transient rule on one record: cycles dropped, complete cycles, whether
    the cycle-to-cycle change fell within the tolerance, and the changes [length unit]."""

    dropped: int
    n_cycles: int
    settled: bool
    changes: tuple[float, ...]

    @property
    def analysed(self) -> int:
        return max(0, self.n_cycles - self.dropped)


def cycle_means(time: np.ndarray, values: np.ndarray, frequency: float) -> np.ndarray:
    """Mean of ``values`` over each complete drive cycle c (c/f <= t < (c+1)/f) of the record
    (complete: sampled up to one sample interval before its end)."""
    t = np.asarray(time, float)
    v = np.asarray(values, float)
    if t.size == 0:
        return np.zeros(0)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    n = max(0, int(math.floor((t[-1] + dt) * frequency + 1e-6)))  # cycle c complete if sampled to (c+1)/f - dt
    if n > 4 * t.size + 1000:  # cycles counted from t = 0 (the drive's start)
        from .errors import InputError

        raise InputError(f"a record of {t.size} samples ends at t = {t[-1]:.6g} s, {n} drive cycles after "
                         "t = 0: times (frame numbers) must count from the start of the drive")
    c = np.floor(t * frequency + 1e-9).astype(np.int64)
    ok = (c >= 0) & (c < n) & np.isfinite(v)
    s = np.bincount(c[ok], weights=v[ok], minlength=n)[:n]
    k = np.bincount(c[ok], minlength=n)[:n].astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(k > 0, s / np.where(k > 0, k, 1.0), np.nan)


def transient_cycles(time: np.ndarray, z_cm: np.ndarray, frequency: float, minimum: int,
                     tolerance: float) -> Transient:
    """The transient rule (SPEC §7; docs/analysis.md, "Transient").

    h_c is the mean centre-of-mass height over complete cycle c (t = 0 where the drive
    starts). The first periodic cycle is the first c with |h_{c+1} - h_c| <= ``tolerance``
    (same unit as ``z_cm``): the first of two consecutive cycles that agree; cycles
    0 .. max(``minimum``, c) - 1 are dropped.
    If no cycle meets the tolerance, ``minimum`` cycles are dropped and ``settled`` is False
    (the caller reports it).
    """
    h = cycle_means(time, z_cm, frequency)
    d = np.abs(np.diff(h))
    hit = np.nonzero(d <= tolerance)[0]
    settled = bool(hit.size)
    first = int(hit[0]) if settled else 0
    return Transient(max(int(minimum), first), int(h.size), settled, tuple(float(x) for x in d))


def event_stats(values) -> dict[str, float]:
    """mean, SD (ddof 1), SE = SD/sqrt(n) and n over the finite ``values`` (NaN where undefined)."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    n = int(v.size)
    mean = float(v.mean()) if n else float("nan")
    sd = float(v.std(ddof=1)) if n > 1 else float("nan")
    return {"mean": mean, "sd": sd, "se": sd / math.sqrt(n) if n > 1 else float("nan"), "n": n}


def tension_interval(phase: np.ndarray, a_b: np.ndarray) -> dict[str, float]:
    """Where a wall pulls (a_b < 0) within one cycle sampled at ``phase`` [0, 1).

    Returns ``tension_start`` and ``tension_end`` (phases of the longest run of a_b < 0,
    cyclically; the end may exceed 1) and ``tension_fraction`` (the fraction of the samples,
    i.e. of the cycle for uniform sampling, with a_b < 0); NaN start/end and 0 if none.
    """
    o = np.argsort(np.asarray(phase, float), kind="stable")
    ph = np.asarray(phase, float)[o]
    neg = np.asarray(a_b, float)[o] < 0.0
    n = ph.size
    out = {"tension_start": float("nan"), "tension_end": float("nan"),
           "tension_fraction": float(neg.mean()) if n else float("nan")}
    if n == 0 or not neg.any():
        return out
    if neg.all():
        return dict(out, tension_start=0.0, tension_end=1.0)
    # start the scan at a sample that is not in tension, so runs do not wrap
    s0 = int(np.nonzero(~neg)[0][0])
    idx = (np.arange(n) + s0) % n
    best, run_start, best_len = None, None, 0
    for k in range(n + 1):
        inside = k < n and neg[idx[k]]
        if inside and run_start is None:
            run_start = k
        elif not inside and run_start is not None:
            if k - run_start > best_len:
                best, best_len = (run_start, k - 1), k - run_start
            run_start = None
    a, b = idx[best[0]], idx[best[1]]
    dph = 1.0 / n
    start = ph[a] - 0.5 * dph
    end = ph[b] + 0.5 * dph
    if end < start:
        end += 1.0
    return dict(out, tension_start=float(start % 1.0), tension_end=float(end - (start - start % 1.0)))


def passage_times(time: np.ndarray, flux: np.ndarray, total: float,
                  levels: tuple[float, ...] = (0.5, 0.9), t_start: float = 0.0) -> dict[float, float]:
    """Times [s] at which the fractions ``levels`` of ``total`` particles have crossed the line.

    ``flux`` is particles per second (downward positive), integrated from ``t_start`` with
    the trapezoid rule; NaN for a level never reached.
    """
    t = np.asarray(time, float)
    j = np.asarray(flux, float)
    keep = t >= t_start
    t, j = t[keep], j[keep]
    out: dict[float, float] = {}
    if t.size < 2:
        return {lv: float("nan") for lv in levels}
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (j[1:] + j[:-1]) * np.diff(t))]) / total
    for lv in levels:
        idx = np.nonzero(cum >= lv)[0]
        if idx.size == 0:
            out[lv] = float("nan")
            continue
        k = int(idx[0])
        if k == 0:
            out[lv] = float(t[0])
        else:
            f = (lv - cum[k - 1]) / (cum[k] - cum[k - 1])
            out[lv] = float(t[k - 1] + f * (t[k] - t[k - 1]))
    return out


def inelastic_ball(t: np.ndarray, zp: np.ndarray, vp: np.ndarray, ap: np.ndarray,
                   g: float) -> tuple[np.ndarray, list[tuple[float, float]]]:
    """A completely inelastic ball on a plate sampled at times ``t``.

    ``zp``, ``vp``, ``ap`` are the plate's position, velocity and acceleration at ``t``, ``g``
    gravity, all in one unit system (e.g. mm, s). The ball starts on the plate and moves
    with it; it takes off at the first sample where the plate decelerates faster than g
    (ap < -g), flies ballistically (exactly: z = z_off + v_off tau - g tau^2 / 2) and lands,
    sticking, at the first sample where it is at or below the plate. Returns the ball height
    per sample and the (take-off, landing) times of every completed flight.
    """
    z = np.empty_like(np.asarray(t, float))
    on, t_off, z_off, v_off = True, 0.0, zp[0], vp[0]
    events: list[tuple[float, float]] = []
    for i in range(z.size):
        if on:
            zl = zp[i]
            if ap[i] < -g:
                on, t_off, z_off, v_off = False, t[i], zp[i], vp[i]
        else:
            tau = t[i] - t_off
            zl = z_off + v_off * tau - 0.5 * g * tau * tau
            if zl <= zp[i]:
                on, zl = True, zp[i]
                events.append((t_off, t[i]))
        z[i] = zl
    return z, events


def bouncing_ball_flight(gamma: float, drive=None, frequency: float = 10.0, cycles: int = 60,
                         g: float = G_SI) -> dict[str, float]:
    """Completely inelastic bouncing ball on the drive: take-off, landing, flight fraction.

    The ball sticks to the plate on landing and leaves when the plate's acceleration drops
    below -g. ``drive`` is a PlateDrive (its processed acceleration is used, as the
    continuum uses it); without it the ideal half-sine of ``gamma`` is used. Integrated
    until periodic; returns the last cycle's phases.
    """
    from .drive import synthesised_drive

    if drive is None:
        drive = synthesised_drive(gamma, frequency, sample_rate=frequency * 2000, smoothing=0.0, g=g)
    period = 1.0 / drive.frequency
    n = 4000
    dt = period / n
    # plate velocity/position from the processed acceleration (double integration, periodic)
    ts = np.arange(n * cycles) * dt
    ap = drive.acceleration(ts) * 1e-3  # m/s^2
    vp = np.cumsum(ap) * dt
    vp -= vp[:n].mean()
    zp = np.cumsum(vp) * dt
    _, events = inelastic_ball(ts, zp, vp, ap, g)
    if not events:
        return {"takeoff_phase": float("nan"), "landing_phase": float("nan"), "flight_fraction": 0.0}
    t_off, t_on = events[-1]
    c = math.floor(t_off / period)
    return {"takeoff_phase": t_off / period - c, "landing_phase": t_on / period - c,
            "flight_fraction": (t_on - t_off) / period}


def last_cycle(ds):
    """The last full drive cycle [1/frequency s] of a vibrated run dataset; a phase-binned
    particle field (or a run without a drive frequency) is returned as it is."""
    if "frequency" not in ds.attrs or ds.attrs.get("source") == "particles":
        return ds
    f = float(ds.attrs["frequency"])
    t = ds.time.values
    t_end = t[-1]
    start = np.floor(t_end * f + 1e-9) / f - 1.0 / f
    sel = (t >= start - 1e-9) & (t <= start + 1.0 / f + 1e-9)
    return ds.isel(time=np.nonzero(sel)[0])
