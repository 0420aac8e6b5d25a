"""The plate drive's bookkeeping by hand (SPEC §6): resampling of a measured trace, the
CSV reader's accepted forms, the seeded position noise, interpolation and its range check,
and the config wiring. Reference numbers are worked out by hand and written in."""

import math

import numpy as np
import pytest

from granflow.config import ConfigError, load_config
from granflow.drive import drive_from_config, measured_drive, read_trajectory_csv, synthesised_drive

# a measured trace: 101 samples 1/1024 s apart (exact in binary) starting at t = 0.5 s,
# a saw-tooth position between 0.2 and 1.7 mm
K = np.arange(101)
T_RAW = 0.5 + K / 1024
Z_RAW = 0.2 + 1.5 * (K % 10) / 9


def _trace(tmp_path):
    p = tmp_path / "plate.csv"
    rows = "".join(f"{float(t)!r},{float(z)!r}\n" for t, z in zip(T_RAW, Z_RAW))
    p.write_text("time_s,position_mm\n" + rows)
    return p


def test_measured_drive_resamples_at_the_median_spacing_from_time_zero(tmp_path):
    d = measured_drive(_trace(tmp_path), 10.0, g=9.0)
    assert d.t.size == 101 and d.t[0] == 0.0 and d.t[-1] == 100 / 1024
    assert np.array_equal(d.z, Z_RAW)  # resampled on the samples themselves
    assert d.period is None and d.duration == 100 / 1024
    assert d.amplitude == pytest.approx(1.5, rel=1e-12)  # peak-to-peak of the plate
    assert d.frequency == 10.0 and d.g_mm == 9000.0
    # Gamma = A (2 pi f)^2 / g = 1.5 mm (20 pi / s)^2 / 9000 mm/s^2
    assert d.gamma_estimate() == pytest.approx(0.6579736267392905, rel=1e-12)
    assert abs(d.a.mean()) < 1e-9 * np.abs(d.a).max()
    # linear interpolation between samples 3 and 4; the noise-free position is the trace
    mid = 3.5 / 1024
    assert d.position(mid) == pytest.approx((Z_RAW[3] + Z_RAW[4]) / 2, rel=1e-12)
    assert d.true_position(np.array([mid]))[0] == pytest.approx((Z_RAW[3] + Z_RAW[4]) / 2,
                                                                rel=1e-12)
    # the default rate is the trace's own; 512 Hz takes every second sample
    half = measured_drive(_trace(tmp_path), 10.0, sample_rate=512.0)
    assert half.t.size == 51 and np.array_equal(half.z, Z_RAW[::2]) and half.g_mm == 9810.0


def test_measured_drive_refuses_times_outside_the_trace(tmp_path):
    d = measured_drive(_trace(tmp_path), 10.0)
    end = 100 / 1024
    for t in (0.0, -1e-12, end, end + 1e-12):  # inside, or within the 1e-12 s slack
        d.position(t)
    for t in (-1e-9, end + 1e-9, -0.5, end + 0.5):
        with pytest.raises(ConfigError):
            d.acceleration(np.array([0.05, t]))
    with pytest.raises(ConfigError) as e:
        d.position(np.array([0.05, 0.2]))
    assert str(e.value) == "vibration.trajectory_csv covers 0-0.09766 s, the run needs up to 0.2 s"


def test_csv_reader_takes_semicolons_spaces_comments_and_blank_lines(tmp_path):
    p = tmp_path / "plate.csv"
    p.write_text("t;z\n0;1\n0.1; 2\n\n# paused here\n0.2 3\n0.3\t4\n0.4,5\n#\n0.5,6\n0.6,7\n0.7,8\n")
    t, z = read_trajectory_csv(p)
    assert np.array_equal(t, [0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
    assert np.array_equal(z, [1, 2, 3, 4, 5, 6, 7, 8])


def test_csv_reader_needs_eight_rows_and_one_header_at_most(tmp_path):
    p = tmp_path / "plate.csv"
    p.write_text("".join(f"{i},{i}\n" for i in range(8)))
    assert read_trajectory_csv(p)[0].size == 8
    p.write_text("".join(f"{i},{i}\n" for i in range(7)))
    with pytest.raises(ConfigError, match="needs at least 8 rows, has 7"):
        read_trajectory_csv(p)
    p.write_text("time,position\nsecond,mm\n" + "".join(f"{i},{i}\n" for i in range(9)))
    with pytest.raises(ConfigError, match="line 2 is not 'time, position' numbers"):
        read_trajectory_csv(p)
    missing = tmp_path / "nope.csv"
    with pytest.raises(ConfigError) as e:
        read_trajectory_csv(missing)
    assert str(e.value) == f"vibration.trajectory_csv = '{missing}': file not found"


def test_position_noise_is_the_seeded_normal_sequence(tmp_path):
    # the noise added to the sampled position is rng(seed).normal(0, noise_mm, n), seed 0 by
    # default, for both drives
    d = synthesised_drive(3.0, 10.0, noise_mm=0.02, seed=5)
    clean = d.amplitude * np.maximum(0.0, np.sin(2 * math.pi * 10.0 * np.arange(84) / 840))
    assert np.allclose(d.z - clean, np.random.default_rng(5).normal(0.0, 0.02, 84),
                       rtol=0, atol=1e-12)
    d0 = synthesised_drive(3.0, 10.0, noise_mm=0.02)
    assert np.allclose(d0.z - clean, np.random.default_rng(0).normal(0.0, 0.02, 84),
                       rtol=0, atol=1e-12)
    m = measured_drive(_trace(tmp_path), 10.0, noise_mm=0.03, seed=4)
    assert np.allclose(m.z - Z_RAW, np.random.default_rng(4).normal(0.0, 0.03, 101),
                       rtol=0, atol=1e-12)
    m0 = measured_drive(_trace(tmp_path), 10.0, noise_mm=0.03)
    assert np.allclose(m0.z - Z_RAW, np.random.default_rng(0).normal(0.0, 0.03, 101),
                       rtol=0, atol=1e-12)


def test_synthesised_samples_amplitude_and_gravity_by_hand():
    assert synthesised_drive(3.0, 1.0).t.size == 840  # 840 Hz default over one 1 s period
    assert synthesised_drive(3.0, 10.0, sample_rate=80.0).t.size == 8
    assert synthesised_drive(3.0, 10.0, sample_rate=10.0).t.size == 8  # at least 8
    d = synthesised_drive(3.0, 10.0, g=9.0)
    # A = Gamma g / (2 pi f)^2 = 3 * 9 m/s^2 / (20 pi / s)^2 = 6.8391798958578 mm
    assert d.amplitude == pytest.approx(6.8391798958578, rel=1e-12) and d.g_mm == 9000.0
    assert d.period == 0.1 and d.duration == 0.1
    # at phase 1/4 (away from both kinks) the plate decelerates at Gamma g, less the 5 ms
    # top-hat's sin(pi f w)/(pi f w) = 0.99589 and the second difference's ~0.2 %
    assert d.acceleration_g(np.array([0.025]))[0] == pytest.approx(-3.0 * 0.99589, rel=4e-3)
    # the noise-free position is the analytic half-sine between the samples
    assert d.true_position(0.325) == pytest.approx(6.8391798958578, rel=1e-12)
    assert d.true_position(np.array([0.075, 0.1]))[0] == 0.0


def test_periodic_interpolation_wraps_on_both_paths():
    d = synthesised_drive(3.0, 10.0)  # 84 samples, dt = 1/840
    a = d.a
    scale = 1e-9 * np.abs(a).max()
    for t in (10.25 / 840, 0.3 + 10.25 / 840, -0.1 + 10.25 / 840):
        expected = a[10] + 0.25 * (a[11] - a[10])
        assert d.acceleration(float(t)) == pytest.approx(expected, abs=scale)  # scalar path
        assert d.acceleration(np.array([t]))[0] == pytest.approx(expected, abs=scale)
    # the last interval closes on the first sample
    last = 0.5 * (a[83] + a[0])
    assert d.acceleration(83.5 / 840) == pytest.approx(last, abs=scale)
    assert d.acceleration(np.array([83.5 / 840]))[0] == pytest.approx(last, abs=scale)
    z = d.z
    assert d.position(0.2 + 83.5 / 840) == pytest.approx(0.5 * (z[83] + z[0]), abs=1e-12)


def test_drive_from_config_passes_every_setting(tmp_path):
    cfg = load_config("vibrated", ["vibration.gamma=2.5", "vibration.frequency=12",
                                   "vibration.sample_rate=600", "vibration.smoothing=0.004",
                                   "vibration.noise_mm=0.01", "vibration.noise_seed=7",
                                   "cell.g=9.5"])
    d = drive_from_config(cfg)
    assert d.t.size == 50 and d.period == pytest.approx(1 / 12, rel=1e-15)  # 600 / 12 samples
    # A = 2.5 * 9.5 / (24 pi)^2 m = 4.177739776919309 mm
    assert d.amplitude == pytest.approx(4.177739776919309, rel=1e-12) and d.g_mm == 9500.0
    clean = d.amplitude * np.maximum(0.0, np.sin(2 * math.pi * 12 * np.arange(50) / 600))
    assert np.allclose(d.z - clean, np.random.default_rng(7).normal(0.0, 0.01, 50),
                       rtol=0, atol=1e-12)
    same = synthesised_drive(2.5, 12.0, 600.0, 0.004, 0.01, 7, 9.5)
    other = synthesised_drive(2.5, 12.0, 600.0, 0.005, 0.01, 7, 9.5)
    assert np.array_equal(d.a, same.a) and not np.allclose(d.a, other.a)
    mcfg = load_config("vibrated", [f"vibration.trajectory_csv='{_trace(tmp_path)}'",
                                    "vibration.frequency=12", "vibration.sample_rate=512",
                                    "vibration.smoothing=0.004", "vibration.noise_mm=0.01",
                                    "vibration.noise_seed=7", "cell.g=9.5"])
    m = drive_from_config(mcfg)
    assert m.period is None and m.t.size == 51 and m.frequency == 12.0 and m.g_mm == 9500.0
    assert np.allclose(m.z - Z_RAW[::2], np.random.default_rng(7).normal(0.0, 0.01, 51),
                       rtol=0, atol=1e-12)
    ref = measured_drive(_trace(tmp_path), 12.0, 512.0, 0.004, 0.01, 7, 9.5)
    ref5 = measured_drive(_trace(tmp_path), 12.0, 512.0, 0.005, 0.01, 7, 9.5)
    assert np.array_equal(m.a, ref.a) and not np.allclose(m.a, ref5.a)
