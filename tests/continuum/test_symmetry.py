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
