"""The pipeline's fast paths against independent slow references of the same definitions.

* ``raster_frame`` (numba: row slabs of the stadiums, chords of the end disks and of the
  nearest-centre reach) against a brute-force numpy evaluation of SPEC §8.1 at every pixel
  centre: in F (distance to some centre or to some pair segment (< 2 D) <= D/2), in the
  container, label = nearest centre (lowest index on a tie). Labels must be equal; pixels
  within 1e-9 D of a decision boundary (distance = D/2, or a bisector) are not compared.
* the raster cell areas against the exact shapely areas of the same cells (pixel sampling:
  |error| <= perimeter x pixel size).
* ``cell_average_profiles`` (ring buffer of rows, no images) against the row sums of
  ``masked_average`` (scipy.ndimage) of each filled image: relative 1e-12.
"""

import math

import numpy as np
import pytest

from granflow.fields import PixelGrid, masked_average, modified_voronoi_cells, raster_frame
from granflow.fields.average import cell_average_profiles, cell_averages, kernel_size
from granflow.fields.synthetic import hex_packing
from granflow.fields.voronoi import row_window, sub_grid

D = 3.175


def _seg_dist(px, pz, a, b):
    """Distance from pixel centres (px, pz) to segment a-b, plain numpy."""
    dx, dz = b[0] - a[0], b[1] - a[1]
    L2 = dx * dx + dz * dz
    if L2 == 0.0:
        return np.hypot(px - a[0], pz - a[1])
    t = np.clip(((px - a[0]) * dx + (pz - a[1]) * dz) / L2, 0.0, 1.0)
    return np.hypot(px - a[0] - t * dx, pz - a[1] - t * dz)


def brute_force_labels(pts, grid, container):
    """SPEC §8.1 at every pixel centre, O(pixels x (N + pairs)); -1 outside; and a mask of
    the pixels within 1e-9 D of a decision boundary."""
    X, Z = np.meshgrid(grid.x, grid.z)
    r = 0.5 * D
    dist = np.stack([np.hypot(X - x, Z - z) for x, z in pts])  # (N, nz, nx)
    seg = [np.min(dist, axis=0)]
    n = len(pts)
    for i in range(n):
        for j in range(i + 1, n):
            if math.hypot(*(pts[i] - pts[j])) < 2 * D:
                seg.append(_seg_dist(X, Z, pts[i], pts[j]))
    dF = np.min(np.stack(seg), axis=0)
    xmin, xmax, zmin, zmax = container
    inside = (dF <= r) & (X >= xmin) & (X <= xmax) & (Z >= zmin) & (Z <= zmax)
    label = np.where(inside, np.argmin(dist, axis=0), -1)
    srt = np.sort(dist, axis=0)
    gap = srt[1] - srt[0] if n > 1 else np.full(inside.shape, np.inf)
    tie = (gap > 0) & (gap < 1e-9 * D)  # a near tie (an exact one: both pick the lowest index)
    unsure = (np.abs(dF - r) < 1e-9 * D) | (inside & tie)
    return label, unsure


def _cases():
    rng = np.random.default_rng(11)
    W, H = 6.3 * D, 5.1 * D
    out = []
    for k in range(6):  # loose and dense random layers, centres clipped onto the walls
        n = 14 + 3 * k
        p = np.column_stack([rng.uniform(0, W, n), rng.uniform(0.3 * D, (1.5 + 0.4 * k) * D, n)])
        p[:, 0] = np.clip(p[:, 0] + rng.normal(0, 0.3 * D, n), 0, W)
        out.append((p, W, H, (0.0, W, rng.uniform(0, 0.6 * D), H)))
    # special geometry: vertical, horizontal and diagonal pairs, a pair just under 2 D,
    # two coincident centres, centres on the side walls
    p = np.array([[1.0 * D, 1.0 * D], [1.0 * D, 2.3 * D], [2.5 * D, 1.0 * D], [4.49 * D, 1.0 * D],
                  [3.2 * D, 3.0 * D], [4.1 * D, 3.9 * D], [0.0, 3.5 * D], [6.3 * D, 2.0 * D],
                  [5.2 * D, 2.6 * D], [5.2 * D, 2.6 * D]])
    out.append((p, W, H, (0.0, W, 0.0, H)))
    return out


@pytest.mark.parametrize("case", range(7))
@pytest.mark.parametrize("ppd", [7, 16])
def test_raster_labels_equal_a_brute_force_evaluation_of_the_definition(case, ppd):
    pts, W, H, container = _cases()[case]
    grid = PixelGrid.covering(W, H, D / ppd)
    want, unsure = brute_force_labels(pts, grid, container)
    _, label, area = raster_frame(pts, D, grid, container)
    assert unsure.sum() < 0.03 * unsure.size  # (the special case puts pixel centres on bisectors)
    np.testing.assert_array_equal(label[~unsure], want[~unsure])
    # the cropped grid the pipeline uses gives the same labels on its rows
    i0, i1 = row_window(grid, pts[:, 1].min(), pts[:, 1].max(), D)
    _, lab_sub, area_sub = raster_frame(pts, D, sub_grid(grid, i0, i1), container)
    np.testing.assert_array_equal(lab_sub, label[i0:i1])
    assert np.all(label[:i0] == -1) and np.all(label[i1:] == -1)
    np.testing.assert_array_equal(area_sub, area)


def test_coincident_centres_do_not_fail_and_the_first_keeps_the_cell():
    pts = _cases()[6][0]
    W, H = 6.3 * D, 5.1 * D
    grid = PixelGrid.covering(W, H, D / 12)
    nu, label, area = raster_frame(pts, D, grid, (0.0, W, 0.0, H))
    _, lab1, area1 = raster_frame(pts[:-1], D, grid, (0.0, W, 0.0, H))
    np.testing.assert_array_equal(label, lab1)  # the duplicate (last) gets no pixel
    assert area[-1] == 0.0 and np.array_equal(area[:-1], area1)
    assert np.isfinite(nu).all()


def test_raster_areas_match_the_exact_shapely_cells_within_the_pixel_sampling():
    W = 17.5 * D
    pts = hex_packing(60, D, W, jitter=0.15 * D, seed=8)
    pts[:, 1] += 0.2 * D
    box = (0.0, W, 0.0, 8 * D)
    h = D / 20
    grid = PixelGrid.covering(W, 8 * D, h)
    cells, exact, _ = modified_voronoi_cells(pts, D, box, quad_segs=64)
    _, _, area = raster_frame(pts, D, grid, box)
    perim = np.array([c.length for c in cells])
    assert np.all(np.abs(area - exact) <= perim * h)
    assert abs(area.sum() / exact.sum() - 1) < 2e-3


@pytest.mark.parametrize("size", [1, 3, 9, 41, 999])
def test_cell_average_profiles_are_the_row_sums_of_the_masked_average(size):
    W = 17.5 * D
    pts = hex_packing(70, D, W, jitter=0.1 * D, seed=5)
    grid = PixelGrid.covering(W, 7 * D, D / 10)
    _, label, _ = raster_frame(pts, D, grid, (0.0, W, 0.0, 7 * D))
    rng = np.random.default_rng(6)
    vals = rng.normal(2.0, 1.0, size=(4, len(pts)))
    got = cell_average_profiles(label, vals, size, {})
    mask = label >= 0
    for c in range(4):
        img = np.where(mask, vals[c][np.maximum(label, 0)], 0.0)
        want = masked_average(img, mask, size).sum(axis=1)
        np.testing.assert_allclose(got[c], want, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(cell_average_profiles(label, vals, size), got)  # no scratch given
    # and the images' path agrees with it
    np.testing.assert_allclose(cell_averages(label, vals, size).sum(axis=2), got, rtol=1e-12, atol=1e-12)


def test_pipeline_profiles_do_not_depend_on_keeping_the_2d_fields():
    """repeat_sums takes the row-sum path unless keep_2d; both give the same profiles."""
    import pandas as pd

    from granflow.fields import Settings, validate
    from granflow.fields.pipeline import repeat_sums
    from granflow.tracks import TracksMeta

    W, H = 17.5 * D, 20 * D
    rng = np.random.default_rng(3)
    base = hex_packing(60, D, W, jitter=0.05 * D)
    base[:, 1] += 2 * D
    rows = []
    for f in range(4):
        p = base + rng.normal(0, 0.2 * D, base.shape) * [1, 0.3]
        p[:, 0] = np.clip(p[:, 0], 0, W)
        vx = rng.normal(0, 50, len(p))
        vx[3] = np.nan  # a particle without velocity: the separate weight channel
        rows.append(pd.DataFrame({"frame": f, "particle": np.arange(len(p)), "x": p[:, 0], "z": p[:, 1],
                                  "vx": vx, "vz": rng.normal(0, 50, len(p))}))
    frames = pd.DataFrame({"frame": np.arange(4), "time": np.arange(4) / 840.0, "fz_lid": 0.0})
    meta = TracksMeta(frame_rate=840.0, diameter=D, cell_width=W, cell_height=H, scenario="freefall",
                      release_frame=0, extra={"ball_mass": 1e-4})
    rep = validate(pd.concat(rows, ignore_index=True), frames, meta)
    a = repeat_sums(rep, Settings(pixels_per_diameter=8))
    b = repeat_sums(rep, Settings(pixels_per_diameter=8, keep_2d=True))
    np.testing.assert_allclose(a["nu"], b["nu"], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(a["vel"], b["vel"], rtol=1e-12, atol=1e-12)
    assert a["nu"].sum() > 0 and not np.allclose(a["vel"][:, 0], a["nu"])


def _pairs_by_hand(p):
    n = len(p)
    return {(i, j) for i in range(n) for j in range(i + 1, n) if math.hypot(*(p[i] - p[j])) < 2 * D}


def _assert_same_pairs(got, want):
    """got == want as sets of pairs, with a short message: pytest's own explanation of two
    unequal sets of hundreds of pairs is a difflib diff that ran for over 50 s under CI=true
    (no truncation), which made the cell_list_neighbours mutant a timeout (docs/testing.md)."""
    missing, extra = want - got, got - want
    assert not missing and not extra, (f"{len(missing)} pairs missing (e.g. {sorted(missing)[:3]}), "
                                       f"{len(extra)} extra (e.g. {sorted(extra)[:3]})")


def test_close_pairs_cell_list_and_tree_give_every_pair_closer_than_2d():
    from granflow.fields.voronoi import close_pairs

    rng = np.random.default_rng(21)
    p = np.column_stack([rng.uniform(0, 12 * D, 150), rng.uniform(0, 5 * D, 150)])
    p[0], p[1], p[2] = [0.0, 0.0], [2 * D, 0.0], [0.0, 2 * D * (1 - 1e-12)]  # 2 D exactly: not a pair
    got = close_pairs(p, D)
    pairs = set(map(tuple, got))
    assert np.all(got[:, 0] < got[:, 1])
    want = _pairs_by_hand(p)
    _assert_same_pairs(pairs, want)
    assert len(got) == len(want)  # no pair twice
    assert (0, 2) in pairs and (0, 1) not in pairs
    far = np.vstack([p[:20], [[1e6, 1e6]]])  # sparse: the k-d tree path, same pairs
    _assert_same_pairs(set(map(tuple, close_pairs(far, D))), _pairs_by_hand(far))
    dense = np.repeat(p[3:5], 60, axis=0)  # many coincident centres: the pair list grows
    _assert_same_pairs(set(map(tuple, close_pairs(dense, D))), _pairs_by_hand(dense))
