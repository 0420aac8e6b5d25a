"""Flight events (SPEC §7): hysteresis under noise, thresholds from the config, and the
summary's choice of cycle. Numbers worked out by hand in the comments (issue 13)."""
import numpy as np
import pytest
import xarray as xr

from granflow.analysis import summarize, summarize_run
from granflow.config import load_config
from granflow.observables import flight_events

F = 10.0
STEP = 1e-3  # phase per sample: dt = 0.1 ms


def _cycle(rng):
    """a_b over one cycle [g], 1000 samples.

    plate 1.0 until phase 0.30; ramp to 0 over 0.30-0.35 (crosses 0.05 at 0.3475); flight
    0.35-0.70 with noise in [0, 0.15] (crosses 0.05 again and again, never 0.25); ramp back
    to 1 over 0.70-0.75 (crosses 0.25 at 0.7125); on the plate a noisy dip to 0.15-0.2 at
    0.85-0.90 (crosses 0.25, never 0.05).
    """
    ph = np.arange(1000) * STEP
    a = np.ones_like(ph)
    r = (ph >= 0.30) & (ph < 0.35)
    a[r] = 1.0 - (ph[r] - 0.30) / 0.05
    fl = (ph >= 0.35) & (ph < 0.70)
    a[fl] = rng.uniform(0.0, 0.15, fl.sum())
    r = (ph >= 0.70) & (ph < 0.75)
    a[r] = (ph[r] - 0.70) / 0.05
    dip = (ph >= 0.85) & (ph < 0.90)
    a[dip] = rng.uniform(0.15, 0.2, dip.sum())
    return a


def _record(n_cycles=3, seed=1):
    rng = np.random.default_rng(seed)
    a = np.concatenate([_cycle(rng) for _ in range(n_cycles)])
    t = np.arange(a.size) * STEP / F
    return t, a


def test_noisy_hysteresis_one_flight_per_cycle():
    t, a = _record()
    # the flight noise must really cross the take-off threshold and the dip the landing one
    fl = a[350:700]
    assert (np.diff(np.sign(fl - 0.05)) != 0).sum() > 20 and fl.max() < 0.25
    ev = flight_events(t, a, 1.0 / F, smoothing=0.0, takeoff=0.05, landing=0.25)
    assert list(ev.cycle) == [0, 1, 2]
    assert np.allclose(ev.takeoff_phase, 0.3475, atol=1e-9)
    assert np.allclose(ev.landing_phase, 0.7125, atol=1e-9)
    assert np.allclose(ev.flight_fraction, 0.365, atol=1e-9)


def test_thresholds_are_the_ones_given():
    t, a = _record(1)
    # take-off at 0.1 g on the ramp: 0.30 + 0.9 * 0.05; landing at 0.9 g: 0.70 + 0.9 * 0.05
    ev = flight_events(t, a, 1.0 / F, smoothing=0.0, takeoff=0.1, landing=0.9)
    assert len(ev) == 1
    assert ev.takeoff_phase[0] == pytest.approx(0.345, abs=1e-9)
    assert ev.landing_phase[0] == pytest.approx(0.745, abs=1e-9)


def test_landing_in_the_next_cycle_and_never_landing():
    # plate until 0.8, flight until 0.2 of the next cycle, then stays in the air
    ph = np.arange(2000) * STEP
    a = np.ones(2000)
    a[801:1200] = 0.0
    a[1701:] = 0.0
    ev = flight_events(ph / F, a, 1.0 / F, smoothing=0.0)
    assert list(ev.cycle) == [0, 1]
    # a jumps 1 -> 0 between samples 0.800 and 0.801: crossing 0.05 at 0.80095
    assert ev.takeoff_phase[0] == pytest.approx(0.80095, abs=1e-9)
    assert ev.landing_phase[0] == pytest.approx(1.19925, abs=1e-9)  # measured from cycle 0
    assert ev.takeoff_phase[1] == pytest.approx(0.70095, abs=1e-9)
    assert np.isnan(ev.landing_phase[1]) and np.isnan(ev.flight_fraction[1])


def _vib_dataset(t, a):
    return xr.Dataset({"a_b": ("time", a)}, coords={"time": t},
                      attrs={"scenario": "vibrated", "frequency": F})


def test_summary_takes_the_last_full_cycle_and_the_config_thresholds():
    # 4 cycles; the last one flies later (ramp shifted by 0.1): the summary must report it
    rng = np.random.default_rng(3)
    cyc = [_cycle(rng) for _ in range(4)]
    cyc[3] = np.roll(cyc[3], 100)
    a = np.concatenate(cyc + [np.ones(10)])  # a few samples into cycle 5
    t = np.arange(a.size) * STEP / F
    ds = _vib_dataset(t, a)
    s = summarize(ds, smoothing=0.0)
    assert s["takeoff_phase"] == pytest.approx(0.4475, abs=1e-9)
    assert s["landing_phase"] == pytest.approx(0.8125, abs=1e-9)
    assert s["min_a_b"] == pytest.approx(float(cyc[3].min()))
    # config thresholds 0.1 / 0.9 g: take-off 0.40 + 0.9 * 0.05, landing 0.80 + 0.9 * 0.05
    cfg = load_config("vibrated", ["analysis.smoothing=0", "analysis.takeoff_threshold=0.1",
                                   "analysis.landing_threshold=0.9"])
    s = summarize_run(ds, cfg)
    assert s["takeoff_phase"] == pytest.approx(0.445, abs=1e-9)
    assert s["landing_phase"] == pytest.approx(0.845, abs=1e-9)
    assert s["flight_fraction"] == pytest.approx(0.4, abs=1e-9)
