"""The transient rule, per-cycle statistics, tension intervals, and "flight only where
there is flight" (SPEC §7), on series with answers worked out by hand."""

import math

import numpy as np
import pytest
import xarray as xr

from granflow.analysis import summarize
from granflow.observables import cycle_means, event_stats, tension_interval, transient_cycles

F = 10.0
DT = 1 / 840.0


def _cm(heights, dt=DT):
    """z_cm constant h_c within cycle c, sampled at 840 Hz from t = 0 to the last cycle's end - dt."""
    t = np.arange(0.0, len(heights) / F - 1e-12, dt)
    c = np.floor(t * F + 1e-9).astype(int)
    return t, np.asarray(heights, float)[c]


def test_cycle_means_counts_the_last_cycle_sampled_to_one_frame_before_its_end():
    t, z = _cm([1.0, 2.0, 3.0])
    assert t[-1] == pytest.approx(0.3 - DT)
    np.testing.assert_allclose(cycle_means(t, z, F), [1.0, 2.0, 3.0])


def test_transient_rule_drops_the_settling_cycles_and_respects_the_minimum():
    # settling heights: changes 2.0, 0.8, 0.3, 0.1, 0.05 ... with tolerance 0.35 the first
    # cycle that agrees with the next one is cycle 2 (|h3 - h2| = 0.3)
    h = [10.0, 8.0, 7.2, 6.9, 6.8, 6.75, 6.74, 6.74]
    t, z = _cm(h)
    r = transient_cycles(t, z, F, minimum=0, tolerance=0.35)
    assert (r.dropped, r.n_cycles, r.settled, r.analysed) == (2, 8, True, 6)
    assert r.changes[:3] == pytest.approx((2.0, 0.8, 0.3))
    assert transient_cycles(t, z, F, minimum=4, tolerance=0.35).dropped == 4
    # a tighter tolerance waits longer: |h5 - h4| = 0.05 -> cycle 4
    assert transient_cycles(t, z, F, minimum=0, tolerance=0.06).dropped == 4
    # never within the tolerance: only the minimum is dropped, and it says so
    t2, z2 = _cm([6.0, 7.0] * 4)  # alternates by 1.0 every cycle
    r = transient_cycles(t2, z2, F, minimum=3, tolerance=0.5)
    assert (r.dropped, r.settled) == (3, False)


def test_event_stats_mean_sd_se_n():
    st = event_stats([0.2, 0.3, np.nan, 0.4])
    # by hand: mean 0.3, SD sqrt(0.02/2) = 0.1, SE 0.1/sqrt(3) = 0.057735
    assert st["mean"] == pytest.approx(0.3) and st["sd"] == pytest.approx(0.1)
    assert st["se"] == pytest.approx(0.057735, rel=1e-5) and st["n"] == 3
    assert math.isnan(event_stats([0.5])["sd"]) and event_stats([])["n"] == 0


def test_tension_interval_longest_negative_run_and_fraction():
    ph = (np.arange(100) + 0.5) / 100
    a = np.where((ph > 0.2) & (ph < 0.45), -0.2, 1.0)
    a[(ph > 0.7) & (ph < 0.75)] = -0.1
    r = tension_interval(ph, a)
    # samples 0.205..0.445 (25) are the longest run; 0.705..0.745 (5) a shorter one
    assert r["tension_start"] == pytest.approx(0.20) and r["tension_end"] == pytest.approx(0.45)
    assert r["tension_fraction"] == pytest.approx(0.30)
    # a run through phase 0 is one interval whose end passes 1
    w = tension_interval(ph, np.where((ph > 0.9) | (ph < 0.1), -1.0, 1.0))
    assert w["tension_start"] == pytest.approx(0.9) and w["tension_end"] == pytest.approx(1.1)
    none = tension_interval(ph, np.ones(100))
    assert math.isnan(none["tension_start"]) and none["tension_fraction"] == 0.0


def _continuum(contact, a_b):
    """Three cycles of a continuum-like vibrated dataset with the given per-phase series."""
    t = np.arange(0.0, 3.0 / F + 1e-12, 1e-4)
    ph = (t * F) % 1.0
    return xr.Dataset({"a_b": ("time", a_b(ph)), "contact_bottom": ("time", contact(ph)),
                       "nu": (("time", "z"), np.full((t.size, 2), 0.5))},
                      coords={"time": t, "z": [0.0, 1.0]},
                      attrs=dict(scenario="vibrated", source="continuum", frequency=F))


def test_a_wall_that_never_released_has_no_flight_but_a_tension_interval():
    # the old wall: always in contact, a_b dips to -0.2 g between phases 0.3 and 0.5
    pull = lambda ph: np.where((ph > 0.3) & (ph < 0.5), -0.2, 1.0)  # noqa: E731
    s = summarize(_continuum(lambda ph: np.ones_like(ph), pull), smoothing=0.0)
    assert s["released"] == 0.0
    for k in ("takeoff_phase", "landing_phase", "flight_fraction", "takeoff_phase_pooled"):
        assert math.isnan(s[k]), k
    assert s["tension_start"] == pytest.approx(0.3, abs=2e-3)
    assert s["tension_end"] == pytest.approx(0.5, abs=2e-3)
    assert s["tension_fraction"] == pytest.approx(0.2, abs=2e-3)
    assert s["min_a_b"] == pytest.approx(-0.2)
    # the same a_b with a wall that releases (contact 0 while a_b < 0.05 g): a flight
    r = summarize(_continuum(lambda ph: np.where((ph > 0.3) & (ph < 0.5), 0.0, 1.0),
                             lambda ph: np.where((ph > 0.3) & (ph < 0.5), 0.0, 1.0)), smoothing=0.0)
    assert r["released"] == 1.0
    assert r["takeoff_phase"] == pytest.approx(0.3, abs=2e-3) and r["landing_phase"] == pytest.approx(0.5, abs=2e-3)
    assert r["flight_fraction"] == pytest.approx(0.2, abs=3e-3) and r["flight_fraction_pooled"] == r["flight_fraction"]
    assert r["tension_fraction"] == 0.0
