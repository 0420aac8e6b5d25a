"""Jenkins wall friction mu_w p_w acts only while the wall is in contact, with p_w the wall
cell's normal stress p + p_jam. Reference values worked out by hand from SPEC §3:

nu = 0.5, T = 1 (e = e0 = 0.7): g = (1 - 7/32) / 0.5^2 = 3.125, G = nu g = 1.5625,
  p = rho T (1 + 1.7 G) chi_v = (2/pi) 3.65625 * 0.25/(0.25 + 1e-6),  p_jam = 0.
nu = 0.8, T = 1e-3: e = 1 - 0.3 (1e-3)^0.1, g_f = (1 - 7 0.69/16)/0.31^2, g = g_f 0.13/0.02,
  p = rho T (1 + (1+e) 0.8 g) chi_v,  p_jam = 100 (0.02)^2 / 0.02 = 2.

In one step with w = 0 and u uniform, the x-stresses and advection vanish and the implicit
viscous fluxes telescope, so the column's x-momentum loses exactly mu_w p_w dt per wall in
contact: sum_k rho (u - u'_k) dz = mu_w p_w dt.
"""
import math

import numpy as np
import pytest

from granflow.continuum.grid import StaggeredGrid, State
from granflow.continuum.kernels import OK
from granflow.continuum.solver import ContinuumSolver, Model, Numerics
from granflow.continuum.walls import CavitationWall, JenkinsWall

MU_W, DT, U0 = 0.5, 0.01, 0.4
NZ, H = 20, 20.0  # dz = 1


def _p_w(nu, T):
    rho = 4 * nu / math.pi
    chi_v = nu * nu / (nu * nu + 1e-6)
    if nu == 0.5:
        return rho * 1.0 * (1 + 1.7 * 1.5625) * chi_v
    e = 1 - 0.3 * (1e-3) ** 0.1
    g_f = (1 - 7 * 0.69 / 16) / 0.31 ** 2
    G = 0.8 * g_f * 0.13 / 0.02
    return rho * T * (1 + (1 + e) * G) * chi_v + 2.0


def _step(nu, T, gz, w_wall_bot=0.0, w_in=0.0, mu_w=MU_W, layer=NZ):
    grid = StaggeredGrid(2, NZ, 17.5, H)
    s = ContinuumSolver(grid, Model(wall=JenkinsWall(mu_w=mu_w)), Numerics(), CavitationWall(),
                        CavitationWall())
    rho = np.zeros((2, NZ))
    rho[:, :layer] = 4 * nu / math.pi  # the cells above the layer are vacuum
    w = np.zeros((2, NZ + 1))
    w[:, 1:NZ] = w_in
    w[:, 0] = w_wall_bot
    st = State(rho, np.full((2, NZ), U0), w, np.full((2, NZ), T))
    assert s.try_step(st, DT, 0.0, gz) == OK
    return s, s._buf.u.copy(), rho[0]


def _column_loss(u_n, rho):
    """x-momentum lost by the u-faces of column 0 (face density = the cells' mean)."""
    return (rho * (U0 - u_n[0]) * (H / NZ)).sum()


@pytest.mark.parametrize("nu, T", [(0.5, 1.0), (0.8, 1e-3)])
def test_friction_in_contact_removes_mu_w_p_w_dt(nu, T):
    """A layer at rest on the plate, vacuum above: bottom in contact, top released."""
    s, u_n, rho = _step(nu, T, gz=-1.0, layer=10)
    assert s.report.contact_bot.min() == 1.0 and s.report.contact_top.max() == 0.0
    assert _column_loss(u_n, rho) == pytest.approx(MU_W * _p_w(nu, T) * DT, rel=1e-9)
    assert s._info[18] == 0  # INFO_FRICTION_CAP: the traction did not have to be capped


def test_friction_both_walls_in_contact():
    """At rest the pressure presses on both walls: both in contact, twice the loss."""
    s, u_n, rho = _step(0.5, 1.0, gz=0.0)
    assert s.report.contact_bot.min() == 1.0 and s.report.contact_top.min() == 1.0
    assert _column_loss(u_n, rho) == pytest.approx(2 * MU_W * _p_w(0.5, 1.0) * DT, rel=1e-9)


def test_no_friction_at_a_released_wall():
    """Gravity up and the fluid moving off the plate: bottom released, top in contact. The
    bottom row is exactly as without friction; only the top wall takes momentum."""
    s, u_n, rho = _step(0.5, 1.0, gz=+1.0, w_wall_bot=0.5, w_in=0.5)
    assert s.report.contact_bot.max() == 0.0 and s.report.contact_top.min() == 1.0
    _, u_free, _ = _step(0.5, 1.0, gz=+1.0, w_wall_bot=0.5, w_in=0.5, mu_w=0.0)
    assert u_free[:, 0] == pytest.approx(U0, abs=1e-14)  # nothing else moves u here
    np.testing.assert_allclose(u_n[:, 0], u_free[:, 0], rtol=0, atol=1e-14)
    # one wall's worth, not two (the upwind advection, w = 0.5, of un-braked u into the top
    # row returns ~0.5 % of it in this step: the non-conservative advection form)
    assert _column_loss(u_n, rho) == pytest.approx(MU_W * _p_w(0.5, 1.0) * DT, rel=1e-2)


def test_friction_capped_where_it_would_reverse_the_slip():
    """A tiny slip: the traction stops it (u' = 0 at the wall face) and the cap is counted."""
    grid = StaggeredGrid(2, NZ, 17.5, H)
    s = ContinuumSolver(grid, Model(wall=JenkinsWall(mu_w=MU_W)), Numerics(), CavitationWall(),
                        CavitationWall())
    rho = np.full((2, NZ), 2 / math.pi)
    st = State(rho, np.full((2, NZ), 1e-4), np.zeros((2, NZ + 1)), np.full((2, NZ), 1.0))
    assert s.try_step(st, DT, 0.0, -1.0) == OK
    assert s.report.contact_bot.min() == 1.0 and s.report.contact_top.min() == 1.0
    assert s._info[18] == 4  # INFO_FRICTION_CAP: two u-faces at each wall
    u = s._buf.u
    assert (u[:, [0, -1]] >= 0).all() and (u[:, [0, -1]] < 1e-4).all()
