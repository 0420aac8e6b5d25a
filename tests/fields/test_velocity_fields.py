"""Velocity and granular-temperature fields from particles (SPEC §8.5) on synthetic tracks
with known answers: a uniform temperature and a uniform shear."""

import numpy as np
import pandas as pd
import pytest

from granflow.fields import Settings, fields_from_repeats, validate
from granflow.fields.synthetic import hex_packing
from granflow.tracks import TracksMeta

D = 3.175
W, H = 17.5 * D, 20.0 * D
G_MM = 9806.65  # mm/s^2
N_FRAMES = 40
ROWS = 9


def _static_layer(vel, n_frames=N_FRAMES, seed=0):
    """A packing of ROWS hexagonal rows at rest on the floor (free-fall scenario, no plunger),
    with per-particle per-frame velocities ``vel(rng, p) -> (vx, vz)`` [mm/s]."""
    p0 = hex_packing(17 * ROWS - ROWS // 2, D, W)
    rng = np.random.default_rng(seed)
    rows = []
    for f in range(n_frames):
        vx, vz = vel(rng, p0)
        rows.append(pd.DataFrame({"frame": f, "particle": np.arange(len(p0)), "x": p0[:, 0], "z": p0[:, 1],
                                  "vx": vx, "vz": vz}))
    tracks = pd.concat(rows, ignore_index=True)
    frames = pd.DataFrame({"frame": np.arange(n_frames), "time": np.arange(n_frames) / 840.0,
                           "fz_lid": 0.0})
    meta = TracksMeta(frame_rate=840.0, diameter=D, cell_width=W, cell_height=H, scenario="freefall",
                      release_frame=0, extra={"ball_mass": 1e-4, "engine": "synthetic"})
    # all frames in one time bin, D/10 pixels (kernel 21 px = 2.1 D)
    ds = fields_from_repeats([validate(tracks, frames, meta)], Settings(time_bin=1.0, pixels_per_diameter=10))
    return ds.isel(time=0), p0


def _interior(ds, p0, margin=1.5 * D):
    z = ds.z.values
    return (z > p0[:, 1].min() + margin) & (z < p0[:, 1].max() - margin)


def test_uniform_temperature_comes_back_in_units_of_gD():
    sigma = 50.0  # mm/s, each component, independent per particle and frame
    one, p0 = _static_layer(lambda rng, p: (rng.normal(0, sigma, len(p)), rng.normal(0, sigma, len(p))))
    for v in ("u", "w", "T", "T_x", "T_z"):
        assert v in one and one[v].attrs["units"]
    # T is in units of g D: CF units "1", the reduced unit named in the long_name
    assert one["w"].attrs["units"] == "mm/s" and one["T"].attrs["units"] == "1"
    assert "in units of g D" in one["T"].attrs["long_name"]
    k = _interior(one, p0)
    # by hand: T = sigma^2 / (g D) = 2500 / (9806.65 * 3.175) = 2500 / 31136.1 = 0.080293
    t_ref = 0.080293
    # statistics: ~40 balls in the 2 D window x 40 frames per z: SE of a variance ~ 3.5 %;
    # averaged over ~4 independent windows of the interior: ~ 2 %; tolerance 6 %
    for v in ("T_x", "T_z", "T"):
        assert float(one[v].values[k].mean()) == pytest.approx(t_ref, rel=0.06), v
    # zero mean flow: |mean| within 4 SE (SE of a mean ~ 50 / sqrt(1600) = 1.25 mm/s)
    assert abs(float(one.u.values[k].mean())) < 5.0 and abs(float(one.w.values[k].mean())) < 5.0
    # empty rows above the layer have no velocity at all
    assert np.isnan(one["T"].values[one.z.values > p0[:, 1].max() + 2 * D]).all()


def test_uniform_shear_gives_the_mean_flow_and_only_the_window_broadening():
    gamma = 100.0  # 1/s
    zc = 4.0 * D
    one, p0 = _static_layer(lambda rng, p: (gamma * (p[:, 1] - zc), np.zeros(len(p))))
    k = _interior(one, p0)
    z = one.z.values[k]
    slope, icpt = np.polyfit(z - zc, one.u.values[k], 1)
    assert slope == pytest.approx(gamma, rel=0.03)
    assert abs(icpt) < 0.1 * gamma * D
    assert np.all(np.abs(one.u.values[k] - gamma * (z - zc)) < 0.3 * gamma * D)
    # no vertical motion: w and T_z vanish exactly (T_x does not leak into T_z)
    assert np.allclose(one.w.values[k], 0.0, atol=1e-9) and np.allclose(one.T_z.values[k], 0.0, atol=1e-12)
    # T_x is the variance of the mean flow over the averaging window (no thermal motion): by hand,
    # a window of L = 2.1 D (21 px at D/10) over rows dz = (sqrt 3 / 2) D apart:
    # Var z = L^2/12 + dz^2/12 = 0.3675 D^2 + 0.0625 D^2 = 0.4300 D^2, so
    # T_x = gamma^2 * 0.4300 D^2 / (g D) = 1e4 * 0.4300 * 3.175 / 9806.65 = 1.392 (g D)
    assert float(one.T_x.values[k].mean()) == pytest.approx(1.392, rel=0.15)
    assert float(one["T"].values[k].mean()) == pytest.approx(1.392 / 2, rel=0.15)


def test_keep_2d_stores_the_x_resolved_fields(tmp_path):
    sigma = 30.0
    p0 = hex_packing(17 * 4 - 2, D, W)
    rng = np.random.default_rng(3)
    rows = [pd.DataFrame({"frame": f, "particle": np.arange(len(p0)), "x": p0[:, 0], "z": p0[:, 1],
                          "vx": rng.normal(0, sigma, len(p0)), "vz": rng.normal(0, sigma, len(p0))})
            for f in range(6)]
    frames = pd.DataFrame({"frame": np.arange(6), "time": np.arange(6) / 840.0, "fz_lid": 0.0})
    meta = TracksMeta(frame_rate=840.0, diameter=D, cell_width=W, cell_height=H, scenario="freefall",
                      release_frame=0, extra={"ball_mass": 1e-4})
    s = Settings(time_bin=1.0, pixels_per_diameter=8, keep_2d=True)
    ds = fields_from_repeats([validate(pd.concat(rows, ignore_index=True), frames, meta)], s)
    for v in ("nu2d", "u2d", "w2d", "T2d"):
        assert ds[v].dims == ("time", "z", "x"), v
    # the horizontal mass-weighted mean of the 2D field is the 1D field
    one = ds.isel(time=0)
    wgt = np.nan_to_num(one.nu2d.values)
    u1 = np.nansum(np.nan_to_num(one.u2d.values) * wgt, axis=1) / np.where(wgt.sum(1) > 0, wgt.sum(1), np.nan)
    ok = np.isfinite(one.u.values) & (wgt.sum(1) > 1.0)
    assert np.allclose(u1[ok], one.u.values[ok], rtol=1e-4, atol=1e-3)
