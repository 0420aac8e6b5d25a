"""The phase clock at the cycle boundary: a time exactly one period (or k periods) after
phase 0 is phase 0 of the next cycle, not the last bin (a rounding error put it at
0.9999999999999999 before)."""

import numpy as np

from granflow.fields.average import phase_bin, phase_of


def test_whole_periods_after_phase0_are_phase_zero():
    t = np.array([0.12, 0.22, 0.32, 1.02, 10.02, 100.02])  # k periods after 0.02 s at 10 Hz
    assert np.array_equal(phase_of(t, 10.0, phase0=0.02), np.zeros(6))
    assert list(phase_bin(t, 10.0, 40, phase0=0.02)) == [0] * 6
    assert phase_of(np.array([0.3]), 10.0 / 3.0)[0] == 0.0  # 0.3 s at 10/3 Hz: one period


def test_just_before_and_after_the_boundary_keep_their_phase():
    ph = phase_of(np.array([0.1199, 0.12 - 1e-9, 0.12 + 1e-9, 0.0201]), 10.0, phase0=0.02)
    assert np.allclose(ph, [0.999, 1 - 1e-8, 1e-8, 0.001], rtol=0, atol=1e-12)
    assert list(phase_bin(np.array([0.1199, 0.12 - 1e-9]), 10.0, 40, phase0=0.02)) == [39, 39]
