"""summarize() on hand-built datasets (issue 13): which a_b, which cycle, which total."""
import math

import numpy as np
import pytest
import xarray as xr
from test_promises_events import STEP, _cycle

from granflow.analysis import summarize, summarize_run
from granflow.config import load_config
from granflow.observables import flight_events


def _vib(a, f=10.0, name="a_b", **attrs):
    t = np.arange(a.size) * STEP / f
    return xr.Dataset({name: ("time", a)}, coords={"time": t},
                      attrs={"scenario": "vibrated", "frequency": f, **attrs})


def test_a_b_cm_is_used_without_a_b_and_frequency_is_read():
    a = np.concatenate([_cycle(np.random.default_rng(k)) for k in range(3)] + [np.ones(5)])
    for name in ("a_b", "a_b_cm"):
        s = summarize(_vib(a, 5.0, name), smoothing=0.0)
        assert s["takeoff_phase"] == pytest.approx(0.3475, abs=1e-9), name
    # the last cycle's minimum only: an earlier, deeper dip does not count
    b = a.copy()
    b[100] = -0.5  # cycle 0
    b[2000 + 500] = -0.2  # inside the last full cycle (cycle 2)
    assert summarize(_vib(b), smoothing=0.0)["min_a_b"] == pytest.approx(-0.2)
    b[3000] = -0.3  # first sample of the next (partial) cycle: the boundary belongs to cycle 2
    assert summarize(_vib(b), smoothing=0.0)["min_a_b"] == pytest.approx(-0.3)
    b[3001] = -0.4  # beyond the boundary: not in the last full cycle
    assert summarize(_vib(b), smoothing=0.0)["min_a_b"] == pytest.approx(-0.3)


def test_no_flight_gives_no_flight_numbers():
    """A layer that never leaves the plate has no flight: NaN take-off, landing and flight
    (SPEC §7: flight only where there is flight), no tension either."""
    s = summarize(_vib(np.ones(3005)), smoothing=0.0)
    assert math.isnan(s["flight_fraction"]) and math.isnan(s["takeoff_phase"])
    assert s["tension_fraction"] == 0.0
    assert s["min_a_b"] == 1.0


def test_phase_coordinate_alone_does_not_make_a_particle_field():
    a = np.concatenate([_cycle(np.random.default_rng(k)) for k in range(3)] + [np.ones(5)])
    ds = _vib(a, source="continuum").assign_coords(phase=("time", np.zeros(a.size)))
    assert summarize(ds, smoothing=0.0)["takeoff_phase"] == pytest.approx(0.3475, abs=1e-9)


def test_particle_field_flight_across_the_phase_wrap_and_its_thresholds():
    nb = 100
    ph = (np.arange(nb) + 0.5) / nb
    a = np.where((ph > 0.8) | (ph < 0.2), 0.0, 1.0)  # flies from 0.8 to 0.2 of the next cycle
    o = np.random.default_rng(0).permutation(nb)  # bins in any order
    ds = xr.Dataset({"a_b": ("time", a[o])}, coords={"time": ph[o] / 10.0, "phase": ("time", ph[o])},
                    attrs={"scenario": "vibrated", "source": "particles", "frequency": 10.0})
    s = summarize(ds, smoothing=0.0)
    # the phase-binned curve alone (no per-cycle table) gives the pooled events only
    assert math.isnan(s["takeoff_phase"]) and s["takeoff_phase_n"] == 0
    # a drops 1 -> 0 between bins 0.795 and 0.805: 0.05 g at 0.795 + 0.95 * 0.01
    assert s["takeoff_phase_pooled"] == pytest.approx(0.8045, abs=1e-9)
    assert s["landing_phase_pooled"] == pytest.approx(1.1975, abs=1e-9)  # 0.195 + 0.25 * 0.01, next cycle
    s = summarize(ds, smoothing=0.0, takeoff=0.5, landing=0.9)
    assert s["takeoff_phase_pooled"] == pytest.approx(0.800, abs=1e-9)
    assert s["landing_phase_pooled"] == pytest.approx(1.204, abs=1e-9)


def _ff(attrs):
    t = np.round(np.arange(-0.01, 0.1, 0.001), 12)
    flux = np.where((t >= 0.0) & (t < 0.04), 100.0 / 0.04, 0.0)
    a = np.where(t < 0, -1.0, 0.0)
    a[np.argmin(np.abs(t))] = -0.5  # the sample at t = 0 belongs to the fall
    return xr.Dataset({"flux": ("time", flux), "a_b": ("time", a)}, coords={"time": t},
                      attrs={"scenario": "freefall", **attrs})


def test_freefall_total_from_attributes_and_config():
    for attrs in ({"N": 100}, {"n_balls": 100}):
        s = summarize(_ff(attrs))
        assert s["t50"] == pytest.approx(0.020, abs=1e-6) and s["t90"] == pytest.approx(0.036, abs=1e-6)
        assert s["min_a_b"] == -0.5
    # 50 % of 150 balls is 75, passed at 30 ms
    assert summarize(_ff({"N": 100}), n_balls=150)["t50"] == pytest.approx(0.030, abs=1e-6)
    cfg = load_config("freefall", ["cell.n_balls=150"])
    assert summarize_run(_ff({}), cfg)["t50"] == pytest.approx(0.030, abs=1e-6)


def test_flight_events_edges():
    empty = flight_events(np.arange(2.0), np.zeros(2), 1.0)
    assert list(empty.columns) == ["cycle", "takeoff_phase", "landing_phase", "flight_fraction"]
    assert len(empty) == 0
    # three samples are enough: 1 -> 0 -> 1
    ev = flight_events(np.array([0.0, 0.1, 0.2]), np.array([1.0, 0.0, 1.0]), 1.0, smoothing=0.0)
    assert ev.takeoff_phase[0] == pytest.approx(0.095) and ev.landing_phase[0] == pytest.approx(0.125)
    # a record that starts in flight has no take-off: its first landing makes no row
    ev = flight_events(np.array([0.0, 0.1, 0.2, 0.3, 0.4]), np.array([0.0, 1.0, 1.0, 0.0, 1.0]), 1.0,
                       smoothing=0.0)
    assert len(ev) == 1 and ev.takeoff_phase[0] == pytest.approx(0.295)
    # starting exactly at the threshold is on the plate (take-off is below it)
    ev = flight_events(np.array([0.0, 0.1, 0.2, 0.3]), np.array([0.05, 0.0, 1.0, 1.0]), 1.0, smoothing=0.0)
    assert len(ev) == 1 and ev.takeoff_phase[0] == pytest.approx(0.0)
    # phase0 shifts the clock: take-off at t = 0.095 s is phase 0.045 after phase0 = 0.05
    ev = flight_events(np.array([0.0, 0.1, 0.2]), np.array([1.0, 0.0, 1.0]), 1.0, smoothing=0.0, phase0=0.05)
    assert ev.takeoff_phase[0] == pytest.approx(0.045)
