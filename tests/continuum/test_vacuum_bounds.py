"""Near-vacuum faces (both cells below nu_vacuum = 1e-3) cannot run away: their speed is
bounded by 10 x max(the fastest face with mass, sqrt(2 g H)) and counted (vacuum_speed).
Faces with mass are never touched; T is bounded only in near-vacuum cells (VACUUM_BOUND^2).

Reference numbers by hand: the cell is H = 20 sigma tall (g = 1), so sqrt(2 g H) =
sqrt(40) = 6.32456 sqrt(g sigma) and the bound of a layer at rest is 63.2456.
"""
import math

import numpy as np
import pytest

from granflow.continuum import kernels as K
from granflow.continuum.grid import State

from .conftest import make_solver

NZ = 40  # dz = 0.5 sigma


def _gas_over_layer(s):
    """A packed layer (cells 0-7, nu = 0.6, T = 0.5) under a near-vacuum gas (nu = 1e-6,
    T = 1), all at rest."""
    rho = np.full((1, NZ), 1e-6 * 4 / math.pi)
    rho[0, :8] = 0.6 * 4 / math.pi
    T = np.ones((1, NZ))
    T[0, :8] = 0.5
    st = State(rho=rho, u=np.zeros((1, NZ)), w=np.zeros((1, NZ + 1)), T=T, t=0.0)
    return st


def _step(s, st, dt=1e-3):
    assert s.try_step(st, dt, 0.0, -1.0) == K.OK
    return s._buf, s._info


def test_runaway_vacuum_speed_is_bounded_and_counted():
    s = make_solver(nz=NZ, height=20.0)
    st = _gas_over_layer(s)
    st.w[0, 30] = 1e8  # the face between two near-vacuum cells
    b, info = _step(s, st)
    bound = 10.0 * math.sqrt(40.0)
    assert b.w[0, 30] == pytest.approx(bound, rel=1e-12)
    # the implicit z-coupling carries the kick to the next face too (measured: 6e1 there
    # before the bound): every near-vacuum face is within the bound, each bounded one counted
    gas = np.abs(b.w[0, 9:40])
    assert gas.max() <= bound * (1 + 1e-12)
    at_bound = int(np.sum(gas >= bound * (1 - 1e-12)))
    assert at_bound >= 1 and info[K.INFO_VACUUM_SPEED] == at_bound
    # a fast face with mass on one side (the layer's top, face 8) is not bounded, and it
    # raises the bound: face 30 comes out of the step at ~1e3 (measured; the implicit
    # z-advection spreads the kick), under 10 x |w_8| ~ 3.3e3, so it is left as it is
    st = _gas_over_layer(s)
    st.w[0, 8] = 1e3
    st.w[0, 30] = 1e8
    b, info = _step(s, st)
    assert abs(b.w[0, 8]) > bound  # 333: a face with mass is never bounded
    assert b.w[0, 30] > 5.0 * bound  # not bounded to the free-fall scale
    assert np.abs(b.w[0, 10:40]).max() <= 10.0 * abs(b.w[0, 8])
    assert info[K.INFO_VACUUM_SPEED] == 0


def test_no_speed_bound_acts_on_a_quiet_gas_and_a_runaway_T_is_bounded():
    """The speed bound is far from a gas that has not run away: nothing counted. A run-away
    temperature of a near-vacuum cell (1e12) is lowered to 100 x max(the layer's T = 0.5,
    2 g H = 40) = 4000 and counted (vacuum_T); the gas at T = 1 is not touched."""
    s = make_solver(nz=NZ, height=20.0)
    st = _gas_over_layer(s)
    st.T[0, 30] = 1e12
    b, info = _step(s, st)
    assert info[K.INFO_VACUUM_SPEED] == 0
    assert b.T[0, 30] == pytest.approx(4000.0, rel=1e-12)
    assert info[K.INFO_VACUUM_T] >= 1
    st = _gas_over_layer(s)
    b, info = _step(s, st)
    assert info[K.INFO_VACUUM_T] == 0 and b.T[0, 20] < 2.0


# --- the draining cell's T correction (energy_update) -------------------------------------
# One column of 4 cells, no closures (vacuum-like: p = lambda = mu = kappa = gamma = 0), at
# rest, T = 1, 2, 4, 4.5. Only face 2 (between cells 1 and 2) carries a mass flux, downward,
# -f: cell 2 drains into cell 1 and gets no inflow. Its deferred MUSCL correction (outflow
# face value T_2 - s_2 / 2, van Leer slope s_2 = 2 * 2 * 0.5 / 2.5 = 0.8) is a heating
# -corr = f s_2 / (2 dz) = 0.4 f / dz, and its row of the implicit system is decoupled
# (no conduction, no inflow), so by hand T_2' = T_2 + (-corr) dt / rn = 4 + 0.4 r with the
# drain ratio r = f dt / (dz rn). Cap: the rise to the neighbourhood's largest T (4.5),
# reached continuously: full heating for r <= 1, the cap alone for r >= 2, between them
# the cap plus (2 - r) of the heating.
_T4 = np.array([1.0, 2.0, 4.0, 4.5])


def _drain(r):
    s = make_solver(nz=4, height=4.0)  # dz = 1
    par = s.par
    rfl = par[K.P_RHOFLOOR]
    dt, dz = 0.01, 1.0
    rho_n = np.full((1, 4), 1e-3)
    rho_n[0, 2] = rfl  # the draining cell keeps the floor mass: rn = rho_floor
    f = r * dz * rfl / dt
    Fz = np.zeros((1, 5))
    Fz[0, 2] = -f
    z = np.zeros((1, 4))
    T = _T4[None, :].copy()
    T_n = np.empty((1, 4))
    info = np.zeros(K.INFO_SIZE)
    side = np.zeros((4, 4))
    status, _, _ = K.energy_update(rho_n, np.zeros((2, 4)), np.zeros((1, 5)), T, dt, par,
                                   z, z, z, z, z, Fz, z.copy(), np.zeros(1), np.zeros(1), T_n,
                                   info, side, rho_n)
    assert status == K.OK
    return T_n[0, 2], info[K.INFO_MUSCL_DROP]


@pytest.mark.parametrize("r, expected, capped", [
    (0.5, 4.2, False),    # keeps most of its mass: the full correction, 4 + 0.4 * 0.5
    (1.5, 4.6, False),    # cap 0.5 + 0.5 * 0.6 = 0.8 > heating 0.6: not reached
    (1.9, 4.5 + 0.1 * 0.76, True),  # cap 0.5 + 0.1 * 0.76 < heating 0.76
    (100.0, 4.5, True),   # heating 40 -> capped at the neighbourhood maximum 4.5
])
def test_draining_cell_correction_cannot_heat_past_the_neighbourhood_maximum(r, expected, capped):
    t2, drops = _drain(r)
    assert t2 == pytest.approx(expected, rel=1e-12)
    assert drops == (1.0 if capped else 0.0)


# --- the explicit heating of a cell that loses mass (energy_update) ------------------------
# One column of 4 cells (dz = 1), T = 1, no advection (Fz = 0), no conduction or cooling.
# Cell 2 has mu = 1 and p = 1 and is compressed: w = -1 at its top face, 0 elsewhere below,
# so dw/dz = div = -1: viscous heating mu (dw/dz)^2 = 1 plus compression heating
# -p div = 1 per unit area and time, 2 in all. Over dt = 0.01 the heating per unit mass is
# 0.02 / max(rho^n, rho^{n+1}) with rho^{n+1} = 1e-3: by hand T' = 1 + 0.02 / 1e-3 = 21 for a
# cell that keeps or gains mass (rho^n <= 1e-3), and 1 + 0.02 / 1e-2 = 3 for one that had
# rho^n = 1e-2 and keeps a tenth of it (the departed mass's share of the heating is not
# given to the mass that stays).
@pytest.mark.parametrize("rho_old, expected", [(1e-4, 21.0), (1e-3, 21.0), (1e-2, 3.0)])
def test_heating_of_a_draining_cell_is_per_unit_of_the_mass_that_had_it(rho_old, expected):
    s = make_solver(nz=4, height=4.0)  # dz = 1
    par = s.par
    dt = 0.01
    rho_n = np.full((1, 4), 1e-3)
    rho = rho_n.copy()
    rho[0, 2] = rho_old
    z = np.zeros((1, 4))
    mu = z.copy()
    mu[0, 2] = 1.0
    p = mu.copy()
    w_n = np.zeros((1, 5))
    w_n[0, 3:] = -1.0  # cell 2: dw/dz = -1; cell 3: 0
    T = np.ones((1, 4))
    T_n = np.empty((1, 4))
    info = np.zeros(K.INFO_SIZE)
    status, _, _ = K.energy_update(rho_n, np.zeros((2, 4)), w_n, T, dt, par, p, z, mu, z, z,
                                   np.zeros((1, 5)), z.copy(), np.zeros(1), np.zeros(1), T_n,
                                   info, np.zeros((4, 4)), rho)
    assert status == K.OK
    assert T_n[0, 2] == pytest.approx(expected, rel=1e-12)


# --- the bound of T in near-vacuum cells (energy_update, VACUUM_BOUND^2) -------------------
# One column of 4 cells (dz = 1, H = 4: 2 g H = 8), no closures, no fluxes (T' = T but for
# the bound). Cells 0 and 1 have mass (nu ~ 0.008 > nu_vacuum = 1e-3), cells 2 and 3 are
# near vacuum (nu ~ 8e-7). By hand: the bound is 100 x max(hottest cell with mass, 8).
@pytest.mark.parametrize("T_mass, T_gas, expected, count", [
    ((0.5, 0.5), (1e6, 100.0), (800.0, 100.0), 1),     # 100 x 8: the free-fall scale
    ((20.0, 0.5), (1e6, 100.0), (2000.0, 100.0), 1),   # 100 x 20: the hottest cell with mass
    ((0.5, 1e6), (1e6, 3e7), (1e6, 3e7), 0),           # bound 1e8: nothing lowered
])
def test_near_vacuum_temperature_is_bounded_and_counted(T_mass, T_gas, expected, count):
    s = make_solver(nz=4, height=4.0)  # dz = 1
    rho_n = np.array([[0.01, 0.01, 1e-6, 1e-6]])
    z = np.zeros((1, 4))
    T = np.array([[*T_mass, *T_gas]])
    T_n = np.empty((1, 4))
    info = np.zeros(K.INFO_SIZE)
    status, _, _ = K.energy_update(rho_n, np.zeros((2, 4)), np.zeros((1, 5)), T, 0.01, s.par,
                                   z, z, z, z, z, np.zeros((1, 5)), z.copy(), np.zeros(1),
                                   np.zeros(1), T_n, info, np.zeros((4, 4)), rho_n.copy())
    assert status == K.OK
    assert T_n[0, :2] == pytest.approx(T_mass, rel=1e-12)  # cells with mass: never lowered
    assert T_n[0, 2:] == pytest.approx(expected, rel=1e-12)
    assert info[K.INFO_VACUUM_T] == count
