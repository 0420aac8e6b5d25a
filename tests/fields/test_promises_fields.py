"""Field-pipeline promises that a by-construction test cannot see (issue 13): the average
really spans 2 D, repeats that differ combine as a frame-weighted mean, keep_2d, the
footprint's area by hand, and a camera calibration checked against hand numbers."""

import math

import numpy as np
import pandas as pd
import pytest

from granflow.fields import PixelGrid, Settings, fields_from_repeats, modified_voronoi_cells, raster_frame, validate
from granflow.fields.camera import Calibration, match_error, render_frame, render_frames, track_frames
from granflow.fields.synthetic import freefall_tracks
from granflow.tracks import TracksMeta

D = 3.175
W, H = 17.5 * D, 20 * D


def _lattice(spacing, rows, z0, per_row_width=W):
    """Hexagonal rows of the given spacing starting at height z0 (centres)."""
    pts = []
    for r in range(rows):
        x0 = 0.5 * D + (0.5 * spacing if r % 2 else 0.0)
        xs = np.arange(x0, per_row_width - 0.5 * D + 1e-9, spacing)
        pts += [(x, z0 + r * spacing * math.sqrt(3) / 2) for x in xs]
    return np.array(pts)


def _step_packing():
    """Close-packed rows below, rows 1.3 D apart above: a step of nu inside one footprint."""
    lo = _lattice(D, 6, 0.5 * D)
    top = lo[:, 1].max()
    hi = _lattice(1.3 * D, 6, top + 1.15 * D)
    return np.vstack([lo, hi])


def _static_repeat(pts, n_frames=3, shift=0.0):
    rows = [pd.DataFrame({"frame": f, "particle": np.arange(len(pts)), "x": pts[:, 0],
                          "z": pts[:, 1] + shift}) for f in range(n_frames)]
    tr = pd.concat(rows, ignore_index=True)
    fr = pd.DataFrame({"frame": np.arange(n_frames), "time": np.arange(n_frames) / 840.0})
    meta = TracksMeta(frame_rate=840.0, diameter=D, cell_width=W, cell_height=H, scenario="freefall",
                      release_frame=0)
    return validate(tr, fr, meta)


def _box_mean(img, n):
    """Plain n x n window mean by 2D cumulative sums (valid part: output[i, j] is the mean
    of img[i:i+n, j:j+n])."""
    c = np.pad(img, ((1, 0), (1, 0))).cumsum(0).cumsum(1)
    return (c[n:, n:] - c[:-n, n:] - c[n:, :-n] + c[:-n, :-n]) / n**2


def test_average_spans_2d_on_a_step_profile():
    pts = _step_packing()
    ds = fields_from_repeats([_static_repeat(pts)], Settings(keep_2d=True))
    grid = PixelGrid.covering(W, H, D / 20)
    nu, label, _ = raster_frame(pts, D, grid, (0.0, W, 0.0, H))
    n = 41  # 2 D at D/20 per pixel (odd: a centred window)
    ref = _box_mean(nu, n)  # ref[i, j] is centred on pixel (i + 20, j + 20)
    # compare where the whole window lies inside the footprint (the masked average is then
    # the plain window mean), across the step between the two lattices
    inside = _box_mean((label >= 0).astype(float), n) == 1.0
    got = ds.nu2d.values[0][20:-20, 20:-20]
    assert inside.sum() > 2000
    step_rows = (np.abs(np.diff(ref, axis=0)) > 1e-3).any(axis=1)
    assert step_rows.sum() > 10  # the window really meets the step
    assert np.allclose(got[inside], ref[inside], rtol=2e-6, atol=1e-6)
    # keep_2d: the stored 2D field is the one whose horizontal average is nu(z)
    assert np.allclose(ds.nu.values[0], ds.nu2d.values[0].sum(axis=1) * grid.h / W, rtol=1e-5)
    # a 1 D window would differ on the ramp by more than 1e-3
    half = _box_mean(nu, 21)[10:-10, 10:-10]  # centred on the same pixels
    assert np.abs(half[inside] - ref[inside]).max() > 1e-2


def test_repeats_that_differ_combine_as_a_frame_weighted_mean():
    a = freefall_tracks(n=117, t_before=0.0, t_after=4 / 840.0)  # 5 frames
    b = freefall_tracks(n=85, t_before=0.0, t_after=2 / 840.0)  # 3 frames, fewer balls
    ra, rb = validate(*a), validate(*b)
    s = Settings()
    da = fields_from_repeats([ra], s)
    db = fields_from_repeats([validate(*b)], s)
    both = fields_from_repeats([validate(*a), rb], s)
    assert list(both.n_samples.values) == [2, 2, 2, 1, 1]
    # bins 0-2 hold frames of both (weights 1 : 1), bins 3-4 only repeat a
    exp = np.vstack([(da.nu.values[:3] + db.nu.values[:3]) / 2, da.nu.values[3:]])
    assert np.allclose(both.nu.values, exp, rtol=1e-12)
    # different repeats: the mean is not either repeat
    assert np.abs(da.nu.values[:3] - db.nu.values[:3]).max() > 0.1
    # a 2-frame repeat of b weighted against 5 of a: counts, not repeats, weigh
    c = fields_from_repeats([validate(*a), validate(*b), validate(*b)], s)
    exp = np.vstack([(da.nu.values[:3] + 2 * db.nu.values[:3]) / 3, da.nu.values[3:]])
    assert np.allclose(c.nu.values, exp, rtol=1e-12)


def test_footprint_of_two_balls_is_a_stadium_by_hand():
    # two balls 1.5 D apart: F = disk of D/2 at each end + D x 1.5 D rectangle between
    pts = np.array([[20.0, 30.0], [20.0 + 1.5 * D, 30.0]])
    cells, areas, F = modified_voronoi_cells(pts, D, (0.0, W, 0.0, H), quad_segs=128)
    stadium = math.pi * D**2 / 4 + 1.5 * D * D
    assert F.area == pytest.approx(stadium, rel=1e-4)
    assert np.allclose(areas, stadium / 2, rtol=1e-4)  # the bisector halves it
    grid = PixelGrid.covering(W, H, D / 40)
    nu, label, area = raster_frame(pts, D, grid, (0.0, W, 0.0, H))
    assert np.allclose(area, stadium / 2, rtol=5e-3)
    assert np.allclose(nu[label >= 0], (math.pi * D**2 / 4) / (stadium / 2), rtol=5e-3)
    # 2.1 D apart: no stadium, two lone disks (each cell pi D^2/4, nu = 1)
    pts[1, 0] = 20.0 + 2.1 * D
    _, areas, F = modified_voronoi_cells(pts, D, (0.0, W, 0.0, H), quad_segs=128)
    assert F.area == pytest.approx(math.pi * D**2 / 2, rel=1e-4)


def test_raster_labels_are_the_nearest_centre_inside_the_footprint():
    rng = np.random.default_rng(5)
    pts = np.column_stack([rng.uniform(D, W - D, 40), rng.uniform(D, H - D, 40)])
    grid = PixelGrid.covering(W, H, D / 10)
    _, label, _ = raster_frame(pts, D, grid, (0.0, W, 0.0, H))
    X, Z = np.meshgrid(grid.x, grid.z)
    c = np.column_stack([X.ravel(), Z.ravel()])
    d2 = ((c[:, None, :] - pts[None, :, :]) ** 2).sum(-1)
    nearest = d2.argmin(1).reshape(X.shape)
    # in F: within D/2 of a centre, or of a segment between centres closer than 2 D
    inF = (d2.min(1) <= (D / 2) ** 2)
    for i in range(len(pts)):
        for j in range(i + 1, len(pts)):
            ab = pts[j] - pts[i]
            if ab @ ab >= (2 * D) ** 2:
                continue
            t = np.clip(((c - pts[i]) @ ab) / (ab @ ab), 0, 1)
            e = c - pts[i] - t[:, None] * ab
            inF |= (e**2).sum(1) <= (D / 2) ** 2
    inF = inF.reshape(X.shape)
    assert np.array_equal(label >= 0, inF)
    assert np.array_equal(label[inF], nearest[inF])


# ------------------------------------------------------------------ camera calibration

def test_calibration_against_hand_numbers():
    cal = Calibration.for_cell()  # 20 px per D, 8 px margin, cell height 20 D
    assert cal.mm_per_pixel == pytest.approx(3.175 / 20)
    # x = 10 mm: 10 / 0.15875 + 7.5 = 70.4921 px; z = 20 mm: 7.5 + 400 - 125.984 = 281.516 px
    c, r = cal.to_pixel(10.0, 20.0)
    assert float(c) == pytest.approx(70.4921, abs=1e-3) and float(r) == pytest.approx(281.5157, abs=1e-3)
    img = render_frame(np.array([10.0]), np.array([20.0]), cal, (416, 366), rng=np.random.default_rng(0),
                       read_noise=0.0, gain=0.0)
    row, col = np.unravel_index(np.argmax(img), img.shape)
    assert (row, col) in {(281, 70), (282, 70), (281, 71), (282, 71)}


def test_tracking_with_a_wrong_calibration_fails_the_accuracy_check(tmp_path):
    tr, _, _ = freefall_tracks(n=117, t_before=0.0, t_after=2 / 840.0)
    tr = tr.copy()
    tr[["x", "z"]] += np.random.default_rng(1).uniform(-0.15, 0.15, (len(tr), 2))  # subpixel
    tr["z"] -= 10.0
    true = Calibration.for_cell()
    imgs = render_frames(tr, true, (416, 366), D, seed=2)
    wrong = Calibration(true.mm_per_pixel * 1.005, true.origin_col, true.origin_row)  # 0.5 % scale
    found_ok = track_frames(imgs, true, D, out=tmp_path / "ok.parquet")
    found_bad = track_frames(imgs, wrong, D, out=tmp_path / "bad.parquet")
    rms_ok = np.sqrt(np.mean(match_error(tr, found_ok, 0.5 * D) ** 2)) / D
    err_bad = match_error(tr, found_bad, 0.5 * D)
    rms_bad = np.sqrt(np.mean(np.where(np.isfinite(err_bad), err_bad, 0.5 * D) ** 2)) / D
    assert rms_ok <= 0.002
    # 0.5 % of the ~50 mm from the origin is ~0.25 mm = 8 % of D: far outside 0.2 % of D
    assert rms_bad > 0.01
