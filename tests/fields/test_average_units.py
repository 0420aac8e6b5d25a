"""Hand-computed unit checks of the binning helpers and the exact-polygon reference (fields
mutation work): each fails on a plausible slip (default phase origin, the mod-1 edge, a lost
minlength, a lost channel axis, a coarser polygon, a lone particle)."""

import math

import numpy as np

from granflow.fields.average import bin_mean, phase_bin, phase_of, safe_divide, time_bin
from granflow.fields.voronoi import footprint_polygon, modified_voronoi_cells

D = 3.175


def test_phase_of_default_origin_and_non_integer_frequency():
    # f = 12.5 Hz: t = 0.02 s is 0.25 cycles; with the origin at 1 s it would be 0.75
    np.testing.assert_allclose(phase_of(np.array([0.0, 0.02, 0.1]), 12.5), [0.0, 0.25, 0.25], atol=1e-12)
    np.testing.assert_allclose(phase_of(np.array([0.02]), 12.5, phase0=0.01), [0.125], atol=1e-12)


def test_phase_of_maps_the_rounding_edge_to_zero():
    # np.mod(-1e-18, 1.0) is 1.0 in floating point: the phase must stay in [0, 1)
    assert np.mod(-1e-18, 1.0) == 1.0
    ph = phase_of(np.array([-1e-18, 0.5]), 1.0)
    assert ph[0] == 0.0 and ph[1] == 0.5
    assert phase_bin(np.array([-1e-18]), 1.0, 40)[0] == 0


def test_phase_bin_by_hand():
    # f = 2 Hz, 4 bins of 0.125 s: t = 0.1 -> phase 0.2 -> bin 0; t = 0.3 -> 0.6 -> bin 2
    np.testing.assert_array_equal(phase_bin(np.array([0.1, 0.3, 0.49, 0.5]), 2.0, 4), [0, 2, 3, 0])
    np.testing.assert_array_equal(phase_bin(np.array([0.1]), 2.0, 4, phase0=0.05), [0])
    # f = 2.5 Hz: t = 0.1 s is phase 0.25 -> bin 1 (an origin at 1 s would give 0.75 -> bin 3)
    np.testing.assert_array_equal(phase_bin(np.array([0.1]), 2.5, 4), [1])


def test_time_bin_rounds_to_the_nearest_centre():
    np.testing.assert_array_equal(time_bin(np.array([0.0, 0.49e-3, 0.51e-3, -0.6e-3]), 1e-3), [0, 0, 1, -1])


def test_bin_mean_keeps_empty_last_bins_and_the_channel_axis():
    idx = np.array([0, 0, 2])
    vals = np.array([[1.0, 10.0], [3.0, 30.0], [5.0, 50.0]])
    sums, counts = bin_mean(idx, vals, 5)
    assert sums.shape == (5, 2) and counts.shape == (5,)
    np.testing.assert_array_equal(sums, [[4.0, 40.0], [0, 0], [5.0, 50.0], [0, 0], [0, 0]])
    np.testing.assert_array_equal(counts, [2.0, 0, 1.0, 0, 0])
    assert counts.dtype == float
    m = safe_divide(sums, counts)
    np.testing.assert_array_equal(m[0], [2.0, 20.0])
    assert np.isnan(m[1]).all() and np.isnan(m[4]).all()


def test_footprint_of_a_pair_is_a_stadium_at_fine_resolution():
    # two balls 1.5 D apart: stadium area pi r^2 + 2 r L; a 32-segment quarter circle is
    # within 3e-4 of it (8 segments, shapely's default, would be 6e-3 low)
    r, L = 0.5 * D, 1.5 * D
    F = footprint_polygon(np.array([[10.0, 10.0], [10.0 + L, 10.0]]), D)
    assert abs(F.area / (math.pi * r * r + 2 * r * L) - 1) < 5e-4


def test_exact_cell_of_a_lone_ball_is_its_disk():
    cells, areas, F = modified_voronoi_cells(np.array([[20.0, 10.0]]), D, (0.0, 50.0, 0.0, 40.0))
    assert len(areas) == 1 and abs(areas[0] / (math.pi * D * D / 4) - 1) < 5e-4
    assert abs(F.area - areas[0]) < 1e-9


def test_exact_cells_of_a_line_of_balls_tile_the_footprint():
    # collinear centres far from the container walls: the Voronoi diagram must extend to the
    # whole container, or the cells would lose the footprint above and below the line
    pts = np.array([[10.0 + 1.2 * D * k, 20.0] for k in range(4)])
    cells, areas, F = modified_voronoi_cells(pts, D, (0.0, 60.0, 0.0, 40.0))
    assert abs(areas.sum() / F.area - 1) < 1e-9
    stadium = math.pi * (D / 2) ** 2 + D * 3 * 1.2 * D  # union of the 3 stadiums: one long stadium
    assert abs(F.area / stadium - 1) < 5e-4


def test_row_window_covers_every_cell_row_and_no_more_than_its_bound():
    from granflow.fields import PixelGrid, raster_frame
    from granflow.fields.synthetic import hex_packing
    from granflow.fields.voronoi import row_window

    W = 17.5 * D
    h = D / 10
    grid = PixelGrid.covering(W, 30 * D, h, z0=7.3)  # the grid does not start at z = 0
    pts = hex_packing(40, D, W, jitter=0.05 * D, seed=4)
    pts[:, 1] += 7.3 + 9 * D
    _, label, _ = raster_frame(pts, D, grid, (0.0, W, 7.3, 7.3 + 30 * D))
    rows = np.nonzero((label >= 0).any(axis=1))[0]
    z_lo, z_hi = pts[:, 1].min(), pts[:, 1].max()
    i0, i1 = row_window(grid, z_lo, z_hi, D)
    assert i0 <= rows.min() and i1 > rows.max()  # every row that holds a cell
    bound = 0.5 * math.sqrt(5.0) * D + 2 * h  # the documented reach, and a pixel either side
    assert z_lo - grid.z[i0] <= bound and grid.z[i1 - 1] - z_hi <= bound
    assert z_lo - grid.z[i0] >= 0.5 * D and grid.z[i1 - 1] - z_hi >= 0.5 * D


def test_a_b_from_forces_by_hand():
    from granflow.fields.kinematics import a_b_from_forces

    # 2 N on 0.1 kg at g = 9.81: 2 / 0.981 g; the lid's normal (-1) flips the sign
    np.testing.assert_allclose(a_b_from_forces(np.array([2.0, 0.0]), 0.1, 1.0), [2 / 0.981, 0.0], rtol=1e-12)
    np.testing.assert_allclose(a_b_from_forces(np.array([2.0]), 0.1, -1.0, g=10.0), [-2.0], rtol=1e-12)


def test_a_b_from_cm_of_a_sinusoid_with_the_default_5_ms_smoothing():
    from granflow.fields.kinematics import a_b_from_cm

    # z_cm = A sin(w t), A = 1 mm, f = 10 Hz: a = -A w^2 sin(w t) (3.95 m/s^2 peak); the 5 ms
    # top-hat multiplies it by sinc = sin(w tau/2)/(w tau/2) = 0.99589 (a 1 s top-hat would
    # flatten it); a_b = (a + g)/g n
    dt, f, A, g = 1e-4, 10.0, 1.0, 9.81
    t = np.arange(0.0, 1.0, dt)
    w = 2 * math.pi * f
    z = A * np.sin(w * t)
    got = a_b_from_cm(z, dt, 1.0, g=g)
    x = w * 5e-3 / 2
    want = (-A * 1e-3 * w * w * np.sin(w * t) * math.sin(x) / x + g) / g
    mid = slice(1000, 9000)
    assert np.max(np.abs(got[mid] - want[mid])) < 2e-3
    np.testing.assert_allclose(a_b_from_cm(z, dt, -1.0, g=g)[mid], -got[mid], rtol=1e-12)
