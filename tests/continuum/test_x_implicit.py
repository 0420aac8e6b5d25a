"""The implicit x-direction (solver.x_implicit, docs/continuum.md "Implicit x"): the batched
(cyclic) tridiagonal solvers of its rows, and a packed column along x between side walls stepped far
above the explicit x-acoustic and x-diffusive limits."""
import math

import numpy as np
import pytest

from granflow.continuum import kernels as K
from granflow.continuum.grid import StaggeredGrid, State
from granflow.continuum.kernels import thomas_cols, thomas_cyclic_rows, thomas_rows
from granflow.continuum.solver import ContinuumSolver, Model, Numerics
from granflow.continuum.walls import JenkinsWall, normal_condition

from .test_static_column import hydrostatic_profile


@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.parametrize("n", [2, 3, 9])
def test_batched_row_solvers_solve_each_system_of_their_range(n, periodic):
    """thomas_rows / thomas_cyclic_rows (the x-row solves: node j of system k at [j, k])
    against numpy's dense solve of each system, and thomas_cols (the column solves) on the
    same systems transposed; systems outside [k0, k1) are not touched, and a zero
    right-hand side gives zero exactly."""
    m, k0, k1 = 7, 2, 6
    rng = np.random.default_rng(10 * n + periodic)
    a, c = -rng.random((n, m)), -rng.random((n, m))
    b = 0.5 + np.abs(a) + np.abs(c) + rng.random((n, m))
    d = rng.standard_normal((n, m))
    x = np.full((n, m), -7.0)
    if periodic:
        thomas_cyclic_rows(a.copy(), b.copy(), c.copy(), d.copy(), x, n, k0, k1,
                           np.empty((n, m)), np.empty((n, m)))
    else:
        thomas_rows(a.copy(), b.copy(), c.copy(), d.copy(), x, n, k0, k1)
    for k in range(m):
        if not k0 <= k < k1:
            assert np.all(x[:, k] == -7.0)
            continue
        A = np.zeros((n, n))
        for j in range(n):
            A[j, j] += b[j, k]
            if periodic:  # corners wrapped (for n = 2 they add)
                A[j, (j - 1) % n] += a[j, k]
                A[j, (j + 1) % n] += c[j, k]
            else:  # a[0] and c[n-1] ignored
                if j > 0:
                    A[j, j - 1] = a[j, k]
                if j < n - 1:
                    A[j, j + 1] = c[j, k]
        np.testing.assert_allclose(x[:, k], np.linalg.solve(A, d[:, k]), rtol=1e-12, atol=1e-14)
    if not periodic:  # thomas_cols: the same systems in the column layout (system k in row k)
        xc = np.full((m, n), -7.0)
        thomas_cols(a.T.copy(), b.T.copy(), c.T.copy(), d.T.copy(), xc, n, k0, k1)
        np.testing.assert_allclose(xc[k0:k1].T, x[:, k0:k1], rtol=1e-12, atol=1e-14)
        assert np.all(xc[:k0] == -7.0) and np.all(xc[k1:] == -7.0)
    z = np.empty((n, m))
    if periodic:
        thomas_cyclic_rows(a.copy(), b.copy(), c.copy(), np.zeros((n, m)), z, n, 0, m,
                           np.empty((n, m)), np.empty((n, m)))
    else:
        thomas_rows(a.copy(), b.copy(), c.copy(), np.zeros((n, m)), z, n, 0, m)
    assert np.all(z == 0.0)


@pytest.mark.parametrize("bc", ["old", "new"])
def test_packed_column_along_x_is_hydrostatic_far_above_the_explicit_step_limits(bc):
    """An elastic column of mass 6 (T = 0.2: nu = 0.715 at the wall) under gravity along -x
    between side walls relaxes to the hydrostatic profile of the equation of state (scipy
    integration, independent of the kernels) at the step dt_max = 0.011 t0, 23 times the
    explicit x-acoustic / x-diffusive limit of the final state (4.8e-4 t0). Measured
    (nx = 81, 20 sigma, t = 100 t0): 9 107 steps, error 6.1e-4 of the peak density, max |u|
    1.6e-3, both conditions; with solver.x_implicit = false the same run needs 205 866 steps
    (error 6.1e-4). Dropping the implicit viscous term fails it (planted mutant
    x_viscous_dropped); dropping the pressure increment does not (at dx = 0.25 sigma the
    implicit viscosity alone damps the grid's sound waves): the next test covers that."""
    n, H = 81, 20.0
    model = Model(e0=1.0, wall=JenkinsWall(e_w=1.0, mu_w=0.0), nu_vacuum=1e-9)
    old = normal_condition("old")
    s = ContinuumSolver(StaggeredGrid(n, 2, H, 1.0, x_walls=True), model, Numerics(dt_max=0.011),
                        old, old, side=normal_condition(bc))
    col = State.uniform_layer(StaggeredGrid(1, n, 17.5, H), 6.0, nu_layer=0.6, T=0.2, bottom=True)
    st = State(np.repeat(col.rho[0][:, None], 2, 1), np.zeros((n + 1, 2)), np.zeros((n, 3)),
               np.repeat(col.T[0][:, None], 2, 1))
    m0 = s.mass(st)
    s.advance(st, 100.0, lambda t: (-1.0, 0.0))
    assert abs(s.mass(st) / m0 - 1.0) < 1e-12
    rho, T = st.rho[:, 0], st.T[:, 0]
    dense = rho > 1e-3
    Tm = float((rho * T).sum() / rho.sum())
    assert T[dense].std() / Tm < 1e-3  # isothermal (measured 1.4e-5)
    assert 0.70 < math.pi / 4 * rho.max() < 0.73  # packed at the wall (measured 0.715)
    x = (np.arange(n) + 0.5) * H / n
    ref = hydrostatic_profile(x, Tm, rho.sum() * H / n, s.par)
    assert np.abs(rho - ref)[dense].max() / rho.max() < 3e-3
    assert np.abs(st.u).max() < 1e-2  # at rest
    # the steps were far above what the explicit x-direction allows in this state
    explicit = s.par.copy()
    explicit[K.P_XIMP] = 0.0
    limit = K.stable_dt(st.rho, st.u, st.w, st.T, explicit)
    assert 100.0 / s.steps > 10.0 * limit, (s.steps, limit)


def test_sound_in_a_dense_gas_on_a_coarse_x_grid_is_damped_above_the_explicit_limit():
    """A dense elastic gas (nu = 0.5 (1 + 0.01 cos(2 pi x/L)), T = 1, no gravity, x periodic,
    32 columns over 64 sigma: dx = 2 sigma, where a cell's acoustic Reynolds number is
    large) at the fixed step dt = 1 t0, 5 times the explicit x-acoustic limit (0.195 t0):
    the implicit pressure increment makes the sound wave decay (backward-Euler damping;
    measured: the density range falls to 9.5e-4 of its start in 200 steps, max |u| 1e-5),
    mass exact. Without the increment (planted mutant x_pressure_increment_dropped) the
    range grows 77-fold in 40 steps and the run breaks down."""
    nx, L = 32, 64.0
    old = normal_condition("old")
    model = Model(e0=1.0, wall=JenkinsWall(e_w=1.0, mu_w=0.0))
    s = ContinuumSolver(StaggeredGrid(nx, 2, L, 2.0), model, Numerics(dt_max=1.0, dt_min=1e-3), old, old)
    x = (np.arange(nx) + 0.5) * L / nx
    rho = 4 / math.pi * 0.5 * (1 + 0.01 * np.cos(2 * math.pi * x / L))
    st = State(np.repeat(rho[:, None], 2, 1), np.zeros((nx, 2)), np.zeros((nx, 3)), np.ones((nx, 2)))
    explicit = s.par.copy()
    explicit[K.P_XIMP] = 0.0
    assert K.stable_dt(st.rho, st.u, st.w, st.T, explicit) < 0.2  # the step is 5x above it
    m0, a0 = s.mass(st), np.ptp(st.rho[:, 0])
    s.dt_last = 1.0
    for _ in range(200):
        assert s.step(st, lambda t: (0.0, 0.0), dt_cap=1.0) == 1.0
    assert np.ptp(st.rho[:, 0]) / a0 < 1e-2
    assert np.abs(st.u).max() < 1e-3
    assert abs(s.mass(st) / m0 - 1.0) < 1e-12
