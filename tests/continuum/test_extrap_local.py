"""extrap2's local fallback (``kernels._extrap_combine``): the Richardson-extrapolated state
is kept cell by cell, the first-order (two half-step) result only where the extrapolation
is not valid.

The combination is called directly on hand-made sub-step results, with the expected values
worked out by hand below (dz = 1, so a face correction D [m/sigma] moves D of density):

- density: rho = rho_fine - div(alpha D) with Zalesak's FCT factors for 0 <= rho <= rho_max
  (rho_max = 0.8195 * 4 / pi = 1.0434, the default nu_max): a cell with no mass cannot give,
  a cell at rho_max cannot receive more than its room; mass is exact;
- T: 2 T_fine - T_coarse unless that is below T_floor, or the cell's density correction was
  limited, or the cell is empty; u, w: extrapolated except at the faces of such cells;
- a column whose floor contact switched between the sub-steps keeps all of its first-order
  values (and its x faces get no correction).
Then a step through the solver between side walls with vacuum above the layer: mass exact
to 1e-12, no negative density, and only a few cells fall back.
"""
import numpy as np
import pytest

from granflow.continuum import kernels as K
from granflow.continuum.grid import StaggeredGrid, State
from granflow.continuum.solver import ContinuumSolver, Model, Numerics, pack_params
from granflow.continuum.walls import JenkinsWall, normal_condition

RHO_MAX = 0.8195 * 4.0 / np.pi  # 1.0434198...


def _combine(rho_f, T_f, T_c, w_f, w_c, Dz, Dx=None, cb_c=None, cb_h=None, con_bot=None,
             u_f=None, u_c=None):
    """Call ``_extrap_combine`` on a periodic nx x nz grid of dz = dx = 1; returns the
    combined (rho, T, w, u) and info."""
    nx, nz = rho_f.shape
    grid = StaggeredGrid(nx, nz, float(nx), float(nz))
    par = pack_params(grid, Model(), Numerics())
    ones = np.ones(nx)
    cb_c = ones.copy() if cb_c is None else cb_c
    cb_h = ones.copy() if cb_h is None else cb_h
    con_bot = ones.copy() if con_bot is None else con_bot
    Dx = np.zeros((nx, nz)) if Dx is None else Dx
    u_f = np.zeros((nx, nz)) if u_f is None else u_f
    u_c = np.zeros((nx, nz)) if u_c is None else u_c
    rho, T, w, u = rho_f.copy(), T_f.copy(), w_f.copy(), u_f.copy()
    side = np.zeros((4, nz))
    info = np.zeros(K.INFO_SIZE)
    S_bot, S_top = np.full(nx, 2.0), np.zeros(nx)
    K._extrap_combine(u_c, w_c, T_c, np.full(nx, 1.0), np.zeros(nx), cb_c, ones.copy(),
                      np.zeros(K.INFO_SIZE), side.copy(), np.full(nx, 4.0), np.zeros(nx),
                      cb_h, ones.copy(), np.zeros(K.INFO_SIZE), side.copy(), Dz.copy(), Dx.copy(),
                      par, rho, u, w, T, S_bot, S_top, con_bot, ones.copy(), info, side)
    return rho, T, w, u, info, S_bot


def test_density_correction_is_limited_to_the_models_states_and_exact_in_mass():
    rho_f = np.array([[1.0, 0.5, 0.01, 0.0]])
    # corrections: face 1 0.1 up (cell 0 -> 1), face 2 0.2 up, face 3 0.05 down (cell 3 -> 2)
    Dz = np.array([[0.0, 0.1, 0.2, -0.05, 0.0]])
    T_f = np.ones((1, 4))
    T_c = np.array([[0.5, 0.5, 3.0, 0.5]])   # cell 2: 2 - 3 = -1 < T_floor
    w_f = np.array([[0.0, 0.1, 0.2, 0.1, 0.0]])
    w_c = np.array([[0.0, 0.05, 0.1, 0.1, 0.0]])
    rho, T, w, _, info, S_bot = _combine(rho_f, T_f, T_c, w_f, w_c, Dz)
    # unlimited, cell 3 would be 0 - 0.05 < 0: it has nothing to give, face 3 gets alpha 0
    # (cell 2 then only receives 0.2 from below: 0.01 + 0.2)
    np.testing.assert_allclose(rho[0], [0.9, 0.4, 0.21, 0.0], rtol=0, atol=1e-15)
    assert abs(rho.sum() - 1.51) < 1e-15
    # T: cell 3 (nothing to give: density factor 0) and cell 2 (below T_floor) keep T_fine
    np.testing.assert_allclose(T[0], [1.5, 1.5, 1.0, 1.0], rtol=0, atol=1e-15)
    # w: face 3 borders cell 3 (factor 0): w_fine 0.1 (its extrapolation is 0.1 as well)
    np.testing.assert_allclose(w[0], [0.0, 0.15, 0.3, 0.1, 0.0], rtol=0, atol=1e-15)
    assert info[K.INFO_ORDER_FALLBACK] == 2.0  # cell 3 (mass) and cell 2 (T)
    assert S_bot[0] == 2.0 + 4.0 - 1.0  # the wall force extrapolated: S_h1 + S_h2 - S_c


def test_density_correction_cannot_fill_a_cell_past_nu_max():
    rho_f = np.array([[0.2, 1.0, 0.3]])
    Dz = np.array([[0.0, 0.1, 0.0, 0.0]])  # 0.1 from cell 0 into cell 1 (room 0.0434)
    rho, T, _, _, info, _ = _combine(rho_f, np.ones((1, 3)), np.full((1, 3), 0.5),
                                     np.zeros((1, 4)), np.zeros((1, 4)), Dz)
    room = RHO_MAX - 1.0
    # T: 2 * 1 - 0.5 except in the limited receiver, which keeps T_fine
    np.testing.assert_allclose(T[0], [1.5, 1.0, 1.5], rtol=0, atol=1e-15)
    assert rho[0, 1] <= RHO_MAX and abs(rho[0, 1] - RHO_MAX) < 1e-12
    assert abs(rho[0, 0] - (0.2 - room)) < 1e-12
    assert rho[0, 2] == 0.3
    assert abs(rho.sum() - 1.5) < 1e-15
    assert info[K.INFO_ORDER_FALLBACK] == 1.0  # only the receiver was limited


def test_a_cell_at_denormal_density_gives_no_correction():
    # cell 0 at 1e-310 (denormal; the 1e-12 margin is below its precision) would give 1e-310
    # to cell 1; below RHO_FCT_TINY = 1e-200 it gives nothing, and it is a fallback cell
    rho_f = np.array([[1e-310, 0.5]])
    Dz = np.array([[0.0, 1e-310, 0.0]])
    rho, _, _, _, info, _ = _combine(rho_f, np.ones((1, 2)), np.ones((1, 2)),
                                     np.zeros((1, 3)), np.zeros((1, 3)), Dz)
    assert rho[0, 0] == 1e-310 and rho[0, 1] == 0.5
    assert info[K.INFO_ORDER_FALLBACK] == 1.0
    assert info[K.INFO_NEG_DENSITY] == 0.0


def test_a_contact_switch_freezes_its_column_only():
    # two periodic columns; the floor contact of column 1 differs between the sub-steps
    rho_f = np.array([[0.6, 0.3], [0.6, 0.3]])
    Dz = np.array([[0.0, 0.05, 0.0], [0.0, 0.05, 0.0]])
    Dx = np.full((2, 2), 0.01)  # x corrections through both faces (each touches column 1)
    T_f = np.ones((2, 2))
    T_c = np.full((2, 2), 0.8)
    w_f = np.full((2, 3), 0.2)
    w_c = np.full((2, 3), 0.1)
    u_f = np.full((2, 2), 0.3)
    u_c = np.full((2, 2), 0.1)
    rho, T, w, u, info, S_bot = _combine(rho_f, T_f, T_c, w_f, w_c, Dz, Dx,
                                         cb_c=np.array([1.0, 0.0]), u_f=u_f, u_c=u_c)
    np.testing.assert_allclose(rho[0], [0.55, 0.35], rtol=0, atol=1e-15)  # column 0: z only
    np.testing.assert_array_equal(rho[1], rho_f[1])  # column 1: the first-order result
    np.testing.assert_allclose(T[0], [1.2, 1.2], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(T[1], T_f[1])
    np.testing.assert_allclose(w[0], [0.3, 0.3, 0.3], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(w[1], w_f[1])
    np.testing.assert_array_equal(u, u_f)  # both x faces border column 1
    assert S_bot[0] == 5.0 and S_bot[1] == 3.0  # extrapolated / mean of the half steps
    assert info[K.INFO_ORDER_FALLBACK] == 2.0  # the two cells of column 1


def test_wide_step_with_vacuum_keeps_mass_and_falls_back_locally():
    nx, nz = 24, 40
    g = StaggeredGrid(nx, nz, 24.0, 40.0, x_walls=True)
    rng = np.random.default_rng(3)
    st = State.uniform_layer(g, 6.0, nu_layer=0.5, T=0.8)  # layer of 12 D, vacuum above
    st.rho *= 1 + 0.3 * rng.uniform(size=st.rho.shape)
    # velocity noise of 1 sqrt(g sigma): with 0.3 (before the stress bound of 2026-12-25 it
    # triggered the fallback) no cell falls back in 150 steps any more (measured: 0); with
    # 1.0 the layer's edge does in 8 steps, at most 40 cells
    st.u[1:-1] = rng.normal(0, 1.0, (nx - 1, nz))
    st.w[:, 1:-1] = rng.normal(0, 1.0, (nx, nz - 1))
    cond = normal_condition("new")
    s = ContinuumSolver(g, Model(wall=JenkinsWall(e_w=0.5)),
                        Numerics(time_scheme="extrap2"), cond, cond, side=cond)
    m0 = s.mass(st)
    fb = []
    for _ in range(150):
        s.step(st, lambda t: (0.0, -1.0))
        fb.append(s._info[K.INFO_ORDER_FALLBACK])
    assert abs(s.mass(st) / m0 - 1.0) <= 1e-12
    assert st.rho.min() >= 0.0 and st.T.min() > 0.0
    assert st.rho.max() * np.pi / 4 <= 0.8195
    fb = np.array(fb)
    assert fb.max() > 0  # the layer's edge does trigger it ...
    assert fb.mean() < 0.1 * nx * nz  # ... but in a few cells, not the whole grid
