"""Observed order of the time schemes on a smooth problem (issue 11).

A closed box (old walls: always in contact, so no contact switch), nx = 1, nz = 41, H = 20,
inelastic gas (e0 = 0.7) under gravity, filled everywhere (no vacuum, no fringe nets):
nu = 0.3 (1 + 0.1 cos(pi z/H)), w = 0.1 sin(pi z/H), T = 1 + 0.2 cos(pi z/H). Advanced to
t = 2 t0 with a constant step dt = 0.01, 0.005, 0.0025 t0 (dt_max binding from the first step,
the acceleration limit switched off). The reference is independent of the scheme's formulas:
self-convergence, order = log2(||y_dt - y_dt/2|| / ||y_dt/2 - y_dt/4||) (RMS over cells).
Measured (this commit): euler 0.99 / 1.00 / 1.00, extrap2 1.93 / 1.93 / 1.87 (rho, w, T).
"""
import numpy as np
import pytest

from granflow.continuum.grid import State

from .conftest import make_solver


def _run(scheme, dt, nz=41, height=20.0, t_end=2.0):
    s = make_solver(nx=1, nz=nz, height=height, bc="old", dt_max=dt)
    s.num.time_scheme = scheme
    s.num.accel_c = 100.0  # constant steps: the stability limits never bind here
    s.dt_last = dt
    z = s.grid.z_cells
    zf = np.linspace(0.0, height, nz + 1)
    rho = (0.3 * 4.0 / np.pi * (1.0 + 0.1 * np.cos(np.pi * z / height)))[None, :]
    w = (0.1 * np.sin(np.pi * zf / height))[None, :]
    w[:, 0] = w[:, -1] = 0.0
    T = (1.0 + 0.2 * np.cos(np.pi * z / height))[None, :]
    st = State(rho, np.zeros((1, nz)), w, T)
    fallbacks = []
    s.advance(st, t_end, lambda t: (0.0, -1.0), lambda a, b, r: fallbacks.append(r.nets[-1]))
    assert s.steps == round(t_end / dt)  # really constant steps
    return st, sum(fallbacks)


def _orders(scheme):
    runs = [_run(scheme, dt) for dt in (0.01, 0.005, 0.0025)]
    assert all(fb == 0 for _, fb in runs)  # no fallback to first order on a smooth problem
    out = {}
    for f in ("rho", "w", "T"):
        a, b, c = (getattr(st, f) for st, _ in runs)
        out[f] = np.log2(np.sqrt(((a - b) ** 2).mean()) / np.sqrt(((b - c) ** 2).mean()))
    return out


def test_extrap2_is_second_order_on_a_smooth_problem():
    orders = _orders("extrap2")
    assert min(orders.values()) >= 1.8, orders


def test_euler_is_first_order_on_the_same_problem():
    """The same study must tell the schemes apart (a broken extrapolation gives ~1)."""
    orders = _orders("euler")
    assert all(0.9 <= o <= 1.2 for o in orders.values()), orders


def test_unknown_time_scheme_is_an_error():
    from granflow.continuum.solver import ContinuumSolver, Numerics
    from granflow.errors import SolverError

    s = make_solver()
    with pytest.raises(SolverError, match="time_scheme"):
        ContinuumSolver(s.grid, s.model, Numerics(time_scheme="rk4"), s.bottom, s.top)
