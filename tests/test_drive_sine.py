"""The sinusoidal plate (vibration.waveform = "sine") and the shaking parameter S."""

import math

import numpy as np
import pytest

from granflow.config import load_config
from granflow.drive import drive_from_config, drive_numbers, synthesised_drive
from granflow.particles.plunger import DrivenPlate
from granflow.units import shaking_parameter


def test_sine_position_and_processed_acceleration():
    # Gamma 3 at 50 Hz: A = 3 * 9.81 / (2 pi 50)^2 m = 0.298188 mm (worked by hand)
    d = synthesised_drive(3.0, 50.0, sample_rate=50 * 400, smoothing=0.0, waveform="sine")
    assert d.amplitude == pytest.approx(0.298188, rel=1e-5)
    t = np.array([0.0, 0.005, 0.01, 0.015])  # phases 0, 1/4, 1/2, 3/4
    np.testing.assert_allclose(d.true_position(t), [0.0, 0.298188, 0.0, -0.298188], atol=2e-6)
    # the lab recipe on a sine: -A omega^2 sin, peak +-Gamma g on both half-cycles
    a_g = d.acceleration_g(np.array([0.005, 0.015]))
    np.testing.assert_allclose(a_g, [-3.0, 3.0], rtol=1e-3)
    assert d.gamma_estimate() == pytest.approx(3.0, rel=1e-3)


def test_half_sine_default_unchanged():
    cfg = load_config("vibrated")
    assert cfg.vibration.waveform == "half_sine"
    d = drive_from_config(cfg)
    t = np.linspace(0, 0.1, 101)
    assert np.all(d.true_position(t) >= 0.0)  # the half-sine never goes below the floor
    assert d.floor_offset == 0.0


def test_sine_plate_in_the_particle_cell_stays_above_the_floor():
    cfg = load_config("vibrated", ["vibration.waveform=sine"])
    plate = DrivenPlate(drive_from_config(cfg))
    a_m = plate.drive.amplitude * 1e-3
    t = np.linspace(0.0, 0.3, 3001)
    z = plate.position(t)
    assert z.min() == pytest.approx(0.0, abs=1e-9 * a_m)
    assert z.max() == pytest.approx(2 * a_m, rel=1e-6)
    # rests at its mean height A before t = 0 and starts there (no jump)
    assert float(plate.position(np.array([-0.1]))[0]) == pytest.approx(a_m)
    assert float(plate.position(np.array([0.0]))[0]) == pytest.approx(a_m)


def test_shaking_parameter_worked_value():
    # Gamma 3, 50 Hz, D = 1 mm: A omega = 3 g / omega = 0.0936776 m/s; S = 0.0936776^2 / (9.81e-3)
    assert shaking_parameter(3.0, 50.0, 1.0) == pytest.approx(0.894565, rel=1e-5)
    # S = Gamma^2 g / (omega^2 D): quadratic in Gamma, inverse square in f
    assert shaking_parameter(6.0, 50.0, 1.0) == pytest.approx(4 * 0.894565, rel=1e-5)
    assert shaking_parameter(3.0, 25.0, 1.0) == pytest.approx(4 * 0.894565, rel=1e-5)


def test_drive_numbers_reported():
    cfg = load_config("vibrated", ["vibration.waveform=sine", "vibration.gamma=4"])
    dn = drive_numbers(cfg)
    assert dn["waveform"] == "sine" and dn["gamma"] == 4.0
    omega = 2 * math.pi * 10.0
    assert dn["shaking_parameter"] == pytest.approx((4 * 9.81 / omega) ** 2 / (9.81 * 3.175e-3), rel=1e-9)


def test_bad_waveform_is_a_one_line_config_error():
    from granflow.config import ConfigError

    with pytest.raises(ConfigError, match="waveform"):
        load_config("vibrated", ["vibration.waveform=square"])


def test_the_particle_layer_is_built_on_the_raised_sine_plate():
    from granflow.particles.protocols import prepare

    cfg = load_config("vibrated", ["vibration.waveform=sine", "vibration.gamma=4", "cell.width=60",
                                   "cell.n_balls=300", "cell.height=30"])
    s = prepare(cfg, np.random.default_rng(1))
    a_m = s.path.drive.amplitude * 1e-3
    r = 0.5 * cfg.cell.diameter_mm * 1e-3
    assert float(s.xz[:, 1].min()) >= a_m + r  # on the plate at rest (z = A), not in it
    assert float(s.xz[:, 0].max()) <= cfg.cell.width * 2 * r - r  # inside the wide cell's side walls
    # the half-sine layer sits on the floor itself
    s0 = prepare(load_config("vibrated"), np.random.default_rng(1))
    assert float(s0.xz[:, 1].min()) == pytest.approx(r, rel=0.05)
