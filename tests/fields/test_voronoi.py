import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from granflow.fields import PixelGrid, masked_average, modified_voronoi_cells, raster_frame
from granflow.fields.average import horizontal_average, kernel_size
from granflow.fields.synthetic import hex_packing

D = 3.175
W, H = 17.5 * D, 20 * D
BOX = (0.0, W, 0.0, H)
GRID = PixelGrid.covering(W, H, D / 20)
HEX_NU = math.pi / (2 * math.sqrt(3))


def test_hexagonal_packing_bulk_is_close_packed():
    pts = hex_packing(17 * 12, D, W)
    nu, label, area = raster_frame(pts, D, GRID, BOX)
    sm = masked_average(nu, label >= 0, kernel_size(2 * D, GRID.h))
    zi = (GRID.z > 3 * D) & (GRID.z < 8 * D)
    xi = (GRID.x > 3 * D) & (GRID.x < 14 * D)
    assert abs(sm[np.ix_(zi, xi)].mean() / HEX_NU - 1) < 0.01
    assert abs(nu[np.ix_(zi, xi)].mean() / HEX_NU - 1) < 0.01
    cells, exact, _ = modified_voronoi_cells(pts, D, BOX)
    inner = (pts[:, 0] > 2 * D) & (pts[:, 0] < W - 2 * D) & (pts[:, 1] > 2 * D) & (pts[:, 1] < 8 * D)
    assert np.allclose(exact[inner], math.sqrt(3) / 2 * D**2, rtol=1e-3)


def test_cell_areas_sum_to_footprint_area():
    pts = hex_packing(117, D, W, jitter=0.08 * D, seed=3)
    pts[:, 1] += 3 * D
    cells, exact, F = modified_voronoi_cells(pts, D, BOX)
    assert abs(exact.sum() / F.area - 1) < 1e-9
    _, label, area = raster_frame(pts, D, GRID, BOX)
    assert abs(area.sum() / F.area - 1) < 5e-3  # pixel sampling of the same region
    assert np.median(np.abs(area / exact - 1)) < 0.01


def test_isolated_ball_keeps_its_disk():
    pts = np.array([[10.0, 30.0], [40.0, 30.0]])  # 30 mm apart: no stadium
    cells, exact, _ = modified_voronoi_cells(pts, D, BOX, quad_segs=64)
    assert np.allclose(exact, math.pi * D**2 / 4, rtol=1e-3)
    nu, label, area = raster_frame(pts, D, GRID, BOX)
    assert np.all(np.isfinite(area)) and np.all(area > 0)
    assert np.allclose(area, math.pi * D**2 / 4, rtol=0.01)
    assert abs(nu[label == 0].mean() - 1.0) < 0.01  # a lone ball fills its own disk: nu ~ 1


def test_container_cuts_cells_at_the_plate():
    pts = hex_packing(34, D, W, z0=5.0 + 0.5 * D)
    _, label, _ = raster_frame(pts, D, GRID, (0.0, W, 5.0, H))
    assert not np.any(label[GRID.z < 5.0] >= 0)
    assert np.any(label[GRID.z > 5.0] >= 0)


def test_raster_integrates_to_n_balls():
    pts = hex_packing(85, D, W, jitter=0.1 * D, seed=1)
    nu, _, _ = raster_frame(pts, D, GRID, BOX)
    assert abs(nu.sum() * GRID.h**2 / (math.pi * D**2 / 4) - 85) < 1e-9


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.2, 3.0))
def test_masked_average_keeps_uniform_field_and_does_not_leak(seed, value):
    rng = np.random.default_rng(seed)
    mask = np.zeros((80, 70), bool)
    for _ in range(6):
        i, j, r = rng.integers(0, 80), rng.integers(0, 70), rng.integers(3, 15)
        ii, jj = np.ogrid[:80, :70]
        mask |= (ii - i) ** 2 + (jj - j) ** 2 <= r * r
    nu = np.where(mask, value, rng.uniform(5, 9, mask.shape))  # garbage outside the mask
    out = masked_average(nu, mask, 41)
    assert np.allclose(out[mask], value, rtol=1e-10)
    assert np.all(out[~mask] == 0.0)


def test_masked_average_smooths_a_step():
    mask = np.ones((60, 60), bool)
    nu = np.zeros((60, 60))
    nu[:, 30:] = 1.0
    out = masked_average(nu, mask, 11)
    assert 0.0 < out[30, 29] < 1.0 and 0.0 < out[30, 30] < 1.0
    assert abs(horizontal_average(out, 1.0, 60.0)[30] - 0.5) < 1e-12


def test_cell_averages_equal_masked_average_of_each_filled_image():
    """The pipeline's fused fill + box sums + division is the masked average of SPEC §8.2."""
    from granflow.fields.average import cell_averages

    pts = hex_packing(17 * 6 - 3, D, W, jitter=0.05 * D, seed=2)
    _, label, area = raster_frame(pts, D, GRID, BOX)
    rng = np.random.default_rng(4)
    vals = rng.normal(size=(3, len(pts)))
    size = kernel_size(2 * D, GRID.h)
    got = cell_averages(label, vals, size)
    for c in range(3):
        img = np.where(label >= 0, vals[c][np.maximum(label, 0)], 0.0)
        want = masked_average(img, label >= 0, size)
        np.testing.assert_allclose(got[c], want, rtol=0, atol=1e-12)
    assert np.all(got[:, label < 0] == 0.0)
