"""x is periodic and an x-uniform state stays x-uniform."""
import numpy as np

from granflow.continuum.grid import State

from .conftest import layer, make_solver


def test_x_uniform_state_stays_uniform():
    s = make_solver(nx=5, nz=61, bc="new")
    st = layer(s)
    s.advance(st, 5.0, lambda t: (0.0, -1.0 - 2.0 * np.sin(t)))
    for a in (st.rho, st.T, st.w):
        assert np.abs(a - a[:1]).max() <= 1e-12 * max(np.abs(a).max(), 1e-300)
    assert np.abs(st.u).max() <= 1e-12


def test_x_is_periodic_shift_equivariance():
    """A column-shifted state evolves into the column-shifted result (no x boundary)."""
    rng = np.random.default_rng(3)
    s = make_solver(nx=5, nz=41, bc="new")
    base = layer(s, nu=0.5, T=0.8)
    base.rho *= 1 + 0.2 * rng.uniform(size=base.rho.shape)
    base.u[:] = rng.normal(0, 0.3, base.u.shape)
    a, b = base.copy(), base.copy()
    for arr in ("rho", "u", "w", "T"):
        setattr(b, arr, np.roll(getattr(b, arr), 2, axis=0).copy())
    s.advance(a, 2.0, lambda t: (0.3, -1.0))
    s2 = make_solver(nx=5, nz=41, bc="new")
    s2.advance(b, 2.0, lambda t: (0.3, -1.0))
    for arr in ("rho", "u", "w", "T"):
        x, y = np.roll(getattr(a, arr), 2, axis=0), getattr(b, arr)
        assert np.abs(x - y).max() <= 1e-9 * max(np.abs(x).max(), 1.0)
    # and the x-dynamics is really active (not a trivially uniform state)
    assert np.abs(a.rho - a.rho.mean(axis=0)).max() > 1e-3


def test_x_momentum_is_advected_around_the_period():
    """A horizontal drift with gx = 0 is conserved by the periodic domain (free-slip walls)."""
    s = make_solver(nx=5, nz=41, bc="old")
    st = layer(s, nu=0.5, T=0.5)
    st.u[:] = 0.4
    px0 = (0.5 * (st.rho + np.roll(st.rho, 1, axis=0)) * st.u).sum()
    s.advance(st, 3.0, lambda t: (0.0, -1.0))
    px = (0.5 * (st.rho + np.roll(st.rho, 1, axis=0)) * st.u).sum()
    assert abs(px / px0 - 1) < 1e-2


# ------------------------------------------------------------------ gravity along x
# A gas blob (nu = 0.05 + 0.25 exp(-((s - 6)/2)^2), T = 1, falling at -0.3 sin(pi s/L))
# between two walls L = 10 sigma apart, 40 cells: once as the z column (nx = 1, floor and
# lid), once along x between side walls (nz = 2 identical rows, gravity -x, floor and lid
# "old", so w = 0). The x run is the z column transposed, but the x-direction is split
# from z (its pressure increment, viscous stress and conduction implicit in a solve per
# row after the column solves, solver.x_implicit; its advection explicit) where z has all
# of them in one implicit solve: the two differ by the time discretisation only, so at a
# fixed step the difference is O(dt). Measured 2026-12-22 with the implicit x (the
# default), relative to dt, at dt = 1e-3 and 5e-4 (t = 1 t0): max |nu_x - nu_z| old 0.016,
# new 0.104; max |T| diff 0.199; floor impulse 0.0116; per-step force 0.022 (each the
# same at both steps: O(dt)). With solver.x_implicit = false (everything in x explicit)
# the figures were, at dt = 1e-3 / 5e-4 / 2.5e-4 / 1.25e-4 (t = 1 t0, e_w = 1, mu_w = 0):
#   dt = 1e-3 / 5e-4 / 2.5e-4 / 1.25e-4:  max |nu_x - nu_z| old 6.2e-5 / 3.1e-5 / 1.5e-5 / 7.7e-6,
#   new 1.5e-4 / 7.6e-5 / 3.8e-5 / 1.9e-5; max |T| diff 1.3e-3 / 6.6e-4 / 3.3e-4 / 1.6e-4;
#   impulse of the floor force int S dt (0.280) 1.4e-4 / 7.1e-5 / 3.5e-5 / 1.8e-5;
#   max per-step force difference 1.1e-3 / 5.6e-4 / 2.9e-4 / 1.4e-4 - each halves with dt.
# Before the x-advection of u took the MUSCL face densities of z (it had arithmetic means)
# the nu difference stopped shrinking at 3e-5 (old: 8.3e-5 / 5.3e-5 / 3.8e-5 / 3.1e-5):
# a spatial difference, which this test catches. Stated tolerances: 0.2 dt (nu), 2 dt (T),
# 0.2 dt (impulse), 1.5 dt (force per step), and the ratio dt / (dt/2) in [0.4, 0.6].
# The lid releases under "new" (the blob falls away from it, ~2/3 of the steps), the floor
# stays in contact; the contact histories agree to one step of switching. The side walls'
# energy loss and friction are not covered (e_w = 1, mu_w = 0: the x run's floor and lid,
# in contact, would otherwise act on its rows, which have no counterpart in the column).
import pytest  # noqa: E402

from granflow.continuum.grid import StaggeredGrid  # noqa: E402
from granflow.continuum.solver import ContinuumSolver, Model, Numerics  # noqa: E402
from granflow.continuum.walls import JenkinsWall, normal_condition  # noqa: E402

_N, _L = 40, 10.0


def _blob():
    s = (np.arange(_N) + 0.5) * _L / _N
    nu = 0.05 + 0.25 * np.exp(-((s - 6.0) / 2.0) ** 2)
    sf = np.arange(_N + 1) * _L / _N
    return 4.0 * nu / np.pi, -0.3 * np.sin(np.pi * sf / _L), np.ones(_N)


def _run_transposable(bc, dt, along_x, t_end=1.0, x_implicit=True):
    """(nu, T, impulse int S_floor dt, per-step floor force, per-step contact (floor, lid),
    relative mass change) of the blob falling onto the floor (x = 0 when along_x)."""
    cond, old = normal_condition(bc), normal_condition("old")
    model = Model(wall=JenkinsWall(e_w=1.0, mu_w=0.0))
    num = Numerics(dt_max=dt, dt_min=1e-3 * dt, density_limiter="van_leer",  # the same limiter along x and z
                   x_implicit=x_implicit)
    rho, w, T = _blob()
    if along_x:
        s = ContinuumSolver(StaggeredGrid(_N, 2, _L, 1.0, x_walls=True), model, num, old, old,
                            side=cond)
        st = State(np.repeat(rho[:, None], 2, 1), np.repeat(w[:, None], 2, 1), np.zeros((_N, 3)),
                   np.repeat(T[:, None], 2, 1))
        bf = lambda t: (-1.0, 0.0)  # noqa: E731
    else:
        s = ContinuumSolver(StaggeredGrid(1, _N, 1.0, _L), model, num, cond, cond)
        st = State(rho[None, :].copy(), np.zeros((1, _N)), w[None, :].copy(), T[None, :].copy())
        bf = lambda t: (0.0, -1.0)  # noqa: E731
    s.dt_last = dt  # a fixed step from the first one
    m0 = s.mass(st)
    imp, F, con = 0.0, [], []
    for _ in range(int(round(t_end / dt))):
        assert s.step(st, bf, dt_cap=dt) == dt  # the fixed step is below every limit
        r = s.report
        if along_x:
            # the two rows stay the same (to round-off: the z-direction loops see k = 0, 1)
            assert np.allclose(r.side[:, 0], r.side[:, 1], rtol=1e-12, atol=1e-14)
            S, c = r.side[0, 0], (r.side[2, 0], r.side[3, 0])
        else:
            S, c = r.S_bot[0], (r.contact_bot[0], r.contact_top[0])
        imp += S * dt
        F.append(S)
        con.append(c)
    rho_, T_ = (st.rho[:, 0], st.T[:, 0]) if along_x else (st.rho[0], st.T[0])
    if along_x:
        assert np.abs(st.rho[:, 0] - st.rho[:, 1]).max() <= 1e-13
        assert np.abs(st.w).max() <= 1e-12  # round-off only
    return (np.pi / 4 * rho_, T_, imp, np.array(F), np.array(con), s.mass(st) / m0 - 1.0)


# tolerances on (nu, T, impulse, force) relative to dt: implicit x (measured 0.104, 0.199,
# 0.0116, 0.022) and explicit x (0.129, 1.32, 0.142, 1.13)
_TOL = {True: (0.2, 0.4, 0.03, 0.05), False: (0.2, 2.0, 0.2, 1.5)}


@pytest.mark.parametrize("x_implicit", [True, False], ids=["implicit_x", "explicit_x"])
@pytest.mark.parametrize("bc", ["old", "new"])
def test_gravity_along_x_between_side_walls_is_the_z_column_transposed(bc, x_implicit):
    diffs = []
    for dt in (1e-3, 5e-4):
        nz_, Tz, iz, Fz, cz, mz = _run_transposable(bc, dt, along_x=False)
        nx_, Tx, ix, Fx, cx, mx = _run_transposable(bc, dt, along_x=True, x_implicit=x_implicit)
        assert abs(mz) <= 1e-12 and abs(mx) <= 1e-12
        d = np.array([np.abs(nz_ - nx_).max(), np.abs(Tz - Tx).max(), abs(iz - ix),
                      np.abs(Fz - Fx).max()])
        assert np.all(d <= np.array(_TOL[x_implicit]) * dt), (dt, d)
        assert 0.27 < iz < 0.29  # the floor carries the blob: impulse ~ weight x time + momentum
        # the same contact history, up to one step at a switch
        assert (cz != cx).any(axis=1).sum() <= 2
        released_lid = (cz[:, 1] == 0.0).sum()
        if bc == "new":
            assert released_lid > 0.5 * len(cz)  # the blob falls away from the lid
        else:
            assert released_lid == 0
        assert np.all(cz[:, 0] == 1.0)  # the floor stays in contact
        diffs.append(d)
    ratio = diffs[1] / diffs[0]
    assert np.all((ratio > 0.4) & (ratio < 0.6)), ratio  # O(dt): the time discretisation
