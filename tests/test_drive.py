"""The plate drive built from a sampled position, as in the lab (SPEC §6)."""
import math

import numpy as np
import pytest

from granflow.config import ConfigError
from granflow.drive import (
    half_sine, measured_drive, read_trajectory_csv, synthesised_drive, write_trajectory_csv,
)
from granflow.units import amplitude_mm


def test_kinks_become_5ms_pulses():
    """Both kinks (emergence at phase 0, return to the floor at phase 1/2) are velocity
    jumps of A w; after the 5 ms top-hat each is a ~5 ms pulse carrying that impulse."""
    d = synthesised_drive(3.0, 10.0, sample_rate=840.0, smoothing=5e-3)
    a_g = d.a / d.g_mm
    t = d.t
    A, w = d.amplitude * 1e-3, 2 * math.pi * 10
    for centre in (0.0, 0.05):
        dist = np.abs((t - centre + 0.05) % 0.1 - 0.05)
        near = dist < 6e-3
        big = near & (a_g > 3.0)
        width = big.sum() / 840.0
        assert 3e-3 <= width <= 6e-3, (centre, width)
        assert a_g[near].max() == pytest.approx(A * w / 5e-3 / 9.81, rel=0.25)
        # impulse of the pulse above the smooth part = the velocity jump A w
        smooth = -d.amplitude * 1e-3 * w**2 * np.maximum(0, np.sin(w * t))
        impulse = ((d.a[near] * 1e-3) - smooth[near]).sum() / 840.0
        assert impulse == pytest.approx(A * w, rel=0.15)
    assert np.nonzero(a_g > 3.0)[0].size <= 2 * 6  # nowhere else


def test_zero_mean_and_gamma_recovered():
    for gamma in (1.5, 3.0, 5.0):
        d = synthesised_drive(gamma, 10.0)
        assert abs(d.a.mean()) < 1e-9 * np.abs(d.a).max()
        assert d.gamma_estimate() == pytest.approx(gamma, rel=1e-3)
        # away from the kinks the acceleration is the sine's, -A w^2 sin (smoothed)
        mid = (d.t > 0.015) & (d.t < 0.035)
        exact = -d.amplitude * (2 * math.pi * 10) ** 2 * np.sin(2 * math.pi * 10 * d.t[mid])
        assert np.allclose(d.a[mid], exact, rtol=0.05, atol=0.02 * np.abs(exact).max())


def test_csv_roundtrip_gives_same_drive(tmp_path):
    t = np.arange(0, 1.0, 1 / 840.0)
    z = half_sine(t, amplitude_mm(3.0, 10.0), 10.0)
    p = tmp_path / "plate.csv"
    write_trajectory_csv(p, t, z)
    t2, z2 = read_trajectory_csv(p)
    assert np.allclose(t2, t) and np.allclose(z2, z, atol=1e-6)
    m = measured_drive(p, 10.0, 840.0)
    s = synthesised_drive(3.0, 10.0)
    # same processed acceleration as the periodic synthesis in the middle of the record
    tt = np.arange(0.3, 0.6, 1 / 840.0)
    assert np.allclose(m.acceleration(tt), s.acceleration(tt), atol=0.02 * np.abs(s.a).max())


def test_noise_is_seeded():
    a = synthesised_drive(3.0, 10.0, noise_mm=0.01, seed=1).a
    b = synthesised_drive(3.0, 10.0, noise_mm=0.01, seed=1).a
    c = synthesised_drive(3.0, 10.0, noise_mm=0.01, seed=2).a
    assert np.array_equal(a, b) and not np.array_equal(a, c)


@pytest.mark.parametrize("text,msg", [
    ("time,pos\n", "at least 8 rows"),
    ("0,1\n" * 10, "strictly increasing"),
    ("a,b\n0,1\nx,y\n", "not 'time, position'"),
    ("\n".join(f"{i},{'nan' if i == 3 else 0}" for i in range(10)), "non-finite"),
])
def test_bad_csv_is_one_line_error(tmp_path, text, msg):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(ConfigError) as e:
        read_trajectory_csv(p)
    assert msg in str(e.value) and "\n" not in str(e.value)
