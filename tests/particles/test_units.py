"""Geometry, contact estimates and plunger interpolation (no LAMMPS)."""

import numpy as np
import pytest

from granflow.config import ConfigError, load_config
from granflow.particles.contact import ContactModel, contact_time, effective_modulus
from granflow.particles.geometry import Cell, check_positions, hex_packing_against_lid
from granflow.particles.plunger import DrivenPlate, WithdrawingPlunger, hermite_coefficients
from granflow.particles.simulation import frame_plan
from granflow.drive import drive_from_config


@pytest.mark.parametrize("n", [1, 17, 85, 117])
def test_hex_packing_fits_without_overlap(n):
    cfg = load_config("freefall", [f"cell.n_balls={n}"])
    cell = Cell.from_config(cfg)
    xz = hex_packing_against_lid(cell, 1e-3, np.random.default_rng(0))
    check_positions(xz, cell, tolerance=1e-9)
    assert xz[:, 1].max() + cell.radius == pytest.approx(cell.height, abs=0.01 * cell.diameter)


def test_check_positions_outside_cell():
    cell = Cell.from_config(load_config("vibrated", ["cell.n_balls=1"]))
    with pytest.raises(ConfigError, match="outside the cell"):
        check_positions(np.array([[-0.01, 0.01]]), cell)


def test_hertz_contact_time_scaling():
    e1, e2 = effective_modulus(193e9, 0.29), effective_modulus(193e9 / 32, 0.29)
    ratio = contact_time(e2, 1e-4, 1e-3, 1.0) / contact_time(e1, 1e-4, 1e-3, 1.0)
    assert ratio == pytest.approx(32**0.4)


def test_model_string_has_the_configured_values():
    cm = ContactModel.from_config(load_config("freefall", ["dem.wall_restitution=0.5"]))
    assert cm.ball_wall.split()[:4] == ["hertz/material", "2e+10", "0.5", "0.29"]
    assert "damping coeff_restitution" in cm.ball_ball


def test_hermite_is_exact_for_the_withdrawal():
    path = WithdrawingPlunger(0.05, 4 * 9.81)
    c = hermite_coefficients(path, 0.01, 0.0106)
    u = np.linspace(0, 0.0006, 7)
    z = c[0] + c[1] * u + c[2] * u**2 + c[3] * u**3
    assert np.allclose(z, path.position(0.01 + u), atol=1e-12, rtol=0)


def test_hermite_keeps_the_half_sine_kink():
    plate = DrivenPlate(drive_from_config(load_config("vibrated")))
    c = hermite_coefficients(plate, 0.0, 1 / 1680)
    amp, w = plate.drive.amplitude * 1e-3, 2 * np.pi * 10.0
    assert c[0] == 0.0 and c[1] == pytest.approx(amp * w, rel=1e-3)
    assert plate.position(-0.01) == 0.0


def test_frame_plan_whole_half_frames():
    n, dt = frame_plan(840.0, 3e-6)
    assert n * dt == pytest.approx(0.5 / 840.0) and dt <= 3e-6
