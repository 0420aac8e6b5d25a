"""Second-order spatial convergence of the x-resolved solver on a smooth 2D problem
(issue 15): self-convergence on n x n grids, n = 8, 16, 32, 64, refined in x and z at once.

An elastic gas (nu = 0.3 (1 + 0.03 f), T = 1, no gravity) in an 8 x 8 sigma box with the
floor and lid ("old", free slip), f = cos(k pi x / W) cos(pi z / H) given as exact cell
averages, and
- x periodic, k = 2, with a shear flow u = 0.1 cos(pi z / H) advecting the pattern (the
  cross advection of u by w and of w by u, the corner stresses);
- or side walls ("old"), k = 1, at rest (the wall rows of x_walls, one-sided slopes).
Acoustic waves and viscous, conductive relaxation in both directions until t = 1 t0, at
the fixed step dt = 1e-3 t0 on every grid (below the explicit x limits: the stable step of
the 64 x 64 grid is 1.3e-3), so the time error, the same on every grid to leading order,
cancels in the grid differences: with dt = 5e-4 the differences agree to 3 digits.

Error of grid n: the L1 mean of (fine grid restricted to n) - (grid n); cells and the
other direction of faces by averaging, the face direction by injection. Measured
(2026-12-18) L1 differences 8-16 / 16-32 / 32-64 and observed orders (8-16-32 / 16-32-64):
- periodic + shear: rho 3.58e-5 / 1.01e-5 / 2.79e-6, orders 1.82 / 1.86; T 1.82 / 1.91;
  u 2.11 / 2.02; w 1.77 / 1.89;
- side walls: rho 1.26e-5 / 3.19e-6 / 8.02e-7, orders 1.99 / 1.99; T 2.07 / 2.03;
  u 1.91 / 1.96; w 1.91 / 1.96.
With dt = 5e-4 every difference is the same to 3 digits (the time error cancels).
Asserted: order >= 1.8 on the finest pair and >= 1.7 on the coarse pair, every field
(docs/continuum.md, "Wide cells").
"""
import math

import numpy as np
import pytest

from granflow.continuum.grid import StaggeredGrid, State
from granflow.continuum.solver import ContinuumSolver, Model, Numerics
from granflow.continuum.walls import JenkinsWall, normal_condition

W = H = 8.0
NS = (8, 16, 32, 64)
DT = 1e-3


def _run(n, walls):
    g = StaggeredGrid(n, n, W, H, x_walls=walls)
    k = 1 if walls else 2
    x = (np.arange(n) + 0.5) * W / n
    z = (np.arange(n) + 0.5) * H / n
    # exact cell averages of cos(k pi x / W) and cos(pi z / H)
    ax = math.sin(k * math.pi / (2 * n)) / (k * math.pi / (2 * n))
    az = math.sin(math.pi / (2 * n)) / (math.pi / (2 * n))
    f = np.outer(np.cos(k * math.pi * x / W) * ax, np.cos(math.pi * z / H) * az)
    rho = 4 * 0.3 / math.pi * (1 + 0.03 * f)
    u = np.zeros((g.nxu, n))
    if not walls:
        u[:] = 0.1 * np.cos(math.pi * z / H)[None, :] * az
    old = normal_condition("old")
    s = ContinuumSolver(g, Model(e0=1.0, wall=JenkinsWall(e_w=1.0)),
                        Numerics(dt_max=DT, dt_min=1e-3 * DT), old, old, side=old)
    st = State(rho, u, np.zeros((n, n + 1)), np.ones((n, n)))
    s.dt_last = DT
    m0 = s.mass(st)
    for _ in range(int(round(1.0 / DT))):
        assert s.step(st, lambda t: (0.0, 0.0), dt_cap=DT) == DT  # fixed on every grid
    assert abs(s.mass(st) / m0 - 1.0) <= 1e-12
    assert s.report.nets.sum() == 0.0  # no safety net acts on the smooth problem
    return st


def _restrict(a, var, walls):
    """The fine-grid field on the coarse grid (half the points in x and z)."""
    if var in ("rho", "T"):
        return 0.25 * (a[0::2, 0::2] + a[1::2, 0::2] + a[0::2, 1::2] + a[1::2, 1::2])
    if var == "u":  # x-faces: injection in x, mean of the two fine rows in z
        return 0.5 * (a[0::2, 0::2] + a[0::2, 1::2])
    return 0.5 * (a[0::2, 0::2] + a[1::2, 0::2])  # w: mean in x, injection in z


@pytest.mark.parametrize("walls", [False, True], ids=["periodic_shear", "side_walls"])
def test_second_order_in_space_in_2d(walls):
    res = {n: _run(n, walls) for n in NS}
    for var in ("rho", "T", "u", "w"):
        err = [np.abs(_restrict(getattr(res[2 * n], var), var, walls) - getattr(res[n], var)).mean()
               for n in NS[:-1]]
        order = [math.log2(err[j] / err[j + 1]) for j in range(len(err) - 1)]
        assert err[0] > 1e-8  # a real signal, not round-off
        assert order[-1] >= 1.8 and order[0] >= 1.7, (var, order)
