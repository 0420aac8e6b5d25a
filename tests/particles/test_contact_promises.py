"""Ball-ball contacts get the ball restitution, not the wall's (issue 13): a head-on
collision of two balls in LAMMPS with dem.restitution != dem.wall_restitution."""

import numpy as np
import pytest

from granflow.config import load_config
from granflow.particles.contact import ContactModel
from granflow.particles.geometry import Cell
from granflow.particles.plunger import WithdrawingPlunger
from granflow.particles.simulation import CellSimulation, frame_plan, record

pytestmark = pytest.mark.dem


def test_model_strings_take_their_own_restitution_and_friction():
    cfg = load_config("freefall", ["dem.restitution=0.61", "dem.wall_restitution=0.83",
                                   "dem.friction=0.27", "dem.wall_friction=0.44"])
    c = ContactModel.from_config(cfg)
    assert " 0.61 " in c.ball_ball and " 0.83 " not in c.ball_ball and " 0.27 " in c.ball_ball
    assert " 0.83 " in c.ball_wall and " 0.61 " not in c.ball_wall and " 0.44 " in c.ball_wall


def test_head_on_collision_restitution_is_the_ball_value():
    # ball e = 0.6, wall e = 0.9: the balls approach at 2 x 0.5 m/s, 1 D apart, half way up
    # the cell; gravity acts on both alike, so the x motion is a 1D impact (no tangential
    # slip, no wall in reach). LAMMPS' coeff_restitution damping is exact for Hertz, so the
    # measured e is within 0.01 of 0.6 (the wall value would give 0.9).
    cfg = load_config("freefall", ["cell.n_balls=2", "dem.restitution=0.6",
                                   "dem.wall_restitution=0.9", "dem.friction=0.0"])
    cell = Cell.from_config(cfg)
    contact = ContactModel.from_config(cfg)
    fr = cfg.dem.frame_rate
    n_half, dt = frame_plan(fr, contact.contact_time(cell, 1.0) / cfg.dem.steps_per_contact)
    d = cell.diameter
    xz = np.array([[cell.width / 2 - d, cell.height / 2], [cell.width / 2 + d, cell.height / 2]])
    v = np.array([[0.5, 0.0], [-0.5, 0.0]])
    times = np.arange(0, 12) / fr
    with CellSimulation(cell, contact, xz, v, WithdrawingPlunger(-1.0, 0.0), floor=False,
                        n_half=n_half, dt=dt, t_start=-0.5 / fr) as sim:
        rec = record(sim, times)
    rel = rec.velocity[:, 1, 0] - rec.velocity[:, 0, 0]  # > 0: separating
    assert rel[0] == pytest.approx(-1.0, abs=1e-9)
    assert rel[-1] > 0 and np.ptp(rel[-3:]) < 1e-9  # collided once, then free
    assert rel[-1] / -rel[0] == pytest.approx(0.6, abs=0.01)
