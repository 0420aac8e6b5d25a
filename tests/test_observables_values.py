"""Observables and summaries at their edges, with answers worked out by hand (issue 13):
cycle means of short and gapped records, tension runs that tie or start late, passage
times on a non-linear cumulative count, the inelastic ball's thresholds, the per-cycle
particle reduction with the centre-of-mass comparison, and the continuum's last cycle."""

import math

import numpy as np
import pytest
import xarray as xr

from granflow.analysis import summarize
from granflow.errors import InputError
from granflow.observables import (
    bouncing_ball_flight, cycle_means, event_stats, inelastic_ball, last_cycle, passage_times,
    tension_interval, transient_cycles,
)


def test_cycle_means_of_short_gapped_and_partial_records():
    assert cycle_means(np.array([]), np.array([]), 10.0).size == 0
    assert cycle_means(np.array([0.05]), np.array([1.0]), 10.0).size == 0  # no complete cycle
    # two samples 50 ms apart at 10 Hz: cycle 0 sampled to one interval before its end
    np.testing.assert_array_equal(cycle_means(np.array([0.0, 0.05]), np.array([1.0, 3.0]), 10.0), [2.0])
    # 4 samples per cycle, 3 cycles; a sample before t = 0 and NaN values do not count, a
    # cycle without samples is NaN (not 0), a cycle of one sample is that sample
    t = np.array([-0.025, 0.0, 0.025, 0.05, 0.075, 0.125, 0.2, 0.225, 0.25, 0.275])
    v = np.array([100.0, 0.0, 1.0, 2.0, 3.0, 5.0, np.nan, 7.0, 8.0, np.nan])
    # cycle 0: 0..3 -> 1.5; cycle 1: only 5.0; cycle 2: 7, 8 (NaNs dropped) -> 7.5
    np.testing.assert_array_equal(cycle_means(t, v, 10.0), [1.5, 5.0, 7.5])
    t2 = np.array([0.0, 0.025, 0.05, 0.075, 0.2, 0.225, 0.25, 0.275])
    v2 = np.array([1.0, 1.0, 1.0, 1.0, np.nan, np.nan, np.nan, np.nan])
    out = cycle_means(t2, v2, 10.0)  # cycle 1 has no samples, cycle 2 only NaN
    assert out.size == 3 and out[0] == 1.0 and np.isnan(out[1:]).all()


def test_cycle_means_refuses_times_not_counted_from_the_drive_start():
    # 2 samples: at most 4 * 2 + 1000 = 1008 cycles before t[-1] + dt
    assert cycle_means(np.array([0.0, 504.0]), np.array([1.0, 2.0]), 1.0).size == 1008
    with pytest.raises(InputError) as e:
        cycle_means(np.array([0.0, 504.5]), np.array([1.0, 2.0]), 1.0)
    assert str(e.value) == ("a record of 2 samples ends at t = 504.5 s, 1009 drive cycles after "
                            "t = 0: times (frame numbers) must count from the start of the drive")


def test_transient_tolerance_is_inclusive_and_unsettled_drops_the_minimum_only():
    f, dt = 10.0, 0.025
    t = np.arange(16) * dt
    z = np.repeat([0.0, 0.5, 1.0, 1.25], 4)  # changes 0.5, 0.5, 0.25 (exact in binary)
    assert transient_cycles(t, z, f, minimum=0, tolerance=0.5).dropped == 0
    r = transient_cycles(t, z, f, minimum=0, tolerance=0.1)
    assert (r.dropped, r.settled) == (0, False)


def test_event_stats_of_two_values():
    st = event_stats([0.1, 0.3])
    # SD = |0.3 - 0.1| / sqrt 2 = 0.1414214, SE = SD / sqrt 2 = 0.1
    assert st["sd"] == pytest.approx(0.14142135623730953, rel=1e-12)
    assert st["se"] == pytest.approx(0.1, rel=1e-12) and st["n"] == 2 and st["mean"] == pytest.approx(0.2)


def test_tension_interval_edge_cases():
    empty = tension_interval(np.array([]), np.array([]))
    assert math.isnan(empty["tension_start"]) and math.isnan(empty["tension_end"])
    assert math.isnan(empty["tension_fraction"])
    none = tension_interval(np.array([0.25, 0.75]), np.array([1.0, 1.0]))
    assert math.isnan(none["tension_end"]) and none["tension_fraction"] == 0.0
    assert tension_interval(np.array([0.5]), np.array([-1.0])) == \
        {"tension_start": 0.0, "tension_end": 1.0, "tension_fraction": 1.0}
    ph8 = (np.arange(8) + 0.5) / 8  # bins 1/8 wide
    full = tension_interval(ph8, -np.ones(8))
    assert full == {"tension_start": 0.0, "tension_end": 1.0, "tension_fraction": 1.0}
    # one sample out of tension: the run wraps through phase 0 (bins 3, 0, 1 of 4)
    ph4 = (np.arange(4) + 0.5) / 4
    w = tension_interval(ph4, np.array([-1.0, -1.0, 1.0, -1.0]))
    assert w == {"tension_start": 0.75, "tension_end": 1.5, "tension_fraction": 0.75}
    # the first sample is in tension: the scan starts at the first sample out of it
    ph5 = (np.arange(5) + 0.5) / 5
    w5 = tension_interval(ph5, np.array([-1.0, 1.0, 1.0, -1.0, -1.0]))
    assert w5["tension_start"] == pytest.approx(0.6) and w5["tension_end"] == pytest.approx(1.2)
    # two equally long runs: the first; a short run before a longer one: the longer
    tie = tension_interval(ph8, np.array([1.0, -1, -1, 1, -1, -1, 1, 1]))
    assert (tie["tension_start"], tie["tension_end"]) == (0.125, 0.375)
    longer = tension_interval(ph8, np.array([1.0, -1, 1, -1, -1, 1, 1, 1]))
    assert (longer["tension_start"], longer["tension_end"]) == (0.375, 0.625)
    assert longer["tension_fraction"] == 0.375


def test_passage_times_on_a_non_linear_count():
    # trapezoid increments 2 and 1 of total 3: cumulative 0, 2/3, 1
    t, j = np.array([0.0, 1.0, 2.0]), np.array([2.0, 2.0, 0.0])
    pt = passage_times(t, j, 3.0, (1.5, 0.5, 1.0, 0.0))
    assert pt[0.5] == pytest.approx(0.75, abs=1e-12)  # 0.5 / (2/3) of the first second
    assert pt[1.0] == pytest.approx(2.0, abs=1e-12)  # reached exactly at the last sample
    assert pt[0.0] == 0.0 and math.isnan(pt[1.5])  # an unreached level does not stop the rest
    # two samples are enough; t_start defaults to 0 (the samples before it are dropped)
    two = passage_times(np.array([0.0, 1.0]), np.array([10.0, 10.0]), 10.0)
    assert two == {0.5: pytest.approx(0.5, abs=1e-12), 0.9: pytest.approx(0.9, abs=1e-12)}


def test_inelastic_ball_thresholds_are_strict_and_landing_inclusive():
    t = np.arange(5.0)
    zero = np.zeros(5)
    # the plate decelerates at exactly g: the ball stays on
    _, ev = inelastic_ball(t, zero, zero, np.array([0.0, -1.0, 0.0, 0.0, 0.0]), 1.0)
    assert ev == []
    # off at t = 0 with v = 1, g = 2: z = tau - tau^2 is back at the plate (0) at tau = 1
    z, ev = inelastic_ball(t, zero, np.ones(5), np.array([-3.0, 0, 0, 0, 0]), 2.0)
    assert ev == [(0.0, 1.0)] and z[1] == 0.0


def test_bouncing_ball_depends_on_gamma_not_on_g():
    a = bouncing_ball_flight(3.0, g=9.81)
    b = bouncing_ball_flight(3.0, g=5.0)  # Gamma is relative to g: the same phases
    for k in a:
        assert b[k] == pytest.approx(a[k], abs=2e-3), k
    low = bouncing_ball_flight(0.8)
    assert math.isnan(low["landing_phase"]) and low["flight_fraction"] == 0.0


def test_last_cycle_when_the_record_ends_on_a_cycle_boundary():
    t = np.arange(31) / 100  # ends at 0.3 s = 3 cycles of 10 Hz exactly
    ds = xr.Dataset({"a_b": ("time", t)}, coords={"time": t}, attrs={"frequency": 10.0})
    one = last_cycle(ds)
    assert one.sizes["time"] == 11 and one.time.values[0] == pytest.approx(0.2)
    # 0.7 s at 10/7 Hz: a record of exactly one cycle keeps all of it
    t7 = np.linspace(0.0, 0.7, 71)
    ds7 = xr.Dataset({"a_b": ("time", t7)}, coords={"time": t7}, attrs={"frequency": 1.0 / 0.7})
    assert last_cycle(ds7).sizes["time"] == 71


def _particles(per_cycle=True, source=None, n=3, smoothing_case=False):
    nb = 40
    ph = (np.arange(nb) + 0.5) / nb
    a = np.zeros(nb)
    a[0] = -1.0  # one deep bin at phase 0.0125, 0 elsewhere (below take-off throughout)
    o = np.random.default_rng(1).permutation(nb)
    ds = xr.Dataset({"a_b": ("time", a[o])}, coords={"time": ph[o] / 10.0, "phase": ("time", ph[o])},
                    attrs={"scenario": "vibrated", "source": "particles", "frequency": 10.0})
    if per_cycle:
        vals = {"takeoff_phase": [0.30, 0.32, 0.34][:n], "landing_phase": [0.60, 0.62, 0.70][:n],
                "flight_fraction": [0.30, 0.30, 0.36][:n]}
        cms = {"takeoff_phase": [0.28, 0.29, 0.33][:n], "landing_phase": [0.61, 0.62, 0.72][:n],
               "flight_fraction": [0.33, 0.33, 0.39][:n]}
        for k in vals:
            ds[k] = xr.DataArray(np.array(vals[k]), dims="cycle",
                                 attrs={} if source is None else {"source": source})
            ds[f"{k}_cm"] = xr.DataArray(np.array(cms[k]), dims="cycle")
    return ds


def test_particle_summary_per_cycle_with_the_centre_of_mass_beside():
    s = summarize(_particles(), smoothing=0.0)
    assert s["released"] == 1.0  # per-cycle flights (the pooled curve never rises above 0.25)
    assert s["takeoff_phase"] == pytest.approx(0.32) and s["takeoff_phase_sd"] == pytest.approx(0.02)
    assert s["takeoff_phase_se"] == pytest.approx(0.02 / math.sqrt(3)) and s["takeoff_phase_n"] == 3.0
    # centre of mass: mean 0.30, SD sqrt((4 + 1 + 9) 1e-4 / 2) = 0.0264575
    assert s["takeoff_phase_cm"] == pytest.approx(0.30)
    assert s["takeoff_phase_cm_sd"] == pytest.approx(0.026457513110645904)
    # differences 0.02, 0.03, 0.01: mean 0.02, SD 0.01
    assert s["takeoff_phase_force_minus_cm"] == pytest.approx(0.02)
    assert s["takeoff_phase_force_minus_cm_sd"] == pytest.approx(0.01)
    assert s["landing_phase_force_minus_cm"] == pytest.approx(-0.01)  # -0.01, 0, -0.02
    assert s["flight_fraction_cm"] == pytest.approx(0.35)
    assert s["min_a_b"] == -1.0
    # the per-cycle values came from the centre of mass itself: no comparison keys
    c = summarize(_particles(source="centre of mass"), smoothing=0.0)
    assert "takeoff_phase_cm" not in c and "takeoff_phase_force_minus_cm" not in c
    assert c["takeoff_phase"] == pytest.approx(0.32)


def test_particle_release_from_one_cycle_or_none():
    assert summarize(_particles(n=1), smoothing=0.0)["released"] == 1.0
    none = summarize(_particles(per_cycle=False), smoothing=0.0)
    assert none["released"] == 0.0 and none["takeoff_phase_n"] == 0.0


def test_particle_tension_uses_the_periodic_smoothing_of_the_binned_curve():
    # 40 bins of 2.5 ms at 10 Hz; a 7.5 ms top-hat spreads the deep bin 0 over bins 39, 0, 1
    # (periodically: bin 39 is bin 0's neighbour) -> -1/3 each
    s = summarize(_particles(per_cycle=False), smoothing=7.5e-3)
    assert s["tension_fraction"] == pytest.approx(3 / 40, abs=1e-12)
    assert s["tension_start"] == pytest.approx(0.975, abs=1e-12)
    assert s["tension_end"] == pytest.approx(1.05, abs=1e-12)
    raw = summarize(_particles(per_cycle=False), smoothing=0.0)
    assert raw["tension_fraction"] == pytest.approx(1 / 40, abs=1e-12)


def _continuum(contact_min=0.0):
    """Three cycles at 10 kHz; a_b dips to -0.2 g for 200 samples per cycle, -0.3 g in the
    last; contact 0 (released) there; the first sample of the last cycle holds -0.4 g."""
    t = np.arange(3001) * 1e-4
    ph = (t * 10.0) % 1.0
    pull = (ph > 0.3049) & (ph < 0.5049)
    a = np.where(pull, np.where(t > 0.2, -0.3, -0.2), 1.0)
    a[2000] = -0.4
    contact = np.where(pull, contact_min, 1.0)
    return xr.Dataset({"a_b": ("time", a), "contact_bottom": ("time", contact)}, coords={"time": t},
                      attrs={"scenario": "vibrated", "source": "continuum", "frequency": 10.0})


def test_continuum_last_cycle_by_hand():
    s = summarize(_continuum(), smoothing=1e-4)  # a one-sample top-hat: no change
    assert s["min_a_b"] == -0.4  # the last cycle starts with its first sample
    assert s["released"] == 1.0 and s["takeoff_phase_n"] == 1.0 and s["flight_fraction_n"] == 1.0
    # the cycle's 1000 samples (the next cycle's first excluded): 200 + the -0.4 one in tension
    assert s["tension_fraction"] == pytest.approx(201 / 1000, abs=1e-12)
    # a contact that only falls to 0.5 is not a release
    assert summarize(_continuum(contact_min=0.5), smoothing=1e-4)["released"] == 0.0
    # no frequency attribute: 10 Hz
    ds = _continuum()
    del ds.attrs["frequency"]
    assert summarize(ds, smoothing=1e-4)["min_a_b"] == -0.4


def test_freefall_without_samples_after_release_or_a_total():
    t = np.array([-0.03, -0.02, -0.01])
    ds = xr.Dataset({"a_b": ("time", [-1.0, -1.0, -1.0]), "flux": ("time", [1.0, 1.0, 1.0])},
                    coords={"time": t}, attrs={"scenario": "freefall"})
    s = summarize(ds)
    assert math.isnan(s["min_a_b"]) and math.isnan(s["t50"])
    t = np.arange(11) * 0.01
    ds = xr.Dataset({"a_b": ("time", np.zeros(11)), "flux": ("time", np.full(11, 100.0))},
                    coords={"time": t}, attrs={"scenario": "freefall"})
    assert math.isnan(summarize(ds)["t50"])  # no N / n_balls and none given
    assert summarize(ds, n_balls=5.0)["t50"] == pytest.approx(0.025, abs=1e-12)


# ---------------------------------------------------------------- mutation survivors (issue 13)


def test_flight_events_default_smoothing_is_a_5_ms_top_hat():
    from granflow.observables import flight_events

    # 1 ms samples, 10 Hz; a_b = 1 g except -1 g on samples 50..79. The 5 ms top-hat is the
    # mean of 5 samples (i - 2 .. i + 2): 1 at 47, 0.6 at 48, 0.2 at 49, -0.2 at 50 -> the
    # take-off (0.05 g) at 49 + (0.2 - 0.05) / 0.4 = 49.375 ms; back up: -0.2 at 79, 0.2 at 80,
    # 0.6 at 81 -> the landing (0.25 g) at 80 + (0.25 - 0.2) / 0.4 = 80.125 ms. (Unsmoothed the
    # take-off would be at 49.475 ms; a much wider top-hat would leave no flight at all.)
    t = np.arange(200) * 1e-3
    a = np.ones(200)
    a[50:80] = -1.0
    ev = flight_events(t, a, 0.1)
    assert len(ev) == 1 and ev.cycle.iloc[0] == 0
    assert ev.takeoff_phase.iloc[0] == pytest.approx(0.49375, abs=1e-9)
    assert ev.landing_phase.iloc[0] == pytest.approx(0.80125, abs=1e-9)
    assert ev.flight_fraction.iloc[0] == pytest.approx(0.3075, abs=1e-9)


def test_flight_events_take_off_right_after_a_one_sample_landing():
    from granflow.observables import flight_events

    # unsmoothed, 10 ms samples, period 40 ms (phase k/4): down at 1-2 (-> take-off at
    # 1 + 0.95/2 = 1.475 samples), up at 3-4 (landing at 3 + 1.25/2 = 3.625), down again at
    # once at 4-5 (4.475: the sample before the landing was below take-off too), up at 7-8
    # (7.625). Phases /4: 0.36875, 0.90625 | cycle 1: 0.11875, landing 1.90625 - 1
    a = np.array([1.0, 1.0, -1.0, -1.0, 1.0, -1.0, -1.0, -1.0, 1.0, 1.0])
    ev = flight_events(np.arange(10) * 0.01, a, 0.04, smoothing=0.0)
    assert ev.cycle.tolist() == [0, 1]
    np.testing.assert_allclose(ev.takeoff_phase, [0.36875, 0.11875], atol=1e-12)
    np.testing.assert_allclose(ev.landing_phase, [0.90625, 0.90625], atol=1e-12)
    np.testing.assert_allclose(ev.flight_fraction, [0.5375, 0.7875], atol=1e-12)


def test_tension_run_from_the_first_sample_starts_before_phase_zero():
    # samples at phases 0, 1/4, 1/2, 3/4 (not bin centres); the first two pull: the run
    # covers [0 - 1/8, 1/4 + 1/8] = [-0.125, 0.375], reported as start 0.875 and end 1.375
    w = tension_interval(np.array([0.0, 0.25, 0.5, 0.75]), np.array([-1.0, -1.0, 1.0, 1.0]))
    assert w == {"tension_start": 0.875, "tension_end": 1.375, "tension_fraction": 0.5}


def test_cycle_means_message_gives_the_last_sample_time():
    # 3 samples: median interval 750 s, (1500 + 750) x 1 Hz = 2250 cycles > 4 x 3 + 1000
    with pytest.raises(InputError) as e:
        cycle_means(np.array([0.0, 1.0, 1500.0]), np.array([1.0, 2.0, 3.0]), 1.0)
    assert str(e.value).startswith("a record of 3 samples ends at t = 1500 s, 2250 drive cycles after")


def test_particle_tension_smoothing_spans_3_bins_of_the_phase_binning():
    # 40 bins of 2.5 ms at 10 Hz, 0.3 g everywhere but -1 g in bin 0; a 7.5 ms top-hat is 3
    # bins wide: bins 39, 0, 1 become (-1 + 0.6)/3 = -0.133 (tension), bins 2 and 38 stay 0.3.
    # (Were the bins taken as 5 ms, 7.5 ms would be 1.5 bins: weights 1/6, 2/3, 1/6, and the
    # neighbours -1/6 + 5/6 x 0.3 = +0.083 would not pull.)
    ds = _particles(per_cycle=False)
    ds["a_b"] = xr.where(ds.a_b < 0, -1.0, 0.3)
    s = summarize(ds, smoothing=7.5e-3)
    assert s["tension_fraction"] == pytest.approx(3 / 40, abs=1e-12)
    assert s["tension_start"] == pytest.approx(0.975, abs=1e-12)
    assert s["tension_end"] == pytest.approx(1.05, abs=1e-12)


def test_particle_summary_with_no_cycle_in_flight_keeps_the_cm_keys_as_nan():
    # per-cycle variables present but empty (no cycle took off), with the centre-of-mass
    # ones beside: not released (the pooled curve has no take-off either), counts 0, and
    # the *_cm keys are there, NaN
    ds = _particles(per_cycle=False)
    for k in ("takeoff_phase", "landing_phase", "flight_fraction"):
        ds[k] = xr.DataArray(np.zeros(0), dims="cycle")
        ds[f"{k}_cm"] = xr.DataArray(np.zeros(0), dims="cycle")
    s = summarize(ds, smoothing=0.0)
    assert s["released"] == 0.0 and s["takeoff_phase_n"] == 0.0 and math.isnan(s["takeoff_phase"])
    for k in ("takeoff_phase_cm", "landing_phase_cm_sd", "flight_fraction_force_minus_cm"):
        assert k in s and math.isnan(s[k]), k


def test_continuum_summary_without_a_frequency_uses_10_hz():
    ds = _continuum()
    del ds.attrs["frequency"]
    s = summarize(ds, smoothing=1e-4)
    # the last 10 Hz cycle (0.2 s to 0.3 s): 200 pulling samples + the -0.4 g one of 1000
    assert s["tension_fraction"] == pytest.approx(201 / 1000, abs=1e-12)


def test_continuum_period_one_and_a_wall_that_never_released():
    # period 1: one row, the last cycle (2); its flight (with the one-sample top-hat, the
    # identity) leaves between 0.304 (1 g) and 0.305 (-0.3 g): 0.304 + 0.95/1.3 ms-cycles,
    # and lands between 0.504 and 0.505: 0.504 + 0.55/1.3 x 0.001
    ds = _continuum()
    ds.attrs["period_cycles"] = 1
    s = summarize(ds, smoothing=1e-4)
    assert s["period_cycles"] == 1.0 and len(s["period"]) == 1
    row = s["period"][0]
    assert (row["cycle"], row["of_period"]) == (2.0, 1.0)
    assert row["takeoff_phase"] == pytest.approx(0.304 + 0.95 / 1.3 * 1e-3, abs=1e-9)
    assert row["landing_phase"] == pytest.approx(0.504 + 0.55 / 1.3 * 1e-3, abs=1e-9)
    # a wall whose contact only falls to 0.5 never released: the a_b dips are no flights,
    # every cycle of the period is reported without events
    ds = _continuum(contact_min=0.5)
    ds.attrs["period_cycles"] = 2
    s = summarize(ds, smoothing=1e-4)
    assert [(r["cycle"], r["of_period"]) for r in s["period"]] == [(1.0, 1.0), (2.0, 2.0)]
    assert all(math.isnan(r[k]) for r in s["period"] for k in ("takeoff_phase", "landing_phase",
                                                                 "flight_fraction"))


def test_flight_events_record_starting_in_flight_keeps_the_hysteresis():
    from granflow.observables import flight_events

    # the record starts below take-off (in flight, take-off unseen), wobbles up to 0.1 g
    # (between the 0.05 and 0.25 g thresholds) and down again, then lands: no flight is
    # reported (a take-off needs the layer on the wall first)
    a = np.array([-1.0, 0.1, -1.0, 1.0, 1.0])
    ev = flight_events(np.arange(5) * 0.01, a, 0.1, smoothing=0.0)
    assert len(ev) == 0
