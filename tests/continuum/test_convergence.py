"""Second-order spatial convergence on a smooth nonlinear problem (SPEC §5)."""
import math

import numpy as np
import pytest

from granflow.continuum.grid import StaggeredGrid, State
from granflow.continuum.solver import ContinuumSolver, Model, Numerics
from granflow.continuum.walls import JenkinsWall, NoPenetrationWall


def standing_wave(nz, t_end=1.0, dt=2e-4, gz=-0.3):
    """A dense elastic gas (nu = 0.3) in gravity with a finite-amplitude standing wave.
    The time step is fixed and equal on all grids, so grid differences are spatial."""
    g = StaggeredGrid(1, nz, 17.5, 10.0)
    s = ContinuumSolver(g, Model(e0=1.0, wall=JenkinsWall(e_w=1.0)), Numerics(dt_max=dt),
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


def test_second_order_in_space():
    ns = (20, 40, 80, 160)
    res = {n: standing_wave(n) for n in ns}
    orders = observed_orders(res, ns)
    for var, o in orders.items():
        assert min(o) >= 1.8, (var, o)  # measured: 1.99-2.06
