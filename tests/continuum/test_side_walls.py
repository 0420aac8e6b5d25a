"""Side walls (grid.x_boundary = "walls"), the x-direction in 2D, and the thread count.

- mass conservation between side walls and identically zero wall mass fluxes;
- an x-uniform layer between "old" side walls stays x-uniform (the walls carry its
  pressure and nothing else);
- the kernels give bit-identical results on 1 and 2 numba threads.
"""
import numba
import numpy as np
import pytest

from granflow.continuum import kernels as K
from granflow.continuum.grid import StaggeredGrid, State
from granflow.continuum.solver import ContinuumSolver, Model, Numerics
from granflow.continuum.walls import JenkinsWall, normal_condition

def _solver(nx, nz, width, height, bc, x_walls, e_w=1.0, dt_max=0.011, threads=0, scheme="euler"):
    cond = normal_condition(bc)
    model = Model(wall=JenkinsWall(e_w=e_w))
    return ContinuumSolver(StaggeredGrid(nx, nz, width, height, x_walls=x_walls), model,
                           Numerics(dt_max=dt_max, threads=threads, time_scheme=scheme), cond, cond,
                           side=cond)


def _random_wide_state(seed, nx=12, nz=30):
    rng = np.random.default_rng(seed)
    g = StaggeredGrid(nx, nz, 12.0, 15.0, x_walls=True)
    st = State.uniform_layer(g, 4.0, nu_layer=0.55, T=0.6)
    st.rho *= 1 + 0.3 * rng.uniform(size=st.rho.shape)
    st.u[1:-1] = rng.normal(0, 0.4, (nx - 1, nz))
    st.w[:, 1:-1] = rng.normal(0, 0.4, (nx, nz - 1))
    st.T *= 1 + 0.5 * rng.uniform(size=st.T.shape)
    return g, st


@pytest.mark.parametrize("bc", ["old", "new"])
def test_side_walls_conserve_mass_and_carry_no_mass_flux(bc):
    g, st = _random_wide_state(5)
    s = _solver(g.nx, g.nz, g.width, g.height, bc, True, e_w=0.5)
    m0 = s.mass(st)
    released = 0.0
    for _ in range(200):
        s.step(st, lambda t: (0.7, -1.0))
        released = max(released, 1.0 - s.report.frac_right)
    assert abs(s.mass(st) / m0 - 1.0) <= 1e-12
    assert st.rho.min() >= 0.0 and st.T.min() > 0.0
    assert np.abs(st.rho - st.rho.mean(axis=0)).max() > 1e-3  # x structure is present
    if bc == "old":
        assert s.report.frac_left == s.report.frac_right == 1.0
        assert np.all(st.u[0] == 0.0) and np.all(st.u[-1] == 0.0)
    else:  # gravity along +x pulls the layer off the left wall somewhere, at some step
        assert released > 0.0 or s.report.frac_left < 1.0
    # the mass flux through both walls is identically zero even with the wall faces moving
    rho, u_n = st.rho.copy(), np.full(st.u.shape, 0.3)
    u_n[0] = -0.5   # a released left wall face moving away (mass may not follow)
    u_n[-1] = 0.7
    w_n = np.zeros_like(st.w)
    Fz, Fx = np.zeros((g.nx, g.nz + 1)), np.zeros((g.nx, g.nz))
    rho_n, info = np.empty_like(rho), np.zeros(K.INFO_SIZE)
    Rh = np.zeros((g.nx, g.nz + 1))
    status, _, _ = K.mass_update(rho, u_n, w_n, 0.01, s.par, Rh, Fz, Fx, np.ones_like(rho), rho_n, info)
    assert status == K.OK
    assert np.all(Fx[0] == 0.0)  # face 0: left wall, read as the right wall too
    assert np.all(Fx[1:][rho[:-1] > 1e-100] != 0.0)  # u > 0: a face with mass upwind carries some
    assert abs(rho_n.sum() / rho.sum() - 1.0) <= 1e-13
    # the wall column changes only by its one interior face
    assert np.allclose(rho_n[0] - rho[0], -0.01 * Fx[1] / g.dx, rtol=0, atol=1e-14)
    assert np.allclose(rho_n[-1] - rho[-1], 0.01 * Fx[-1] / g.dx, rtol=0, atol=1e-14)


def test_x_uniform_layer_between_old_side_walls_stays_uniform():
    s = _solver(6, 40, 6.0, 20.0, "old", True)
    st = State.uniform_layer(s.grid, 5.0)
    s.advance(st, 6.0, lambda t: (0.0, -1.0 - 2.0 * np.sin(t)))
    for a in (st.rho, st.T, st.w):
        assert np.abs(a - a[:1]).max() <= 1e-12 * max(np.abs(a).max(), 1e-300)
    assert np.abs(st.u).max() == 0.0
    # the walls carry the pressure of each row: force = sum over rows of p_w dz
    assert s.report.frac_left == s.report.frac_right == 1.0
    assert s.report.force_left == pytest.approx(s.report.force_right, rel=1e-12)
    assert s.report.force_left > 0.0


@pytest.mark.slow  # compiles the parallel build of the kernel (minutes on a cold cache)
@pytest.mark.parametrize("scheme", ["euler", "extrap2"])
def test_threads_give_bit_identical_results(scheme):
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("numba has one thread only here")
    out = []
    for threads in (1, 2):
        g, st = _random_wide_state(11, nx=16, nz=24)
        s = _solver(g.nx, g.nz, g.width, g.height, "new", True, e_w=0.5, threads=threads,
                    scheme=scheme)
        for _ in range(25):
            s.step(st, lambda t: (0.3, -1.0))
        assert numba.get_num_threads() == threads
        out.append((st, s.report.side.copy(), s.report.S_bot.copy(), s.steps))
    (a, sa, ba, na), (b, sb, bb, nb) = out
    assert na == nb
    for f in ("rho", "u", "w", "T"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    assert np.array_equal(sa, sb) and np.array_equal(ba, bb)
