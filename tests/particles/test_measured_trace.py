"""A DEM run driven by a measured plate trace (vibration.trajectory_csv, SPEC §6), and
a_b from the plate force against a_b_cm from the centre of mass (SPEC §7) (issue 13)."""

import math

import numpy as np
import pytest

from granflow.config import load_config
from granflow.drive import write_trajectory_csv
from granflow.particles.geometry import Cell
from granflow.particles.protocols import run_protocol

pytestmark = pytest.mark.dem


def test_dem_plate_follows_a_measured_trace(tmp_path):
    # a smooth raised-cosine trace (not the half-sine): z = A (1 - cos 2 pi f t) / 2, A = 2 mm
    f, A = 10.0, 2.0
    t = np.arange(0.0, 0.6, 1 / 840.0)
    p = tmp_path / "plate.csv"
    write_trajectory_csv(p, t, 0.5 * A * (1 - np.cos(2 * math.pi * f * t)))
    cfg = load_config("vibrated", ["cell.n_balls=34", "dem.settle_time=0.05", "dem.cycles=1",
                                   f"vibration.trajectory_csv={p}"])
    rec, _ = run_protocol(cfg, np.random.default_rng(5))
    z_mm = rec.z_plate * 1e3
    # the recorded plate is the trace at the frame times (linear interpolation of 840 Hz
    # samples of a 2 mm cosine: error <= A (2 pi f)^2 h^2 / 16 ~ 1.4e-5 mm)
    assert np.ptp(z_mm) == pytest.approx(A, rel=0.02)
    assert z_mm.min() >= -1e-9 and z_mm.max() <= A + 1e-9
    # not the half-sine: no plate time at rest on the floor for half a cycle
    assert (z_mm < 1e-3).mean() < 0.1
    expected = 0.5 * A * (1 - np.cos(2 * math.pi * f * rec.time))
    assert np.abs(z_mm - expected).max() < 1e-3, np.abs(z_mm - expected).max()


def test_a_b_from_the_plate_force_agrees_with_the_centre_of_mass():
    # SPEC §7: while only the plate touches, F_plate / (M g) = (a_CM + g) / g. Sample by
    # sample both are dominated by impacts inside a frame, so compare their integrals over
    # a window from one flight frame (no force in its interval) to a later one, across a
    # landing: sum F_plate dt = M (v_cm(b) - v_cm(a)) + M g (t_b - t_a) exactly (the half
    # frames at the ends are free flight), up to the side walls' friction (a z force that
    # fz_plate does not see): 2 %.
    cfg = load_config("vibrated", ["cell.n_balls=34", "dem.settle_time=0.05", "dem.cycles=2"])
    rec, _ = run_protocol(cfg, np.random.default_rng(5))
    cell = Cell.from_config(cfg)
    M, g, fr = cell.n_balls * cell.mass, cell.g, cfg.dem.frame_rate
    fz = rec.forces["fz_plate"]
    assert np.all(rec.forces["fz_lid"] == 0.0) and np.all(rec.forces["fz_floor"] == 0.0)
    free = fz == 0.0
    a = int(np.nonzero(free)[0][0])
    b = int(np.nonzero(free)[0][-1])
    assert (~free[a:b]).sum() >= 3  # a landing and plate contact in between
    a_b = fz / (M * g)  # per frame interval
    v = rec.velocity[:, :, 1].mean(axis=1)
    lhs = a_b[a:b + 1].sum() / fr  # integral of a_b over [t_a - h, t_b + h] = over [t_a, t_b]
    rhs = (v[b] - v[a]) / g + (rec.time[b] - rec.time[a])  # integral of (a_cm + g) / g
    assert lhs > 0.2 * (rec.time[b] - rec.time[a])  # the plate really carried the layer
    assert lhs == pytest.approx(rhs, rel=0.02)
