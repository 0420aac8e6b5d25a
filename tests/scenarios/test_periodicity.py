"""Vibrated runs are extended until periodic; a genuine period-k state is reported as such.

The synthetic feeds below are their own reference: nu(frame) = profile(cycle, phase) with a
period built in by hand, so the period and the cycle at which it is first seen are known
without the package (period k: the lag-k change within tolerance at 2k successive cycle
ends, i.e. the last 3k cycles are three copies of one period: cycle end 3k at the earliest)."""
import math
from types import SimpleNamespace

import numpy as np
import pytest

from granflow.errors import SolverError
from granflow.scenarios.observers import Periodicity, RunContext, cycle_change, mass_change

PER = 20  # frames per cycle


def _drive(profile, cycles, min_cycles=3, tol=0.01, max_period=None, patience=None, nz=None):
    """Feed a Periodicity observer frame by frame with nu(frame) = profile(cycle, phase)
    times the fixed shape (1, 0.8, 0.5, 0.1), or, with ``nz``, profile(cycle, phase) itself
    (an array of nz cells); returns (observer, frames handled)."""
    n_frames = cycles * PER + 1
    nu = np.zeros((n_frames, nz or 4))
    rec = SimpleNamespace(nu=nu, n=0)
    setup = SimpleNamespace(period=1.0, output_dt=1.0 / PER, t_start=0.0, min_cycles=min_cycles,
                            periodic_tolerance=tol)
    if max_period is not None:
        setup.max_period = max_period
    if patience is not None:
        setup.patience_cycles = patience
    ctx = RunContext(None, setup, np.arange(n_frames) / PER, None, 1.0)
    obs = Periodicity(rec)
    ctx.frame = 1
    obs.start(ctx)
    shape = 1.0 if nz else np.array([1.0, 0.8, 0.5, 0.1])
    for j in range(n_frames):
        c, ph = divmod(j, PER)
        nu[j] = profile(c, ph / PER) * shape
        rec.n = j + 1
        if j > 0:
            obs.handle(None, j)
            if ctx.stop:
                return obs, j
    return obs, n_frames - 1


def base(ph):
    return 0.4 + 0.3 * math.sin(2 * math.pi * ph)


def test_cycle_change_by_hand():
    # two cycles of a constant profile that jumps by 0.1 between cycles; range 0.1 -> 1.0
    nu = np.concatenate([np.full((PER, 1), 0.2), np.full((PER, 1), 0.3)])
    assert cycle_change(nu, 2 * PER, PER, 1) == pytest.approx(1.0)
    nu[PER:] = 0.2 + 1e-3
    nu[3] = nu[PER + 3] = 0.1  # range 0.101, change 0.001 (0 at phase 3)
    assert cycle_change(nu, 2 * PER, PER, 1) == pytest.approx(0.001 / 0.101, rel=1e-9)
    # a fractional number of frames per cycle interpolates the lagged cycle linearly
    ramp = np.arange(45.0)[:, None]  # nu = frame: shifted by 20.5 frames -> change 20.5/44
    assert cycle_change(ramp, 45, 20.5, 1) == pytest.approx(20.5 / 44, rel=1e-12)


def test_converging_run_stops_at_first_periodic_cycle():
    obs, j = _drive(lambda c, ph: base(ph) + 0.1 * 0.5 ** c, cycles=40)
    # change between cycles c-1, c: 0.1 * 0.5^c * (range 0.6+) -> below 1 % from c = 4..5
    assert obs.result["period_cycles"] == 1
    assert obs.result["periodicity_change"] <= 0.01
    assert obs.result["cycles_used"] == j // PER < 10


def test_genuine_period_two_is_reported_as_period_two():
    obs, j = _drive(lambda c, ph: base(ph) + 0.05 * (-1) ** c, cycles=40)
    assert obs.result["period_cycles"] == 2
    assert obs.result["periodicity_change"] > 0.1 and obs.result["periodicity_change_2"] <= 0.01
    # exact from the first cycle: seen at cycle end 6 (= 3k), the period is cycles 4 and 5
    assert obs.result["cycles_used"] == 6 and obs.result["period_first_cycle"] == 4
    assert obs.result["periodicity_change_period"] == pytest.approx(0.0, abs=1e-12)


OFF3 = (0.0, 0.06, -0.04)  # a period-3 orbit of offsets
OFF4 = (0.0, 0.05, 0.012, 0.062)  # period 4: a period-2 alternation whose halves differ


def test_genuine_period_three_is_reported_as_period_three():
    obs, j = _drive(lambda c, ph: base(ph) + OFF3[c % 3], cycles=40, max_period=4)
    r = obs.result
    assert r["period_cycles"] == 3 and r["cycles_used"] == 9 and r["period_first_cycle"] == 6
    # range of nu: 0.1 - 0.04 .. 0.7 + 0.06 (x profile 1.0 at z0): lag 1 and 2 differ by
    # at least 0.04 / 0.8 = 5 %, lag 3 not at all
    assert r["periodicity_change"] >= 0.04 and r["periodicity_change_2"] >= 0.04
    assert r["periodicity_change_period"] == pytest.approx(0.0, abs=1e-12)


def test_period_four_is_not_taken_for_period_two():
    obs, j = _drive(lambda c, ph: base(ph) + OFF4[c % 4], cycles=40, max_period=4)
    # lag 2 differs by 0.012 of a range of ~0.72: 1.7 % > 1 %, so period 4, seen at cycle 12
    assert obs.result["period_cycles"] == 4 and obs.result["cycles_used"] == 12
    assert obs.result["periodicity_change_2"] > 0.01


def test_period_longer_than_max_period_is_an_error_naming_it():
    with pytest.raises(SolverError, match=r"not periodic after 12 cycles.*"
                                          r"vibration.max_period = 2 checked.*vibration.max_cycles"):
        _drive(lambda c, ph: base(ph) + OFF3[c % 3], cycles=12, max_period=2)


def test_decaying_period_three_pattern_converges_to_period_one():
    """The lag-3 change of a pattern decaying by 0.6 per cycle falls below tolerance while
    the shorter lags still shrink (by 0.6^3 over three cycles): period 1 must be reported."""
    obs, j = _drive(lambda c, ph: base(ph) + 2 * OFF3[c % 3] * 0.6 ** c, cycles=40, max_period=4)
    assert obs.result["period_cycles"] == 1


def test_chaotic_sequence_is_never_periodic():
    """The logistic map at r = 4 (chaotic). From x0 = 0.3 it passes within 1 % of an unstable
    period-4 orbit at cycles 12-16: the confirmation over 2k cycle ends (not k) is what keeps
    that from being reported as period 4 (a check of k cycle ends reports it at cycle 16)."""
    x = [0.3]
    for _ in range(40):
        x.append(4.0 * x[-1] * (1.0 - x[-1]))
    with pytest.raises(SolverError, match="not periodic after 40 cycles"):
        _drive(lambda c, ph: base(ph) + 0.05 * x[c], cycles=40, max_period=6)


def test_decaying_alternation_is_not_taken_for_period_two():
    """Alternation decaying by 0.7 per cycle: n vs n-2 is small early, but the state is
    converging to period 1, which is what must be reported."""
    obs, j = _drive(lambda c, ph: base(ph) + 0.05 * (-0.7) ** c, cycles=40)
    assert obs.result["period_cycles"] == 1


def test_never_periodic_is_a_clear_error():
    with pytest.raises(SolverError, match="not periodic after 12 cycles.*vibration.max_cycles"):
        _drive(lambda c, ph: base(ph) + 0.05 * math.sin(1.3 * c), cycles=12)


def test_default_vibrated_runs_are_periodic(runs):
    for bc in ("new", "old"):
        a = runs["vibrated", bc].attrs
        k = a["period_cycles"]
        assert a["cycles_used"] >= 10 and 1 <= k <= 4
        key = "periodicity_change" if k == 1 else "periodicity_change_period"
        assert a[key] <= 0.01
        ds = runs["vibrated", bc]
        assert ds.sizes["cycle"] == a["cycles_used"] and a["period_first_cycle"] == a["cycles_used"] - k
        # each cycle of the period, in order, as the per-cycle variables have them
        np.testing.assert_array_equal(np.atleast_1d(a["period_takeoff_phase"]),
                                      ds.takeoff_phase.values[-k:])


def test_one_cycle_smoke_run_is_neither_extended_nor_checked():
    from granflow.config import load_config
    from granflow.scenarios.runner import run

    ds, _ = run(load_config("vibrated", ["vibration.cycles=1", "grid.nz=41"]))
    assert ds.attrs["cycles_used"] == 1 and ds.attrs["period_cycles"] == 0
    assert ds.sizes["cycle"] == 1


# Patience: past patience_cycles a run goes on (to the end of the feed, t_max) only while
# it converges. The feeds: a decaying alternation base + a (-r)^c on the profile above. Its
# lag-1 change at cycle end n is a r^(n-2) (1 + r) x 1.0 (the z-profile maximum) over the range
# of nu; the range over the whole feed is 0.7 + a - (0.1 - a r) x 0.1 ... the exact value does
# not matter for what is asserted below: when the decay is steady the run goes on and ends
# period 1, when it is not (or too slow) it stops at the patience cycle.

def test_slowly_decaying_alternation_goes_on_past_patience_to_period_one():
    """r = 0.9 per cycle, a = 0.05: at cycle end 20 the lag-1 change is about
    0.05 * 0.9^18 * 1.9 / 0.76 = 1.9 % (> 1 %) and falls by 0.9 per cycle: within 1 % about
    6-7 cycles later, well before the feed's end at 60. Without patience the same feed ends
    at the same cycle (the patience rule only decides whether to go on)."""
    feed = lambda c, ph: base(ph) + 0.05 * (-0.9) ** c  # noqa: E731
    obs, j = _drive(feed, cycles=60, patience=20)
    r = obs.result
    assert r["period_cycles"] == 1 and 20 < r["cycles_used"] < 35
    assert r["converging_from_cycle"] == 20 and r["converging_lag"] == 1
    assert r["cycles_used"] <= r["converging_projected_cycles"] + 2
    ref, _ = _drive(feed, cycles=60)
    assert ref.result["cycles_used"] == r["cycles_used"]


def test_wandering_change_stops_at_patience_with_not_converging():
    with pytest.raises(SolverError, match=r"not periodic after 12 cycles and not converging"
                                          r".*vibration.patience_cycles = 12"):
        _drive(lambda c, ph: base(ph) + 0.05 * math.sin(1.3 * c), cycles=40, patience=12)


def test_decay_too_slow_for_the_hard_limit_stops_at_patience():
    """A quasi-periodic change whose envelope decays by 0.99 per cycle: about 7 % at cycle
    end 20, it would need ~190 more cycles to reach 1 % even if it fell steadily, far past
    the feed's end at 60: refused at cycle 20, not run to 60."""
    with pytest.raises(SolverError, match=r"not periodic after 20 cycles and not converging"):
        _drive(lambda c, ph: base(ph) + 0.05 * 0.99 ** c * math.sin(1.3 * c), cycles=60, patience=20)


def test_refused_period_names_the_lag_that_is_not_steady():
    """A decaying alternation r = 0.9 cut off at cycle 24 (no patience): the lag-2 change is
    within tolerance (0.05 * 0.9^22 * 0.19 over the range of nu: about 0.2 %) but the lag-1
    change still falls by 1 - 0.9^2 = 19 % per period: the error says so instead of 'above
    tolerance'."""
    with pytest.raises(SolverError, match=r"from 2 cycle\(s\) back is .*\(within vibration"
                                          r"\.periodic_tolerance.*from 1 cycle\(s\) back was .* at the same place of the last 3 periods"):
        _drive(lambda c, ph: base(ph) + 0.05 * (-0.9) ** c, cycles=24)


def test_period_copy_skips_a_last_copy_whose_flight_outlasts_the_run():
    from granflow.scenarios.runner import period_copy

    nan = math.nan
    # period 2: a flight of 1.5 cycles taking off every other cycle; the last one (cycle 5)
    # has not landed when the run ends after cycle 5
    to = np.array([0.09, nan, 0.09, nan, nan, 0.09])
    la = np.array([1.52, nan, 1.52, nan, nan, nan])
    assert period_copy(to, la, 2, 4) == 2
    la[5] = 1.52  # landed: the last copy is reported
    assert period_copy(to, la, 2, 4) == 4
    # no earlier copy to fall back to: keep the last
    assert period_copy(to[:2], np.array([nan, nan]), 2, 0) == 0


def test_steady_drift_within_tolerance_per_cycle_is_not_periodic():
    """nu grows by d = 0.0045 per cycle (a drift, never periodic). The range of nu is 0.69 +
    0.0045 c (0.7 + 0.0045 c at z0 minus 0.01 at z3), so the change from one cycle to the next
    is 0.0045 / 0.87 = 0.52 % at most at cycle 40 (0.65 % at cycle 1): within the 1 %
    tolerance at every cycle end. The change over the three copies the period-1 check claims
    (2 cycles back) is twice that, 1.0-1.3 %, above it: not periodic (before the lag-2k check it was
    reported period 1 at cycle 3)."""
    with pytest.raises(SolverError, match="not periodic after 40 cycles"):
        _drive(lambda c, ph: base(ph) + 0.0045 * c, cycles=40)


def test_mass_change_by_hand():
    # one cell of mass moves up by one cell: all of the mass is past z_0 in one, none in the other
    nu = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])
    assert mass_change(nu, 2, 1.0, 1) == pytest.approx(1.0)
    # half the mass, a quarter moved by one cell: M = (0.5, 1, 1, 1) against (0.5, 0.75, 1, 1)
    nu = np.array([[0.5, 0.25, 0.25, 0.0], [0.5, 0.5, 0.0, 0.0]])
    assert mass_change(nu, 2, 1.0, 1) == pytest.approx(0.25)
    # a sharp front moved by a tenth of a cell: nu changes by 10 % of its range there, the mass
    # by 0.05 / 3.05 (front of nu = 0.5: 0.05 of 3.05 moved)
    a = np.array([0.5] * 6 + [0.05, 0.0, 0.0, 0.0])
    b = np.array([0.5] * 6 + [0.0, 0.0, 0.0, 0.0])
    b[5] = 0.5
    nu = np.stack([b + np.r_[np.zeros(6), 0.0, 0.0, 0.0, 0.0], a])
    assert cycle_change(nu, 2, 1.0, 1) == pytest.approx(0.1)
    assert mass_change(nu, 2, 1.0, 1) == pytest.approx(0.05 / 3.05)


def _jittering_front(c, ph, nz=40, jitter=0.05):
    """nu = 0.5 below a free surface at 30 cells (+ a drift with the phase) that shifts by up
    to ``jitter`` cell from cycle to cycle (pseudo-random, repeatable); the front cell
    holds the fraction of a cell below the surface."""
    h = 30.0 + 2.0 * math.sin(2 * math.pi * ph) + jitter * math.sin(12.9898 * c * c + 78.233 * c)
    k = np.arange(nz)
    return 0.5 * np.clip(h - k, 0.0, 1.0)


def test_a_front_that_jitters_by_a_fraction_of_a_cell_is_periodic_by_mass():
    """The surface shifts by up to 0.05 cell: nu there changes by up to 0.1 cell x 0.5 over a
    range of 0.5, 10 % (never within 1 %), the mass by at most 0.05 / 15 = 0.33 %. The run is
    reported periodic by the mass measure, at the latest at the end of the feed, with the nu
    change it kept."""
    obs, j = _drive(_jittering_front, cycles=30, patience=10, nz=40)
    r = obs.result
    assert r["period_cycles"] == 1 and r["periodic_measure"] == "mass"
    assert 10 <= r["cycles_used"] <= 30
    assert r["periodicity_change"] <= 0.0034 and r["periodicity_change_nu"] > 0.01


def test_a_front_that_moves_a_whole_cell_is_not_periodic_by_mass_either():
    """Jitter of 1.5 cells: the mass moved, up to 1.5 x 0.5 / 15 = 5 %, is not a fraction of a
    cell's worth: still the error."""
    with pytest.raises(SolverError, match="not periodic after"):
        _drive(lambda c, ph: _jittering_front(c, ph, jitter=1.5), cycles=30, patience=10, nz=40)


def test_the_default_measure_is_nu():
    obs, j = _drive(lambda c, ph: base(ph) + 0.1 * 0.5 ** c, cycles=40)
    assert obs.result["periodic_measure"] == "nu" and "periodicity_change_nu" not in obs.result


def test_noisy_decaying_alternation_is_not_taken_for_period_two():
    """An alternation decaying by 0.85 per cycle with a fixed 20 % pseudo-random modulation
    of its amplitude (the default new-wall run's kind: decaying, with cycle-to-cycle noise).
    Lag-1 changes at cycle ends 12, 14, 16: 2.02, 1.47, 1.36 %: cycle end 16 is within 10 %
    of cycle end 14 (one period back), not within 20 % of cycle end 12 (two periods back);
    the lag-2 change is within tolerance from cycle end 8. Checked one period back, the
    state is reported as period 2 at cycle 16; checked two periods back, it goes on to period
    1 (cycle 19, lag-1 change 0.68 %)."""
    def feed(c, ph):
        amp = 0.05 * 0.85 ** c * (1 + 0.2 * math.sin(12.9898 * c * c + 78.233 * c + 10))
        return base(ph) + (-1) ** c * amp
    obs, j = _drive(feed, cycles=60)
    assert obs.result["period_cycles"] == 1 and obs.result["cycles_used"] == 19
