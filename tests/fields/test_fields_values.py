"""Hand-worked values of the field helpers (the `fields` mutation group's fast tests).

Each test pins numbers worked out by hand in the comment next to it, so that a one-token
slip in the helper (an off-by-one, a lost default, a flipped comparison, a dropped factor)
fails here in milliseconds instead of only in an end-to-end pipeline run.
"""

import math

import numpy as np
import pandas as pd
import pytest

from granflow.fields.average import (horizontal_average, kernel_size, masked_average,
                                     phase_bin_centres)
from granflow.fields.kinematics import line_crossings, track_velocities
from granflow.fields.voronoi import PixelGrid, close_pairs, raster_frame, row_window, sub_grid

D = 3.175


# ---------------------------------------------------------------- grid


def test_pixel_grid_covering_counts_and_centres_by_hand():
    # 1.0 / 0.1 = 10 exactly, 0.3 / 0.1 = 2.9999999999999996 -> 3 (the 1e-9 slack), 0.31 -> 4
    g = PixelGrid.covering(1.0, 0.3, 0.1)
    assert (g.nx, g.nz, g.x0, g.z0, g.h) == (10, 3, 0.0, 0.0, 0.1)
    assert PixelGrid.covering(1.0, 0.31, 0.1).nz == 4
    assert PixelGrid.covering(1.05, 0.3, 0.1).nx == 11
    g = PixelGrid.covering(0.4, 0.2, 0.1, x0=2.0, z0=-1.0)
    assert (g.x0, g.z0, g.nx, g.nz) == (2.0, -1.0, 4, 2)
    np.testing.assert_allclose(g.x, [2.05, 2.15, 2.25, 2.35], rtol=0, atol=1e-12)
    np.testing.assert_allclose(g.z, [-0.95, -0.85], rtol=0, atol=1e-12)


def test_sub_grid_keeps_the_pixel_centres():
    g = PixelGrid(1.0, 2.0, 0.5, 6, 10)
    s = sub_grid(g, 3, 7)
    assert (s.x0, s.z0, s.h, s.nx, s.nz) == (1.0, 3.5, 0.5, 6, 4)  # z0 + 3 * 0.5


def test_row_window_by_hand():
    # h = 1, z0 = 0, D = 2: reach = sqrt(5) (1 + 1e-9) + 1 = 3.2360679...
    # z_lo = 10: floor(10 - 3.236) = 6; z_hi = 12: floor(12 + 3.236) + 1 = 16
    g = PixelGrid(0.0, 0.0, 1.0, 5, 40)
    assert row_window(g, 10.0, 12.0, 2.0) == (6, 16)
    assert row_window(g, 1.0, 2.0, 2.0) == (0, 6)  # clipped at row 0: floor(-2.24) < 0
    assert row_window(g, 37.0, 39.0, 2.0) == (33, 40)  # clipped at nz
    assert row_window(g, 60.0, 70.0, 2.0) == (56, 56)  # above the grid: empty (i1 = i0)


# ---------------------------------------------------------------- averaging


def test_kernel_size_is_the_odd_pixel_count_of_the_width():
    assert kernel_size(2 * D, D / 10) == 21  # round(20) = 20 is even -> 21
    assert kernel_size(2 * D, D / 8) == 17  # 16 -> 17
    assert kernel_size(3.0, 1.0) == 3  # odd: kept
    assert kernel_size(2.6, 1.0) == 3  # round(2.6) = 3
    assert kernel_size(0.4, 1.0) == 1  # round(0.4) = 0 -> 1


def test_horizontal_average_is_the_row_sum_times_h_over_w():
    img = np.array([[1.0, 2.0, 3.0], [0.0, 0.0, 6.0]])
    np.testing.assert_allclose(horizontal_average(img, 0.5, 3.0), [1.0, 1.0], rtol=1e-15)


def test_phase_bin_centres_by_hand():
    ph, t = phase_bin_centres(4, 2.0)
    np.testing.assert_allclose(ph, [0.125, 0.375, 0.625, 0.875], rtol=1e-15)
    np.testing.assert_allclose(t, [0.0625, 0.1875, 0.3125, 0.4375], rtol=1e-15)


def test_masked_average_by_hand_on_a_row():
    # a 1 x 5 row, mask = first four pixels, size 3 (box of 3 x 3, the rows beyond are 0):
    # pixel 0: (1 + 2)/2 = 1.5; 1: (1+2+3)/3 = 2; 2: (2+3+4)/3 = 3; 3: (3+4)/2 = 3.5; 4: outside
    nu = np.array([[1.0, 2.0, 3.0, 4.0, 100.0]])
    mask = np.array([[True, True, True, True, False]])
    np.testing.assert_allclose(masked_average(nu, mask, 3), [[1.5, 2.0, 3.0, 3.5, 0.0]], rtol=1e-12)
    # size 1: the field itself on the mask, 0 off it
    np.testing.assert_array_equal(masked_average(nu, mask, 1), [[1.0, 2.0, 3.0, 4.0, 0.0]])


# ---------------------------------------------------------------- Voronoi


def test_close_pairs_of_fewer_than_two_centres_is_an_empty_int_array():
    for p in (np.zeros((0, 2)), np.array([[1.0, 2.0]])):
        got = close_pairs(p, D)
        assert got.shape == (0, 2) and got.dtype == np.int64


def test_close_pairs_by_hand_on_both_paths():
    # D = 1: pairs closer than 2. (0, 1) at 1.5, (1, 2) at 1.9, (0, 2) at 3.4: not a pair
    p = np.array([[0.0, 0.0], [1.5, 0.0], [1.5, 1.9]])
    want = [[0, 1], [1, 2]]
    got = close_pairs(p, 1.0)
    assert got.dtype == np.int64
    np.testing.assert_array_equal(sorted(map(list, got)), want)
    far = np.vstack([p, [[1e6, 1e6]]])  # a far centre: many empty bins -> the k-d tree
    got = close_pairs(far, 1.0)
    assert got.dtype == np.int64
    np.testing.assert_array_equal(sorted(map(list, got)), want)
    # a NaN centre first (it shifts the indices) and an inf one: never a pair, the rest kept
    bad = np.vstack([[[np.nan, 0.0]], p, [[np.inf, 0.0]]])
    got = close_pairs(bad, 1.0)
    assert got.dtype == np.int64
    np.testing.assert_array_equal(sorted(map(list, got)), [[1, 2], [2, 3]])
    assert close_pairs(np.array([[np.nan, 0.0], [0.0, 0.0], [0.5, 0.0]]), 1.0).tolist() == [[1, 2]]
    assert close_pairs(np.array([[np.nan, 0.0], [0.0, 0.0]]), 1.0).shape == (0, 2)


def test_raster_frame_of_one_ball_by_hand():
    # D = 2 (r = 1) at (2, 2) on a 4 x 4 grid of h = 1: pixel centres 0.5 ... 3.5; those within
    # 1 of the centre: (1.5, 1.5), (1.5, 2.5), (2.5, 1.5), (2.5, 2.5) at sqrt(0.5) -> 4 pixels,
    # area 4, nu = (pi * 4 / 4) / 4 = pi / 4 on them
    g = PixelGrid(0.0, 0.0, 1.0, 4, 4)
    nu, label, area = raster_frame(np.array([[2.0, 2.0]]), 2.0, g, (0.0, 4.0, 0.0, 4.0))
    want = np.full((4, 4), -1)
    want[1:3, 1:3] = 0
    np.testing.assert_array_equal(label, want)
    np.testing.assert_allclose(area, [4.0], rtol=1e-15)
    np.testing.assert_allclose(nu[1:3, 1:3], math.pi / 4, rtol=1e-12)
    assert np.all(nu[label < 0] == 0.0)
    none, lab2, area2 = raster_frame(np.array([[2.0, 2.0]]), 2.0, g, (0.0, 4.0, 0.0, 4.0), fill=False)
    assert none is None
    np.testing.assert_array_equal(lab2, want)
    np.testing.assert_allclose(area2, [4.0], rtol=1e-15)


# ---------------------------------------------------------------- kinematics


def test_track_velocities_with_a_gap_two_tracks_and_a_lone_frame():
    # particle 0 at frames 0, 1, 3 (a gap) with times 0, 0.1, 0.3: x = 0, 1, 5
    #   frame 0: one-sided (1 - 0)/0.1 = 10; frame 1: central (5 - 0)/0.3 = 16.67;
    #   frame 3: one-sided (5 - 1)/0.2 = 20
    # particle 1 only at frame 1: NaN; particle 2 at frames 0, 1: z 2 -> 1: vz = -10 both
    tr = pd.DataFrame({"frame": [3, 0, 1, 1, 1, 0], "particle": [0, 0, 0, 1, 2, 2],
                       "x": [5.0, 0.0, 1.0, 7.0, 3.0, 3.0], "z": [0.0, 0.0, 0.0, 4.0, 1.0, 2.0]})
    tof = pd.Series([0.0, 0.1, 0.2, 0.3], index=[0, 1, 2, 3])
    v = track_velocities(tr, tof)
    assert list(zip(v.frame, v.particle)) == [(0, 0), (0, 2), (1, 0), (1, 1), (1, 2), (3, 0)]
    assert list(v.index) == list(range(6))
    np.testing.assert_allclose(v.vx.to_numpy(), [10.0, 0.0, 5 / 0.3, np.nan, 0.0, 20.0], rtol=1e-12)
    np.testing.assert_allclose(v.vz.to_numpy(), [0.0, -10.0, 0.0, np.nan, -10.0, 0.0], rtol=1e-12)
    assert tr.columns.tolist() == ["frame", "particle", "x", "z"]  # the input is not modified


def test_line_crossings_sign_time_and_column():
    # a track crossing z = 1 down between frames 0 (z 2) and 1 (z 0): t = 0.05 s, +1;
    # up between frames 1 and 2 (z 0 -> 4): t = 0.1 + 0.1 / 4 = 0.125 s, -1
    tr = pd.DataFrame({"frame": [2, 0, 1], "particle": 0, "z": [4.0, 2.0, 0.0],
                       "zz": [9.0, 9.0, 9.0]})
    tof = pd.Series([0.0, 0.1, 0.2], index=[0, 1, 2])
    t, s = line_crossings(tr, tof, 1.0)
    np.testing.assert_allclose(t, [0.05, 0.125], rtol=1e-12)
    np.testing.assert_array_equal(s, [1.0, -1.0])
    t2, s2 = line_crossings(tr, tof, 1.0, z_column="zz")  # a constant column: no crossing
    assert len(t2) == 0 and len(s2) == 0


# ---------------------------------------------------------------- phase clock edges


def test_phase_of_snaps_within_1e_12_cycles_of_the_boundary_and_no_further():
    from granflow.fields.average import phase_of

    # under one cycle the slack is 1e-12: 1 - 1e-12 itself snaps to 0 (inclusive bound),
    # 1 - 1.5e-12 does not
    assert phase_of(np.array([1.0 - 1e-12]), 1.0)[0] == 0.0
    assert phase_of(np.array([1.0 - 1.5e-12]), 1.0)[0] == 1.0 - 1.5e-12
    # 10^4 cycles in: the slack is 1e-12 x 10^4 = 1e-8 of a cycle; 5e-9 short snaps, 2e-8 not
    assert phase_of(np.array([1e4 - 5e-9]), 1.0)[0] == 0.0
    assert abs(phase_of(np.array([1e4 - 2e-8]), 1.0)[0] - (1.0 - 2e-8)) < 1e-11


# ---------------------------------------------------------------- work buffers


def _labels_and_values():
    # 3 cells on a 4 x 5 label image, two channels of cell values
    label = np.array([[0, 0, 1, 1, -1], [0, 0, 1, 1, -1], [2, 2, 2, -1, -1], [-1, -1, -1, -1, -1]],
                     np.int32)
    return label, np.array([[1.0, 2.0, 4.0], [0.5, -1.0, 3.0]])


def test_cell_averages_reuse_the_scratch_buffers_between_calls():
    from granflow.fields.average import cell_averages

    label, vals = _labels_and_values()
    sc = {}
    first = cell_averages(label, vals, 3, sc).copy()
    kept = dict(sc)
    assert kept  # the work arrays are kept in the caller's dict
    again = cell_averages(label, 2 * vals, 3, sc)
    assert all(sc[k] is kept[k] for k in kept) and len(sc) == len(kept)  # reused, not regrown
    np.testing.assert_allclose(again, 2 * first, rtol=1e-15)
    # size 1: each labelled pixel keeps its cell's value, 0 off the cells
    one = cell_averages(label, vals, 1)
    np.testing.assert_array_equal(one[0], np.where(label >= 0, vals[0][np.maximum(label, 0)], 0.0))


def test_cell_average_profiles_keep_their_work_arrays_in_the_scratch():
    from granflow.fields.average import cell_average_profiles

    label, vals = _labels_and_values()
    sc = {}
    p1 = cell_average_profiles(label, vals, 3, sc)
    kept = dict(sc)
    assert kept
    p2 = cell_average_profiles(label, vals, 3, sc)
    assert all(sc[k] is kept[k] for k in kept) and len(sc) == len(kept)
    assert not np.shares_memory(p1, p2)  # the result is not one of them
    np.testing.assert_array_equal(p1, p2)
    # size 1, row 0: cells 0, 0, 1, 1 -> channel 0: 1 + 1 + 2 + 2 = 6; row 2: 4 * 3 = 12; row 3: 0
    np.testing.assert_allclose(cell_average_profiles(label, vals, 1)[0], [6.0, 6.0, 12.0, 0.0], rtol=1e-15)


# ---------------------------------------------------------------- survivors of the fields run


def test_row_window_keeps_the_1e_9_slack_of_the_reach():
    # D = 2, h = 1: reach = sqrt(5) (1 + 1e-9) + 1. A lowest centre at 4 + sqrt(5) + 1 + 1e-9
    # is 1e-9 - sqrt(5) 1e-9 = -1.2e-9 from the row boundary z = 4 once the reach is taken
    # off: row 3 is in the window (without the slack, or with it taken off, it would be row 4)
    g = PixelGrid(0.0, 0.0, 1.0, 5, 40)
    z_lo = 4.0 + math.sqrt(5.0) + 1.0 + 1e-9
    assert row_window(g, z_lo, z_lo, 2.0)[0] == 3


def test_raster_frame_reuses_the_scratch_images_for_the_same_grid():
    g = PixelGrid(0.0, 0.0, 1.0, 4, 4)
    sc = {}
    nu1, lab1, _ = raster_frame(np.array([[2.0, 2.0]]), 2.0, g, (0.0, 4.0, 0.0, 4.0), scratch=sc)
    lab1 = lab1.copy()
    nu2, lab2, _ = raster_frame(np.array([[1.0, 1.0]]), 2.0, g, (0.0, 4.0, 0.0, 4.0), scratch=sc)
    assert nu2 is nu1 and lab2 is sc["label"]  # the same arrays, refilled
    assert lab2[0, 0] == 0 and lab1[0, 0] == -1  # refilled: the ball moved to (1, 1)
    g2 = PixelGrid(0.0, 0.0, 1.0, 5, 4)  # another shape: new arrays
    nu3, lab3, _ = raster_frame(np.array([[1.0, 1.0]]), 2.0, g2, (0.0, 5.0, 0.0, 4.0), scratch=sc)
    assert lab3.shape == (4, 5) and nu3 is not nu1


def test_footprint_polygon_resolution_by_hand():
    from granflow.fields.voronoi import footprint_polygon

    # a lone ball, r = 1: 32 segments per quarter circle make the inscribed 128-gon,
    # area (128 / 2) sin(2 pi / 128) = 3.14033116 (33 would give 3.14040...)
    F = footprint_polygon(np.array([[0.0, 0.0]]), 2.0)
    assert F.area == pytest.approx(64 * math.sin(2 * math.pi / 128), rel=1e-12)
    # quad_segs = 1, a pair 3 apart: each disk is a diamond (area 2) and each stadium cap a
    # triangle (half a diamond): the union is the 2 x 3 rectangle + two half diamonds = 8
    F = footprint_polygon(np.array([[0.0, 0.0], [3.0, 0.0]]), 2.0, quad_segs=1)
    assert F.area == pytest.approx(8.0, rel=1e-12)


def test_exact_cells_default_resolution_and_two_close_balls():
    from granflow.fields.voronoi import modified_voronoi_cells

    cells, areas, F = modified_voronoi_cells(np.array([[20.0, 20.0]]), 2.0, (0.0, 50.0, 0.0, 50.0))
    assert areas[0] == pytest.approx(64 * math.sin(2 * math.pi / 128), rel=1e-12)  # the 128-gon
    # two balls 0.2 apart (r = 1): the Voronoi diagram must reach the whole footprint, not
    # only the centres' small envelope: the two cells are the two halves of the stadium,
    # area 128-gon + 2 r L = 3.14033 + 0.4 each half 1.77017
    cells, areas, F = modified_voronoi_cells(np.array([[20.0, 20.0], [20.2, 20.0]]), 2.0,
                                             (0.0, 50.0, 0.0, 50.0))
    want = 64 * math.sin(2 * math.pi / 128) + 0.4
    assert F.area == pytest.approx(want, rel=1e-9)
    np.testing.assert_allclose(areas, [want / 2, want / 2], rtol=1e-9)


def test_masked_average_of_an_even_box_is_not_the_raw_field():
    # size 2: scipy's even window covers pixels i - 1 and i (zero beyond the image). Row
    # [2, 4, 6] on a full mask: sums of nu over the 2 x 2 boxes 2, 6, 10, of the mask 1, 2, 2
    # -> 2, 3, 5
    out = masked_average(np.array([[2.0, 4.0, 6.0]]), np.ones((1, 3), bool), 2)
    np.testing.assert_allclose(out, [[2.0, 3.0, 5.0]], rtol=1e-12)


def test_safe_divide_by_fractional_weights():
    from granflow.fields.average import safe_divide

    got = safe_divide(np.array([1.0, 3.0, 2.0]), np.array([0.5, 1.5, 0.0]))
    assert got[0] == 2.0 and got[1] == 2.0 and np.isnan(got[2])


def test_track_velocities_returns_a_fresh_index_and_no_extra_column():
    tr = pd.DataFrame({"frame": [1, 0], "particle": [0, 0], "x": [1.0, 0.0], "z": [0.0, 0.0]},
                      index=[7, 3])
    v = track_velocities(tr, pd.Series([0.0, 0.5], index=[0, 1]))
    assert v.columns.tolist() == ["frame", "particle", "x", "z", "vx", "vz"]
    assert v.index.tolist() == [0, 1] and v.vx.tolist() == [2.0, 2.0]


def test_a_b_from_cm_smooths_by_default_at_50_hz():
    from granflow.fields.kinematics import a_b_from_cm

    # z = A sin(w t), A = 1 mm, f = 50 Hz, dt = 0.1 ms. The central second difference of a
    # sine is exactly -(4/dt^2) sin^2(w dt/2) A sin(w t); the 5 ms top-hat on 0.1 ms samples
    # is 49 samples of weight 1 and one of 1/2 at each end (sum 50), which multiplies a sine
    # by R = (1 + 2 sum_{k=1..24} cos(k w dt) + cos(25 w dt)) / 50 = 0.90 (a 10 % cut of a
    # 10 g peak: without smoothing, or a 1 s top-hat, this fails by about 1 g)
    dt, f, A, g = 1e-4, 50.0, 1.0, 9.81
    w = 2 * math.pi * f
    t = np.arange(4000) * dt
    R = (1 + 2 * sum(math.cos(k * w * dt) for k in range(1, 25)) + math.cos(25 * w * dt)) / 50
    assert 0.89 < R < 0.91
    a = -(4 / dt**2) * math.sin(w * dt / 2) ** 2 * A * 1e-3 * R * np.sin(w * t)  # m/s^2
    got = a_b_from_cm(A * np.sin(w * t), dt, 1.0, g=g)
    mid = slice(100, 3900)
    np.testing.assert_allclose(got[mid], (a[mid] + g) / g, rtol=0, atol=1e-9)
    # smoothing 0: the raw second difference
    raw = a_b_from_cm(A * np.sin(w * t), dt, -1.0, smoothing=0.0, g=g)
    np.testing.assert_allclose(raw[mid], -((a[mid] / R + g) / g), rtol=0, atol=1e-9)


def test_raster_frame_of_a_one_pixel_cell_by_hand():
    # h = 0.5, D = 0.5 (r = 0.25) centred on pixel (0, 0)'s centre (0.25, 0.25): the next pixel
    # centres are 0.5 away, so the cell is that one pixel, area 0.25 (< 1), and
    # nu = (pi 0.25^2) / 0.25 = pi / 4
    g = PixelGrid(0.0, 0.0, 0.5, 3, 3)
    nu, label, area = raster_frame(np.array([[0.25, 0.25]]), 0.5, g, (0.0, 1.5, 0.0, 1.5))
    assert (label == 0).sum() == 1 and label[0, 0] == 0
    np.testing.assert_allclose(area, [0.25], rtol=1e-15)
    assert nu[0, 0] == pytest.approx(math.pi / 4, rel=1e-12) and nu.sum() == nu[0, 0]


@pytest.mark.parametrize("pts, diameter, pair", [
    ([[0.0, 0.0], [1e17, 0.0], [2.0, 0.0]], 2.0, [0, 2]),  # spread along x: 5e16 bins of 2 D
    ([[0.0, 0.0], [0.0, 1e17], [0.0, 2.0]], 2.0, [0, 2]),  # along z
    ([[-1e17, 0.0], [1e17, 0.0], [-1e17, 1.0]], 2.0, [0, 2]),  # centred on x = 0
    ([[0.0, 0.0], [1e8, 0.0], [1e-9, 0.0]], 1e-9, [0, 2]),  # tiny balls, 5e16 bins of 2 D
])
def test_close_pairs_of_sparse_centres_never_build_a_bin_per_2d(pts, diameter, pair):
    # more bins than about four per centre: the k-d tree, so a far-apart set costs nothing
    # (a cell list would need ~1e17 bins here and fail to allocate). The one close pair is
    # centres 0 and 2: 2 or 1 apart at D = 2 (< 4), 1e-9 apart at D = 1e-9 (< 2e-9)
    np.testing.assert_array_equal(close_pairs(np.array(pts), diameter), [pair])
