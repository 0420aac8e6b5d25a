"""Second-order spatial convergence on a smooth nonlinear problem (SPEC §5)."""
import math

import numpy as np
import pytest

from granflow.continuum.grid import StaggeredGrid, State
from granflow.continuum.solver import ContinuumSolver, Model, Numerics
from granflow.continuum.walls import JenkinsWall, NoPenetrationWall


def standing_wave(nz, t_end=1.0, dt=2e-4, gz=-0.3, limiter="superbee", wall_face="upwind"):
    """A dense elastic gas (nu = 0.3) in gravity with a finite-amplitude standing wave.
    The time step is fixed and equal on all grids, so grid differences are spatial."""
    g = StaggeredGrid(1, nz, 17.5, 10.0)
    num = Numerics(dt_max=dt, density_limiter=limiter, wall_face_density=wall_face)
    s = ContinuumSolver(g, Model(e0=1.0, wall=JenkinsWall(e_w=1.0)), num,
                        NoPenetrationWall(), NoPenetrationWall())
    z, zf = g.z_cells, g.z_faces
    rho0 = 4 * 0.3 / math.pi * (1 + 0.02 * np.cos(math.pi * z / g.height))
    st = State(rho0[None, :].copy(), np.zeros((1, nz)),
               (0.05 * np.sin(math.pi * zf / g.height))[None, :].copy(), np.ones((1, nz)))
    s.advance(st, t_end, lambda t: (0.0, gz))
    return st


def observed_orders(res, ns):
    out = {}
    restrict = lambda a: 0.5 * (a[0::2] + a[1::2])  # cell averages of fine pairs
    for var in ("rho", "T", "w"):
        errs = []
        for n in ns[:-1]:
            c = getattr(res[n], var)[0]
            f = getattr(res[2 * n], var)[0]
            f = f[0::2] if var == "w" else restrict(f)
            errs.append(float(np.sqrt(np.mean((c - f) ** 2))))
        out[var] = [math.log2(errs[i] / errs[i + 1]) for i in range(len(errs) - 1)]
    return out


@pytest.mark.parametrize("limiter", ["superbee", "van_leer"])
def test_second_order_in_space(limiter):
    """With the two-cell mean at the wall-adjacent faces: second order everywhere."""
    ns = (20, 40, 80, 160)
    res = {n: standing_wave(n, limiter=limiter, wall_face="mean") for n in ns}
    orders = observed_orders(res, ns)
    for var, o in orders.items():
        # measured: superbee rho 2.14/2.08, T 1.99/1.99, w 2.00/2.00; van Leer 1.99-2.06
        assert min(o) >= 1.8, (var, o)


def test_upwind_wall_face_is_first_order_at_that_face_only():
    """The default wall-face density (the donor's own value at the face next to a wall,
    solver.wall_face_density = "upwind") is first order at that one face: the RMS error of
    rho then falls as dz^1.5 (one cell of O(dz) error among N), while T and w stay second
    order. Measured (superbee): rho 1.54/1.49, T 2.00/2.00, w 2.03/2.03."""
    ns = (20, 40, 80, 160)
    res = {n: standing_wave(n) for n in ns}  # the defaults: superbee, upwind
    orders = observed_orders(res, ns)
    assert 1.35 <= min(orders["rho"]) and max(orders["rho"]) <= 1.7, orders["rho"]
    for var in ("T", "w"):
        assert min(orders[var]) >= 1.8, (var, orders[var])
