"""Constants and conversions of granflow.units."""
import math

import pytest

from granflow.units import G_SI, amplitude_mm, ball_mass, gamma_from_amplitude, time_unit


def test_gamma_amplitude_round_trip():
    a = amplitude_mm(3.0, 10.0)
    assert a == pytest.approx(3.0 * 9.81 / (2 * math.pi * 10.0) ** 2 * 1e3)
    assert gamma_from_amplitude(a, 10.0) == pytest.approx(3.0, rel=1e-12)


def test_time_unit_and_mass():
    assert G_SI == 9.81
    assert time_unit(3.175) == pytest.approx(17.99e-3, rel=1e-3)
    assert ball_mass(3.175e-3, 7900.0) == pytest.approx(1.3242e-4, rel=1e-3)
