"""The paper's effect in the default scenarios (issue 3 acceptance)."""
import numpy as np
import pytest

from granflow.analysis import summarize
from granflow.signal import tophat


def smooth(ds, name):
    t = ds.time.values
    return tophat(ds[name].values, t[1] - t[0], 5e-3)


def test_freefall_new_condition_releases(runs):
    ds = runs["freefall", "new"]
    t = ds.time.values
    falling = (t > 0.005) & (t < 0.09)  # after the flip, before the layer reaches the floor
    assert np.abs(ds.a_b.values[falling]).max() <= 0.03
    assert ds.contact_top.values[falling].max() == 0.0


def test_freefall_old_condition_hangs_in_tension(runs):
    ds = runs["freefall", "old"]
    t = ds.time.values
    assert ds.a_b.values[(t > 0) & (t < 0.09)].min() <= -0.05


def test_freefall_old_lags_new(runs):
    new, old = summarize(runs["freefall", "new"]), summarize(runs["freefall", "old"])
    assert old["t90"] > new["t90"] + 0.003  # the hanging layer drains late


def test_vibrated_new_leaves_plate_every_cycle_once_periodic(runs):
    ds = runs["vibrated", "new"]
    f = ds.attrs["frequency"]
    t = ds.time.values
    for c in range(4, int(ds.attrs["config__vibration__cycles"])):
        cyc = (t >= c / f) & (t < (c + 1) / f)
        assert ds.contact_bottom.values[cyc].min() == 0.0  # the plate lets go
        assert smooth(ds, "a_b")[cyc].min() < 0.05  # and a_b says flight
    assert ds.attrs["periodicity_change"] < 0.2


def test_vibrated_old_never_leaves_and_shows_tension(runs):
    ds = runs["vibrated", "old"]
    assert ds.contact_bottom.values.min() == 1.0
    # the layer stretches but no gap opens at the plate: the bottom cell never empties
    # (measured min nu 0.04 there; with the new condition it is exactly 0 during flight)
    assert ds.nu.values[:, 0].min() > 0.02
    assert runs["vibrated", "new"].nu.values[:, 0].min() < 1e-6
    assert summarize(ds)["min_a_b"] < -0.05


@pytest.mark.parametrize("sc", ["freefall", "vibrated"])
@pytest.mark.parametrize("bc", ["new", "old"])
def test_momentum_balance_wall_force_vs_centre_of_mass(runs, sc, bc):
    """a_b (wall force) equals a_b_cm (centre of mass) while only the reference wall
    touches; 5 ms smoothing; measured rms 0.003 g (free fall), 0.063 g (vibrated, the
    residue of sampling the drive impulses at 840 Hz). Vibrated: after the transient
    (``analysis.transient_min_cycles`` = 4 cycles). In the first cycle the drive's impulse
    blows the old-wall layer's top into a gas that strikes the lid within ~3 ms, and the
    frames next to that strike differ by up to 2.8 g after smoothing (rms 0.12 g over the
    run with them, 0.063 g without; new wall 0.072 / 0.063)."""
    ds = runs[sc, bc]
    t = ds.time.values
    a, b = smooth(ds, "a_b"), smooth(ds, "a_b_cm")
    other = ds.force_bottom.values if sc == "freefall" else ds.force_top.values
    idx = np.arange(t.size)
    sel = (idx > 5) & (idx < t.size - 5) & (tophat(np.abs(other), t[1] - t[0], 10e-3) < 1e-6)
    if sc == "vibrated":
        sel &= t >= ds.attrs["config__analysis__transient_min_cycles"] / ds.attrs["frequency"]
    assert sel.sum() > 100
    rms = np.sqrt(np.mean((a - b)[sel] ** 2))
    assert rms < (0.01 if sc == "freefall" else 0.1)


def test_mass_exact_in_all_runs(runs):
    for ds in runs.values():
        assert np.abs(ds.mass.values - 1).max() <= 1e-12
