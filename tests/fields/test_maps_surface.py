"""nu(x, z), T(x, z) maps of wide cells and the surface / pattern measures, on inputs of
known answer."""

import math

import numpy as np
import pandas as pd
import pytest

from granflow.fields.maps import MapGrid, fold, frame_map, nu_T_maps, track_maps
from granflow.fields.surface import (density_inversion, dominant_wavelength, height_spectrum,
                                     period_doubling, roll_count, subharmonic_amplitude,
                                     subharmonic_pattern, surface_height)

D = 1.0


def test_surface_height_of_a_smooth_sinusoidal_surface_and_its_spectrum_peak():
    L, lam, nx, nz = 96.0, 24.0, 96, 40
    x = (np.arange(nx) + 0.5) * L / nx
    z = (np.arange(nz) + 0.5) * 0.5  # bins of 0.5
    h0 = 8.0 + 1.5 * np.sin(2 * np.pi * x / lam)
    nu = 0.8 / (1.0 + np.exp((z[:, None] - h0[None, :]) / 0.3))  # half of bulk exactly at h0
    h = surface_height(nu, z)
    np.testing.assert_allclose(h, h0, atol=0.05)
    k, p = height_spectrum(h, L / nx)
    assert k[int(np.argmax(p))] == pytest.approx(2 * np.pi / lam, rel=1e-9)
    assert dominant_wavelength(h, L / nx) == pytest.approx(lam, rel=1e-9)
    # the spectrum's peak power is (amplitude / 2)^2 for a pure sine on whole periods
    assert p.max() == pytest.approx((1.5 / 2) ** 2, rel=0.02)


def test_empty_columns_have_zero_height():
    nu = np.zeros((10, 4))
    nu[:3, 1] = 0.7
    h = surface_height(nu, np.arange(10) + 0.5)
    assert h[0] == 0.0 and h[2] == 0.0 and 2.5 <= h[1] <= 3.5


def _wavy_packing(width, lam, h_mean, amp):
    rows = []
    dz = math.sqrt(3) / 2
    for r in range(int((h_mean + amp + 2) / dz)):
        off = 0.5 * (r % 2)
        zc = 0.5 + r * dz
        for i in range(int(width - off)):
            xc = 0.5 + off + i
            if xc <= width - 0.5 and zc < h_mean + amp * np.cos(2 * np.pi * xc / lam):
                rows.append((xc, zc))
    return np.asarray(rows)


def test_frame_map_of_a_wavy_packing_gives_its_wavelength_and_its_mass():
    width, lam = 96.0, 24.0
    pts = _wavy_packing(width, lam, 6.0, 2.0)
    mg = MapGrid.of(width, 14.0, D, 1.0)
    ch = frame_map(pts, D, mg, pixels_per_diameter=6, average_diameters=1.0)
    nu = ch[0]
    # the raster integrates to N balls; the mask-preserving average keeps it to a few %
    n_balls = nu.sum() * mg.bin**2 / (np.pi / 4)
    assert n_balls == pytest.approx(len(pts), rel=0.03)
    # packed bulk: a triangular packing has nu = pi / (2 sqrt 3) = 0.9069 inside the footprint
    assert np.nanmax(nu) == pytest.approx(0.9069, abs=0.06)
    h = surface_height(nu, mg.z)
    assert dominant_wavelength(h, mg.bin) == pytest.approx(lam, rel=0.01)
    # crest near 6 + 2 at x = 0, trough near 6 - 2 at x = lam/2 (within about a ball)
    assert h[:2].mean() == pytest.approx(8.0, abs=1.0)
    assert h[10:14].mean() == pytest.approx(4.0, abs=1.0)


def test_folded_temperature_of_alternating_velocities():
    # every ball moves at +s in even frames and -s in odd ones: u = 0, T_x = s^2, T_z = 0
    s, g_D = 30.0, 9810.0 * 1.0
    pts = _wavy_packing(20.0, 1e9, 4.0, 0.0)
    frames = pd.DataFrame({"time": np.arange(8) * 0.01, "z_plate": np.zeros(8)},
                          index=pd.Index(np.arange(8), name="frame"))
    rows = [pd.DataFrame({"frame": f, "particle": np.arange(len(pts)), "x": pts[:, 0], "z": pts[:, 1],
                          "vx": s * (1 if f % 2 == 0 else -1), "vz": 0.0}) for f in range(8)]
    tracks = pd.concat(rows, ignore_index=True)
    mg = MapGrid.of(20.0, 8.0, D, 2.0)
    t, maps = track_maps(tracks, frames, D, mg)
    sums, counts = fold(t, maps, period=0.08, nbins=1)
    out = nu_T_maps(sums, counts, g_D)
    dense = out["nu"][0] > 0.3
    assert dense.sum() > 10
    np.testing.assert_allclose(out["u"][0][dense], 0.0, atol=1e-9)
    np.testing.assert_allclose(out["T"][0][dense], 0.5 * s * s / g_D, rtol=1e-9)
    # folded over two frames' period in 2 bins: each bin sees one sign, no variance
    sums2, counts2 = fold(t, maps, period=0.02, nbins=2)
    out2 = nu_T_maps(sums2, counts2, g_D)
    np.testing.assert_allclose(out2["u"][0][dense], s, rtol=1e-9)
    np.testing.assert_allclose(out2["T"][:, dense], 0.0, atol=1e-9)


def test_subharmonic_part_keeps_the_alternating_pattern_and_drops_the_steady_one():
    nx, L, lam = 64, 64.0, 16.0
    x = (np.arange(nx) + 0.5)
    n = np.arange(10)[:, None]
    a0, b0 = 1.2, 0.7
    h = 5.0 + a0 * (-1.0) ** n * np.cos(2 * np.pi * x / lam) + b0 * np.cos(2 * np.pi * x / 32.0)
    a, steady = subharmonic_pattern(h)
    np.testing.assert_allclose(a, a0 * np.cos(2 * np.pi * x / lam), atol=1e-12)
    np.testing.assert_allclose(steady, b0 * np.cos(2 * np.pi * x / 32.0), atol=1e-12)
    assert subharmonic_amplitude(h) == pytest.approx(a0 / math.sqrt(2), rel=1e-12)
    assert dominant_wavelength(a, L / nx) == pytest.approx(lam)
    # no alternation: amplitude 0
    assert subharmonic_amplitude(np.repeat(h[:1], 10, axis=0)) == pytest.approx(0.0, abs=1e-12)


def test_period_doubling_of_known_signals():
    t = np.arange(0, 8, 1 / 50)
    assert period_doubling(np.sin(2 * np.pi * t), 50) == pytest.approx(0.0, abs=1e-9)
    # F = sin 2 pi t + 0.5 sin pi t: F(t+1) - F(t) = -sin pi t, rms 1/sqrt 2; rms F = sqrt(0.625)
    f = np.sin(2 * np.pi * t) + 0.5 * np.sin(np.pi * t)
    assert period_doubling(f, 50) == pytest.approx(math.sqrt(0.5 / 0.625), rel=1e-3)


def test_density_inversion_and_rolls():
    z = np.arange(30.0)  # the peak at z = 12 and the least dense bin z = 0 on the grid
    floating = 0.05 + 0.6 * np.exp(-((z - 12) / 3) ** 2)
    assert density_inversion(floating) == pytest.approx(0.65 / (0.05 + 0.6 * math.exp(-16)), rel=1e-3)
    resting = 0.8 / (1 + np.exp(z - 8))
    assert density_inversion(resting) == 1.0
    x = (np.arange(120) + 0.5) / 120
    assert roll_count(np.sin(2 * np.pi * 2 * x), periodic=True) == 4
    assert roll_count(np.cos(np.pi * 3 * x), periodic=False) == 3
    assert roll_count(np.zeros(10), periodic=True) == 0
    # weak wiggles below the threshold do not count
    assert roll_count(np.cos(2 * np.pi * x) + 0.01 * np.sin(2 * np.pi * 40 * x), periodic=True) == 2
