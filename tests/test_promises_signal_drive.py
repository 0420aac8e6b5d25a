"""SPEC promises on the flux line, the drive's zero mean and the phase clock, checked on
hand-worked numbers (issue 13). Each test names the planted bug it was seen to fail on
(docs/testing.md)."""


import numpy as np
import pandas as pd
import pytest

from granflow.drive import half_sine, measured_drive, write_trajectory_csv
from granflow.fields.average import phase_bin, phase_bin_centres, phase_of, time_bin
from granflow.fields.kinematics import line_crossings as track_crossings
from granflow.signal import line_crossings
from granflow.units import G_SI, amplitude_mm


def test_down_up_down_through_the_line_nets_one():
    # one ball: 10 -> 4 (down through 5), -> 6 (back up), -> 3 (down again): +1 -1 +1
    # a second ball starts at 8 just after the first ends at 3: no crossing between tracks
    track = np.array([0, 0, 0, 0, 1, 1])
    t = np.array([0.0, 1.0, 2.0, 3.0, 0.0, 1.0])
    z = np.array([10.0, 4.0, 6.0, 3.0, 8.0, 2.0])
    tc, sign = line_crossings(track, t, z, 5.0)
    # times by hand: 5/6 of [0, 1]; half of [1, 2]; 1/3 of [2, 3]; half of [0, 1]
    assert np.allclose(tc, [5 / 6, 1.5, 2 + 1 / 3, 0.5])
    assert list(sign) == [1.0, -1.0, 1.0, 1.0]
    assert sign[:3].sum() == 1.0  # ball 0 nets one
    assert sign.sum() == 2.0


def test_sample_on_the_line_counts_as_above():
    tc, sign = line_crossings(np.zeros(4, int), np.arange(4.0), np.array([6.0, 5.0, 4.0, 5.0]), 5.0)
    # 6 -> 5 stays above; 5 -> 4 crosses down at the sample itself; 4 -> 5 crosses up at t = 3
    assert np.allclose(tc, [1.0, 3.0]) and list(sign) == [1.0, -1.0]


def test_track_crossings_sort_by_particle_then_frame():
    # rows given frame-major (as the tracks format stores them); ball 7 goes down, up, down
    z7 = [10.0, 4.0, 6.0, 3.0]
    z2 = [2.0, 9.0, 9.0, 9.0]  # ball 2 goes up once
    rows = [(f, p, z) for f in range(4) for p, z in ((2, z2[f]), (7, z7[f]))]
    tracks = pd.DataFrame(rows, columns=["frame", "particle", "z"])
    tof = pd.Series(np.arange(4) / 100.0, index=range(4))
    tc, sign = track_crossings(tracks, tof, 5.0)
    assert sorted(zip(np.round(tc, 9), sign)) == sorted(
        [(round(3 / 700, 9), -1.0),  # ball 2: 2 -> 9 crosses 5 at 3/7 of the first 10 ms
         (round(5 / 600, 9), 1.0), (0.015, -1.0), (round(0.02 + 1 / 300, 9), 1.0)])
    assert sign.sum() == 0.0  # +1 -1 +1 for ball 7, -1 for ball 2


def test_measured_drive_over_a_fraction_of_periods_has_zero_mean(tmp_path):
    # 2.37 periods of the half-sine at Gamma = 3, 10 Hz: not periodic, so the processed
    # acceleration's raw mean is not zero (the kinks are cut unevenly); the lab recipe
    # (SPEC §6) subtracts it. Without the correction the mean here is about -0.34 g: the
    # velocity change over the record (the last, cut sine arc) over its duration.
    f, gamma = 10.0, 3.0
    t = np.arange(0.0, 0.237, 1 / 840.0)
    p = tmp_path / "plate.csv"
    write_trajectory_csv(p, t, half_sine(t, amplitude_mm(gamma, f), f))
    d = measured_drive(p, f, 840.0)
    g_mm = G_SI * 1e3
    assert abs(d.a.mean() / g_mm) < 1e-9
    # the correction is a shift only: in free flight of the plate (on the floor, phase
    # 0.6-0.9 of each cycle, away from both kinks) the plate does not move, so the processed
    # acceleration there is minus the raw mean, the same constant in both cycles
    flat = np.concatenate([np.nonzero((d.t > c + 0.06) & (d.t < c + 0.09))[0] for c in (0.0, 0.1)])
    off = d.a[flat] / g_mm
    assert np.ptp(off) < 1e-9
    assert 0.1 < off.mean() < 1.0  # the raw mean (here ~ -0.34 g) was really removed


def test_phase_clock_by_hand():
    f = 10.0
    t = np.array([0.0201, 0.07, 0.1199, 0.1201, 0.346])
    ph = phase_of(t, f, phase0=0.02)
    assert np.allclose(ph, [0.001, 0.5, 0.999, 0.001, 0.26])
    assert list(phase_bin(t, f, 4, phase0=0.02)) == [0, 2, 3, 0, 1]
    phase, tin = phase_bin_centres(4, f)
    assert np.allclose(phase, [0.125, 0.375, 0.625, 0.875])
    assert np.allclose(tin, [0.0125, 0.0375, 0.0625, 0.0875])  # seconds, not phases
    # time bins of width 10 ms are centred on k * 10 ms
    assert list(time_bin(np.array([-0.006, -0.004, 0.0049, 0.0051, 0.0149, 0.0151]), 0.01)) == \
        [-1, 0, 0, 1, 1, 2]


def test_phase_is_in_zero_one_for_negative_times():
    ph = phase_of(np.array([-0.025, -0.1301]), 10.0)
    assert np.allclose(ph, [0.75, 0.699])


def test_staying_on_or_above_the_line_is_no_crossing():
    # 5 -> 6 (on the line, then above) and 5.5 -> 6 (above, above): no crossing
    tc, sign = line_crossings(np.array([0, 0, 1, 1]), np.arange(4.0), np.array([5.0, 6.0, 5.5, 6.0]), 5.0)
    assert tc.size == 0 and sign.size == 0


def test_tophat_weights_by_hand_and_three_samples():
    from granflow.signal import second_difference, tophat

    y = np.zeros(21)
    y[10] = 1.0
    out = tophat(y, 1e-3, 5.5e-3)  # 5.5 samples wide: 5 full taps and two quarter taps
    assert np.allclose(out[7:14], np.array([0.25, 1, 1, 1, 1, 1, 0.25]) / 5.5)
    assert np.allclose(second_difference(np.array([0.0, 1.0, 4.0]), 1.0), [2.0, 2.0, 2.0])
