"""Second differences, top-hat and crossings of granflow.signal."""
import numpy as np

from granflow.signal import line_crossings, second_difference, second_difference_at, tophat


def test_second_differences_of_a_parabola():
    t = np.linspace(0.0, 1.0, 101)
    y = 3.0 * t**2
    assert np.allclose(second_difference(y, t[1] - t[0]), 6.0)
    a = second_difference_at(t**1.5, t**3)  # y = t^2 in the new time: ends copied from neighbours
    assert a[0] == a[1] and a[-1] == a[-2]
    tn = np.sort(np.random.default_rng(0).uniform(0, 1, 50))
    assert np.allclose(second_difference_at(tn, 3.0 * tn**2), 6.0)
    assert np.isnan(second_difference(np.ones(2), 0.1)).all()
    s = np.sin(2 * np.pi * np.arange(64) / 64)
    assert np.allclose(second_difference(s, 1 / 64, periodic=True), -(2 * np.pi) ** 2 * s, rtol=2e-3)


def test_tophat_keeps_the_integral_and_constants():
    y = np.zeros(101)
    y[50] = 1.0
    out = tophat(y, 1e-3, 5.5e-3)
    assert abs(out.sum() - 1.0) < 1e-12 and np.count_nonzero(out) == 7
    assert np.allclose(tophat(np.full(20, 2.0), 1e-3, 4e-3, periodic=True), 2.0)


def test_line_crossings_signs_and_times():
    track = np.array([0, 0, 0, 1, 1])
    t = np.array([0.0, 1.0, 2.0, 0.0, 1.0])
    z = np.array([2.0, 0.0, 2.0, 5.0, -5.0])
    tc, sign = line_crossings(track, t, z, 1.0)
    assert np.allclose(tc, [0.5, 1.5, 0.4]) and list(sign) == [1.0, -1.0, 1.0]
