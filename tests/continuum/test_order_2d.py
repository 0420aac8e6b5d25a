"""x-resolved verification: the observed spatial order of a smooth 2D relaxation.

A gas at nu = 0.3 with a smooth density and temperature perturbation relaxes (sound waves,
diffusion, cooling) in a square box, no gravity: x periodic (or between "old" side walls),
"old" floor and lid (zero normal velocity, e_w = 1). The runs on n x n grids (n = 8, 16,
32, 64) take the same fixed step sequence, so the time error cancels in the differences
of successive grids; the fine solution is restricted to the coarse grid by 2 x 2 block
means (cell averages, second order). For a second-order scheme the difference e_n =
mean |rho_n - R rho_2n| falls by 4 per refinement: observed order log2(e_n / e_2n).
The references are the solutions themselves (self-convergence), nothing from the package's
helpers.
"""
import numpy as np
import pytest

from granflow.continuum.grid import StaggeredGrid, State
from granflow.continuum.solver import ContinuumSolver, Model, Numerics
from granflow.continuum.walls import JenkinsWall, NoPenetrationWall

L = 8.0       # sigma, box side
DT = 0.004    # t0, fixed step (below every grid's stability limit)
T_END = 1.6   # t0


def _run(n, x_walls):
    g = StaggeredGrid(n, n, L, L, x_walls=x_walls)
    xc = (np.arange(n) + 0.5) * L / n
    X, Z = np.meshgrid(xc, xc, indexing="ij")
    # zero normal derivative at every wall: cos(pi z / L) in z; in x periodic cos(2 pi x/L + 0.4)
    fx = np.cos(np.pi * X / L) if x_walls else np.cos(2 * np.pi * X / L + 0.4)
    nu = 0.3 * (1.0 + 0.1 * fx * np.cos(np.pi * Z / L))
    T = 0.5 * (1.0 + 0.1 * fx * np.cos(np.pi * Z / L + np.pi))
    st = State(4.0 / np.pi * nu, np.zeros((g.nxu, n)), np.zeros((n, n + 1)), T)
    w = NoPenetrationWall()
    s = ContinuumSolver(g, Model(wall=JenkinsWall(e_w=1.0)),
                        Numerics(dt_max=DT, accel_c=1e9, growth=1e9), w, w, side=w)
    s.dt_last = DT  # the same fixed step from the first one on every grid
    s.advance(st, T_END, lambda t: (0.0, 0.0))
    assert s.steps == round(T_END / DT)  # really the fixed step sequence
    return st


def _restrict(a):
    return 0.25 * (a[0::2, 0::2] + a[1::2, 0::2] + a[0::2, 1::2] + a[1::2, 1::2])


@pytest.mark.parametrize("x_walls", [False, True], ids=["periodic", "side-walls"])
def test_smooth_2d_relaxation_is_second_order_in_space(x_walls):
    runs = {n: _run(n, x_walls) for n in (8, 16, 32, 64)}
    orders = {}
    for field in ("rho", "T"):
        e = [np.abs(getattr(runs[n], field) - _restrict(getattr(runs[2 * n], field))).mean()
             for n in (8, 16, 32)]
        orders[field] = [np.log2(e[0] / e[1]), np.log2(e[1] / e[2])]
    # measured: see docs/continuum.md (verification); asserted: the finest pair >= 1.8
    for field, (p1, p2) in orders.items():
        assert p2 >= 1.8, (field, orders)
        assert p1 >= 1.5, (field, orders)
    # the problem is really 2D: the x structure did not decay away
    rho = runs[64].rho
    assert np.abs(rho - rho.mean(axis=0)).max() > 1e-3
