"""The realizability bound of the viscous stress (``kernels.velocity_gradients``,
``STRESS_BOUND``, net ``stress_bound``): mu |S| <= p + p_jam at every cell, with
|S|^2 = (du/dx - dw/dz)^2 + the mean of (du/dz + dw/dx)^2 over the cell's four corners.
A cell within the bound keeps its mu; the corner viscosities are the harmonic means of the
bounded cells. Reference numbers by hand (worked out in each test's comment).
"""
import math

import numpy as np
import pytest

from granflow.continuum import kernels as K
from granflow.continuum.grid import State

from .conftest import make_solver


def _par(nx, nz, dx=1.0, dz=1.0):
    s = make_solver(nx=nx, nz=nz, height=float(nz))
    par = s.par.copy()
    par[K.P_DX] = dx
    par[K.P_DZ] = dz
    par[K.P_XWALL] = -1.0  # periodic x
    par[K.P_SBOUND] = 1.0  # material.stress_bound = true (off by default)
    return par


def _grad(u, w, mu, p, pj, par):
    nx, nz = mu.shape
    dudx, dwdz = np.zeros((nx, nz)), np.zeros((nx, nz))
    mu_c, dudz_c, dwdx_c = (np.zeros((nx, nz + 1)) for _ in range(3))
    info = np.zeros(K.INFO_SIZE)
    K.velocity_gradients(u, w, mu, p, pj, par, dudx, dwdz, mu_c, dudz_c, dwdx_c, info)
    return mu_c, info


def test_shear_column_hand_values():
    """One column of 3 cells (dz = 1), u = 0, 1, 3: du/dz = 1 at corner 1, 2 at corner 2
    (0 at the floor and lid). |S|^2 = mean of the four corner values (two per level with
    nx = 1): cell 0: (0 + 0 + 1 + 1)/4 = 0.5; cell 1: (1 + 1 + 4 + 4)/4 = 2.5; cell 2:
    (4 + 4 + 0 + 0)/4 = 2. mu = 1, p = 10, 1, 10: only cell 1 passes (1 x 1.58114 > 1):
    mu_1 = 1 / sqrt(2.5) = 0.632456. Corners: harmonic mean 2 x 1 x 0.632456 / 1.632456 =
    0.774852."""
    par = _par(1, 3)
    mu = np.ones((1, 3))
    p = np.array([[10.0, 1.0, 10.0]])
    u = np.array([[0.0, 1.0, 3.0]])
    mu_c, info = _grad(u, np.zeros((1, 4)), mu, p, np.zeros((1, 3)), par)
    assert mu[0] == pytest.approx([1.0, 0.632456, 1.0], rel=1e-6)
    assert mu_c[0, 1:3] == pytest.approx([0.774852, 0.774852], rel=1e-6)
    assert info[K.INFO_STRESS_BOUND] == 1


def test_normal_strain_and_jam_pressure_hand_values():
    """Two periodic columns of one cell (dx = 1), u = 0 (face 0), 2 (face 1), w = 0:
    du/dx = +2 in cell 0, -2 in cell 1, |S| = 2. mu = 1; cell 0 has p = 3 (within: kept),
    cell 1 has p = 0.5 and p_jam = 0.5 (P = 1 < 2: mu = 1/2); with p_jam = 1.5 it is within
    (P = 2, not above)."""
    par = _par(2, 1)
    u = np.array([[0.0], [2.0]])
    mu = np.ones((2, 1))
    _, info = _grad(u, np.zeros((2, 2)), mu, np.array([[3.0], [0.5]]), np.array([[0.0], [0.5]]), par)
    assert mu[:, 0] == pytest.approx([1.0, 0.5], rel=1e-12)
    assert info[K.INFO_STRESS_BOUND] == 1
    mu = np.ones((2, 1))
    _, info = _grad(u, np.zeros((2, 2)), mu, np.array([[3.0], [0.5]]), np.array([[0.0], [1.5]]), par)
    assert mu[:, 0] == pytest.approx([1.0, 1.0], rel=1e-12)
    assert info[K.INFO_STRESS_BOUND] == 0


def test_bound_holds_on_random_fields():
    """On random fields (4 x 5 periodic): every cell ends with mu |S| <= P (1e-12), the
    cells within the bound keep their mu, and the count is the number of changed cells."""
    rng = np.random.default_rng(7)
    par = _par(4, 5, dx=0.5, dz=0.7)
    u = rng.normal(size=(4, 5))
    w = rng.normal(size=(4, 6))
    mu0 = rng.uniform(0.1, 2.0, size=(4, 5))
    p = rng.uniform(0.05, 1.0, size=(4, 5))
    mu = mu0.copy()
    _, info = _grad(u, w, mu, p, np.zeros((4, 5)), par)
    # |S| by hand, with numpy (periodic in x, zero shear at the floor and lid)
    dudx = (np.roll(u, -1, 0) - u) / 0.5
    dwdz = (w[:, 1:] - w[:, :-1]) / 0.7
    g = np.zeros((4, 6))
    g[:, 1:5] = (u[:, 1:] - u[:, :-1]) / 0.7 + (w[:, 1:5] - np.roll(w, 1, 0)[:, 1:5]) / 0.5
    g2 = g * g
    s2 = (dudx - dwdz) ** 2 + 0.25 * (g2[:, :-1] + g2[:, 1:] + np.roll(g2, -1, 0)[:, :-1]
                                      + np.roll(g2, -1, 0)[:, 1:])
    S = np.sqrt(s2)
    assert np.all(mu * S <= p * (1 + 1e-12))
    within = mu0 * S <= p
    assert np.array_equal(mu[within], mu0[within])
    assert np.allclose(mu[~within] * S[~within], p[~within], rtol=1e-12)
    assert info[K.INFO_STRESS_BOUND] == np.count_nonzero(~within) > 0


def test_sheared_rarefied_gas_heats_at_the_bound():
    """A uniform gas at nu = 2e-3, T = 1, in simple shear u = gamma (z - 10), gamma = 1, in
    two equal periodic columns (nx = 1 has no x-motion), no gravity, one step dt = 1e-3. Its mu (~0.037 m/t0 with the nu0 = 5.89e-3 cutoff) is ~18x
    p / |S| (p ~ 2.0e-3: rho T (1 + (1 + e) nu g) nu^2 / (nu_v^2 + nu^2), the vacuum cutoff
    0.8 at nu_v = 1e-3), so the bound acts in every cell. The heating per unit mass in the
    interior is then p |S| / rho = T x 0.8 x (1 + (1 + e) nu g) ~ 0.8027 (e in 0.7..1,
    g ~ 1.005): dT = 0.8027e-3 (+-0.3 %, collisional cooling ~2e-6 aside). Without the
    bound (the default, material.stress_bound = false) it is mu gamma^2 / rho: mu =
    sqrt(pi)/8 sqrt(T) (4/(pi g) + 2 rho + (1 + 8/pi) rho nu g) chi = 0.2215567 x 1.274411 x
    0.103380 = 0.029190 (g = (1 - 7 nu/16)/(1 - nu)^2 = 1.003134, chi = nu^2/(nu0^2 + nu^2)),
    over rho = 2.54648e-3: 11.463 per t0, dT = 1.1463e-2 (+-0.5 %), nothing counted."""
    nz = 40
    s = make_solver(nx=2, nz=nz, height=20.0, stress_bound=True)
    nu = 2e-3
    rho = np.full((2, nz), nu * 4 / math.pi)
    z = (np.arange(nz) + 0.5) * 0.5
    st = State(rho=rho, u=np.tile(z - 10.0, (2, 1)), w=np.zeros((2, nz + 1)),
               T=np.ones((2, nz)), t=0.0)
    assert s.try_step(st, 1e-3, 0.0, 0.0) == K.OK
    dT = s._buf.T[:, 5:35] - 1.0
    assert dT == pytest.approx(np.full((2, 30), 0.8027e-3), rel=3e-3)
    assert s._info[K.INFO_STRESS_BOUND] >= 60
    # the bounded stress p (uniform) has no divergence: the linear profile stays
    assert s._buf.u[:, 5:35] == pytest.approx(np.tile(z[5:35] - 10.0, (2, 1)), abs=1e-9)
    off = make_solver(nx=2, nz=nz, height=20.0)
    assert off.try_step(st, 1e-3, 0.0, 0.0) == K.OK
    assert off._buf.T[:, 5:35] - 1.0 == pytest.approx(np.full((2, 30), 1.1463e-2), rel=5e-3)
    assert off._info[K.INFO_STRESS_BOUND] == 0
