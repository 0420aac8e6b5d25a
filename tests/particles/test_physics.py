"""Physics checks of the LAMMPS stand-in: restitution, ballistic flight, plunger, containment."""

import math

import numpy as np
import pytest

from granflow.config import load_config
from granflow.particles.contact import ContactModel
from granflow.particles.geometry import Cell
from granflow.particles.plunger import WithdrawingPlunger
from granflow.particles.protocols import run_protocol
from granflow.particles.simulation import CellSimulation, frame_plan, record
from granflow.drive import drive_from_config

pytestmark = pytest.mark.dem


def _bounce_restitution(e_wall: float, youngs: float = 20e9) -> float:
    """Drop one ball from 3 D onto the floor; e from the ballistic in/out speeds at impact."""
    cfg = load_config("freefall", ["cell.n_balls=1", f"dem.wall_restitution={e_wall}",
                                   f"dem.youngs_modulus={youngs}"])
    cell = Cell.from_config(cfg)
    contact = ContactModel.from_config(cfg)
    fr = cfg.dem.frame_rate
    n_half, dt = frame_plan(fr, contact.contact_time(cell, 1.0) / cfg.dem.steps_per_contact)
    times = np.arange(0, 60) / fr
    path = WithdrawingPlunger(-1.0, 0.0)  # out of the way: far below the floor
    xz = np.array([[cell.width / 2, 3.0 * cell.diameter]])
    with CellSimulation(cell, contact, xz, np.zeros((1, 2)), path, floor=True, n_half=n_half,
                        dt=dt, t_start=-0.5 / fr) as sim:
        rec = record(sim, times)
    z, v, g, r = rec.position[:, 0, 1], rec.velocity[:, 0, 1], cell.g, cell.radius
    k = int(np.nonzero(v > 0)[0][0])  # first frame after the bounce
    tb = rec.time[k - 1]
    # ballistic back/forward extrapolation to the contact height z = r
    t_in = tb + (v[k - 1] + math.sqrt(v[k - 1] ** 2 + 2 * g * (z[k - 1] - r))) / g
    v_in = v[k - 1] - g * (t_in - tb)
    s_out = (-v[k] + math.sqrt(v[k] ** 2 + 2 * g * (z[k] - r))) / g  # back to the contact
    v_out = v[k] + g * s_out
    return v_out / -v_in


@pytest.mark.parametrize("e_wall", [0.9, 0.6])
def test_single_ball_rebounds_with_configured_restitution(e_wall):
    # tolerance 0.01: LAMMPS' coeff_restitution damping is exact for Hertz; 20 steps per contact
    assert _bounce_restitution(e_wall) == pytest.approx(e_wall, abs=0.01)


@pytest.mark.slow
def test_restitution_unsoftened_steel():
    assert _bounce_restitution(0.9, youngs=193e9) == pytest.approx(0.9, abs=0.01)


def test_free_flight_is_ballistic():
    cfg = load_config("freefall", ["dem.hold_time=0.03", "dem.fall_time=0.06"])
    rec, info = run_protocol(cfg, np.random.default_rng(3))
    cell = Cell.from_config(cfg)
    m_total = cell.n_balls * cell.mass
    fr = cfg.dem.frame_rate
    release = info.release_frame
    # plunger gone after ~5 ms; no wall touches while the layer falls (floor at 43 D below)
    k = np.arange(release + 10, len(rec.time) - 1)
    walls = sum(np.abs(rec.forces[n][k]) for n in ("fz_plate", "fz_lid", "fz_floor"))
    assert walls.max() == 0.0  # (side walls may be grazed: tiny x forces, no z force)
    zcm = rec.position[:, :, 1].mean(axis=1)
    a_cm = (zcm[k + 1] - 2 * zcm[k] + zcm[k - 1]) * fr**2
    a_b_cm = (a_cm + cell.g) / cell.g
    assert np.abs(a_b_cm).max() < 1e-3  # a_b = 0 in free flight: CM falls at -g
    # late in the hold the plunger carries the weight (lid and floor do nothing)
    hold = slice(release // 2, release - 1)
    assert rec.forces["fz_plate"][hold].mean() / (m_total * cell.g) == pytest.approx(1.0, abs=0.1)


def test_plunger_follows_its_trajectory_free_fall(short_freefall):
    cfg = short_freefall
    rec, info = run_protocol(cfg, np.random.default_rng(4))
    cell = Cell.from_config(cfg)
    z0 = rec.z_plate[0]
    t = rec.time
    expected = z0 - 0.5 * cfg.dem.withdraw_accel * cell.g * np.maximum(t, 0.0) ** 2
    assert np.abs(rec.z_plate - expected).max() < 1e-9 * cell.diameter / 1e-3
    # and the balls do not sink into it while it holds them (< 1 % D)
    gap = rec.position[: info.release_frame, :, 1].min(axis=1) - cell.radius - rec.z_plate[: info.release_frame]
    assert gap.min() > -0.01 * cell.diameter


def test_plate_follows_drive_and_layer_stays_inside(short_vibrated):
    cfg = short_vibrated
    rec, _ = run_protocol(cfg, np.random.default_rng(5))
    cell = Cell.from_config(cfg)
    drive = drive_from_config(cfg)
    expected = drive.true_position(rec.time) * 1e-3
    assert np.abs(rec.z_plate - expected).max() < 1e-12
    assert rec.z_plate.max() == pytest.approx(drive.amplitude * 1e-3, rel=1e-3)
    x, z = rec.position[..., 0], rec.position[..., 1]
    tol = 0.01 * cell.diameter
    assert rec.position.shape[1] == cfg.cell.n_balls
    assert x.min() > cell.radius - tol and x.max() < cell.width - cell.radius + tol
    assert z.max() < cell.height - cell.radius + tol
    assert (z - rec.z_plate[:, None]).min() > cell.radius - tol  # nobody below the plate
    # the plate pushes (never pulls) the layer
    assert rec.forces["fz_plate"].min() >= 0.0 and rec.forces["fz_plate"].max() > 0.0


def test_glass_drag_dissipates(short_freefall):
    base = short_freefall
    cfg = base.model_copy(update={"dem": base.dem.model_copy(update={"glass_drag": 20.0})})
    rec0, info = run_protocol(base, np.random.default_rng(6))
    rec1, _ = run_protocol(cfg, np.random.default_rng(6))
    k = len(rec0.time) - 1
    v0 = rec0.velocity[k, :, 1].mean()
    v1 = rec1.velocity[k, :, 1].mean()
    t = rec0.time[k]
    assert v0 == pytest.approx(-base.cell.g * t, rel=0.02)
    assert v1 == pytest.approx(-base.cell.g / 20.0 * (1 - math.exp(-20.0 * t)), rel=0.05)


@pytest.mark.slow
def test_overlap_below_one_percent_default_vibrated():
    cfg = load_config("vibrated", ["cell.n_balls=117"])
    rec, _ = run_protocol(cfg, np.random.default_rng(7), diagnostics=True)
    assert rec.max_overlap is not None
    assert rec.max_overlap < 0.01 * cfg.cell.diameter_mm * 1e-3
