"""The measures of the two studies on a :class:`~granflow.study.sources.SourceRecord`
(definitions in :mod:`granflow.fields.surface` and docs/analysis.md, "Wide cells").

Thresholds (documented, not tuned to any source):

* f/2 standing waves: the alternating surface amplitude exceeds ``WAVE_THRESHOLD`` D and
  twice the noise floor of the same frames (:func:`control_amplitude`);
* period doubling: the plate-force cycle-to-cycle rms difference exceeds
  ``DOUBLING_THRESHOLD`` of the force's rms;
* Leidenfrost state: the time-averaged profile's density inversion exceeds
  ``INVERSION_THRESHOLD`` (the densest bin at least twice as dense as the dilute gas under it);
* convection: the x-varying part of the time-averaged vertical mass flux at the layer's
  centre of mass (its mean over x removed: that is the layer's net motion) reaches
  ``CONVECTION_THRESHOLD`` sqrt(g D) times the mean nu there, and the pattern persists: the
  first and second halves of the frames correlate by more than ``PERSISTENCE_THRESHOLD``
  (a mean circulation, not the noise of a short particle record).
"""

from __future__ import annotations

import math

import numpy as np

from ..fields.surface import (density_inversion, dominant_wavelength, period_doubling, roll_count,
                              subharmonic_pattern, surface_height)
from ..units import G_SI

WAVE_THRESHOLD = 0.5  # D
DOUBLING_THRESHOLD = 0.2  # 1
INVERSION_THRESHOLD = 2.0  # 1
CONVECTION_THRESHOLD = 0.05  # sqrt(g D) * nu
PERSISTENCE_THRESHOLD = 0.5  # 1


def _cycles(rec, frequency: float, transient: int) -> tuple[np.ndarray, int]:
    """Frame indices (n_cycles, per_cycle) of whole cycles after ``transient`` cycles."""
    t = rec.t
    per = int(round(1.0 / (frequency * np.median(np.diff(t)))))
    start = int(np.searchsorted(t, transient / frequency - 1e-9))
    n = (len(t) - start) // per
    return start + np.arange(n * per).reshape(n, per), per


def control_amplitude(h_strobe: np.ndarray) -> float:
    """The f/2 estimator with the signs + + - - (period 4 cycles) instead of + -: blind to an
    f/2 wave and to a steady pattern, it measures the noise floor of the same frames (NaN
    with fewer than 4 cycles). Waves count only where the f/2 amplitude is twice this."""
    hs = np.asarray(h_strobe, float)
    n = hs.shape[0] - hs.shape[0] % 4
    if n < 4:
        return math.nan
    d = hs[:n] - hs[:n].mean(axis=-1, keepdims=True)
    sign = np.where((np.arange(n) // 2) % 2 == 0, 1.0, -1.0)[:, None]
    a = (sign * d).mean(axis=0)
    return float(np.sqrt(np.mean(a * a)))


#: h is taken on nu averaged over SURFACE_WINDOW x SURFACE_WINDOW bins (1 D each): a lone
#: ball fills most of a 1 D bin (nu ~ 0.8, like the bed), but only ~0.09 of a 3 D x 3 D window
SURFACE_WINDOW = 3


def smoothed(nu: np.ndarray, window: int = SURFACE_WINDOW) -> np.ndarray:
    """Running mean of maps (..., z, x) over ``window`` bins in z and x (edges: nearest)."""
    from scipy.ndimage import uniform_filter

    size = (1,) * (nu.ndim - 2) + (window, window)
    return uniform_filter(np.nan_to_num(np.asarray(nu, float)), size=size, mode="nearest")


def heights(rec) -> np.ndarray:
    """h(t, x) [D] of a record: where nu, averaged over 3 D x 3 D, first reaches half the
    column's bulk (the same definition for every source)."""
    return surface_height(smoothed(rec.nu), rec.z)


def x_variation(rec, frequency: float, transient: int = 0) -> dict:
    """How the layer's x-variation evolves: per whole cycle n after ``transient``, A_n =
    the rms over the cycle's frames and over x of (m(x) - mean_x m) / mean_x m, with m(x)
    the column mass sum_z nu (the continuum's seeded perturbation starts at
    ``sources.PERTURBATION``); ``growth_per_cycle`` = exp(b) of the least-squares fit
    ln A_n = a + b n (> 1: the variation grows; < 1: it decays)."""
    idx, _ = _cycles(rec, frequency, transient)
    if idx.shape[0] < 2:
        return {"x_variation": [], "growth_per_cycle": math.nan}
    m = np.nan_to_num(np.asarray(rec.nu, float)).sum(axis=-2)[idx]  # (cycle, phase, x)
    mean = m.mean(axis=-1, keepdims=True)
    rel = np.where(mean > 0, (m - mean) / np.where(mean > 0, mean, 1.0), 0.0)
    a = np.sqrt(np.mean(rel * rel, axis=(1, 2)))
    n = np.arange(a.size) + transient
    ok = a > 0
    b = float(np.polyfit(n[ok], np.log(a[ok]), 1)[0]) if ok.sum() >= 2 else math.nan
    return {"x_variation": a.tolist(), "growth_per_cycle": math.exp(b) if math.isfinite(b) else math.nan}


def waves(rec, frequency: float, transient: int) -> dict:
    """Period doubling (plate force), f/2 amplitude [D], its wavelength [D], h(x, t)."""
    idx, per = _cycles(rec, frequency, transient)
    out = {"cycles_used": int(idx.shape[0]), "frames_per_cycle": per}
    h = heights(rec)
    if idx.shape[0] >= 2:
        hc = h[idx]  # (cycle, phase, x)
        amps = []
        for s in range(per):
            a, _ = subharmonic_pattern(hc[:, s, :])
            amps.append(float(np.sqrt(np.mean(a * a))))
        s_best = int(np.argmax(amps))
        a, _ = subharmonic_pattern(hc[:, s_best, :])
        out["control_amplitude"] = control_amplitude(hc[:, s_best, :])
        dx = float(rec.x[1] - rec.x[0]) if rec.x.size > 1 else 1.0
        out.update(subharmonic_amplitude=max(amps), best_phase=(s_best + 0.5) / per,
                   wavelength=dominant_wavelength(a, dx))
        f = rec.force[idx.ravel()]
        out["period_doubling"] = period_doubling(f, per) if np.isfinite(f).all() else math.nan
    else:
        out.update(subharmonic_amplitude=math.nan, best_phase=math.nan, wavelength=math.nan,
                   period_doubling=math.nan)
    ctrl = out.get("control_amplitude", math.nan)
    out["waves"] = bool(out["subharmonic_amplitude"] > WAVE_THRESHOLD and
                        not (np.isfinite(ctrl) and out["subharmonic_amplitude"] <= 2.0 * ctrl))
    out["doubled"] = bool(out["period_doubling"] > DOUBLING_THRESHOLD)
    if not out["waves"]:
        out["wavelength_of_pattern"] = out.pop("wavelength")
        out["wavelength"] = math.nan
    xv = x_variation(rec, frequency, transient)
    out["x_variation_first"] = xv["x_variation"][0] if xv["x_variation"] else math.nan
    out["x_variation_last"] = xv["x_variation"][-1] if xv["x_variation"] else math.nan
    out["x_variation_growth_per_cycle"] = xv["growth_per_cycle"]
    return out


def leidenfrost(rec, frequency: float, transient: int, diameter_mm: float, g: float = G_SI,
                periodic: bool = False) -> dict:
    """Time-averaged nu(z), density inversion, convection strength and roll count."""
    idx, _ = _cycles(rec, frequency, transient)
    sel = idx.ravel() if idx.size else np.arange(len(rec.t))
    nu_zx = rec.nu[sel].mean(axis=0)
    q_zx = rec.flux[sel].mean(axis=0)
    prof = nu_zx.mean(axis=1)
    inv = density_inversion(prof)
    zc = float((prof * rec.z).sum() / max(prof.sum(), 1e-300))
    k = int(np.clip(np.searchsorted(rec.z, zc), 0, rec.z.size - 1))
    ks = slice(max(0, k - 1), k + 2)
    q = q_zx[ks].mean(axis=0)
    q = q - q.mean()  # the x-uniform part is the layer's net motion, not a circulation
    half = len(sel) // 2
    qa = rec.flux[sel[:half]][:, ks].mean(axis=(0, 1))
    qb = rec.flux[sel[half:]][:, ks].mean(axis=(0, 1))
    persistence = _correlation(qa - qa.mean(), qb - qb.mean())
    nu_here = float(nu_zx[ks].mean())
    vgd = math.sqrt(g * 1e3 * diameter_mm)  # mm/s
    strength = float(np.max(np.abs(q)) / (max(nu_here, 1e-12) * vgd)) if q.size else 0.0
    conv = strength > CONVECTION_THRESHOLD and persistence > PERSISTENCE_THRESHOLD
    return {"profile_z": rec.z.tolist(), "profile_nu": prof.tolist(), "density_inversion": inv,
            "leidenfrost": bool(inv > INVERSION_THRESHOLD), "z_cm": zc,
            "convection_strength": strength, "convection_persistence": persistence,
            "convection": bool(conv),
            "rolls": roll_count(q, periodic) if conv else 0, "cycles_used": int(idx.shape[0])}


def _correlation(a: np.ndarray, b: np.ndarray) -> float:
    na, nb = float(np.sqrt(np.sum(a * a))), float(np.sqrt(np.sum(b * b)))
    return float(np.sum(a * b) / (na * nb)) if na > 0 and nb > 0 else 0.0


def onset(values: list[float], flags: list[bool]) -> float | None:
    """The first scanned value from which the flag holds for every larger value (None: never)."""
    order = np.argsort(values)
    v = np.asarray(values, float)[order]
    f = np.asarray(flags, bool)[order]
    for i in range(len(v)):
        if f[i:].all():
            return float(v[i])
    return None


#: T is shown (and compared) only where the folded nu reaches this: in a bin that a ball
#: crosses in a few frames the variance of a handful of velocities is not a temperature
T_NU_MIN = 0.05


def phase_maps(rec, frequency: float, transient: int, diameter_mm: float, g: float = G_SI,
               period_cycles: int = 2) -> dict | None:
    """nu(phase, z, x) and T(phase, z, x) [g D] of a record, folded over ``period_cycles``
    drive periods (2: an f/2 pattern survives the fold) after ``transient`` cycles, one
    phase bin per frame interval, with :func:`granflow.fields.maps.fold` and
    :func:`granflow.fields.maps.nu_T_maps` (the same definition for every source: T is the
    mass-weighted variance of the velocity about its phase mean, T = (T_x + T_z)/2). T is
    NaN where the folded nu is below ``T_NU_MIN``. None: the record has no velocity channels
    or less than one fold period after the transient."""
    from ..fields.maps import fold, nu_T_maps

    if rec.channels is None or len(rec.t) < 2:
        return None
    per = int(round(1.0 / (frequency * np.median(np.diff(rec.t)))))
    nbins = period_cycles * per
    t0 = transient / frequency - 0.5 / (frequency * per)  # frames sit at the bin centres
    if rec.t[-1] - t0 < period_cycles / frequency * (1.0 - 1e-9):
        return None
    sums, counts = fold(rec.t, rec.channels, period_cycles / frequency, nbins, t_start=t0)
    gD = g * 1e3 * diameter_mm  # (mm/s)^2
    m = nu_T_maps(sums, counts, gD)
    T = np.where(np.nan_to_num(m["nu"]) >= T_NU_MIN, m["T"], np.nan)
    return {"phase": np.arange(nbins) * period_cycles / nbins, "nu": m["nu"], "T": T,
            "counts": counts, "period_cycles": period_cycles}
