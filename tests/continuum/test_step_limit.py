"""The acceleration limit of the step (SPEC §5: dt <= c sqrt(dz / |a|max)) is the layer's:
|a|max is taken over the z-faces with mass (nu >= nu_vacuum on either side), as the CFL limit
is. A face of the vacuum fringe (nu ~ 1e-10 on both sides), whose velocity the step sets to
rest or to anything, is not the layer's motion: in the default vibrated run such faces gave
|a|max ~ 100-1 300 g while the layer's own accelerations were a few g, and the step
alternated between the limit and 1.25x growth (1 201 steps per cycle; 705 without them)."""
import numpy as np
import pytest

from granflow.continuum.grid import State
from granflow.continuum.kernels import INFO_AMAX, OK

from .conftest import make_solver


def _column(w_fringe):
    """A layer resting on the floor (old walls), nu = 0.5 below z = 5, vacuum above (nu =
    1e-12, below the density floor 1e-10); one empty face high in the vacuum carries w =
    w_fringe [sqrt(g sigma)]."""
    s = make_solver(nx=1, nz=40, height=20.0, bc="old")
    z = s.grid.z_cells
    nu = np.where(z < 5.0, 0.5, 1e-12)
    rho = (nu * 4.0 / np.pi)[None, :]
    w = np.zeros((1, 41))
    w[0, 30] = w_fringe
    st = State(rho, np.zeros((1, 40)), w, np.full((1, 40), 0.5))
    return s, st


def test_vacuum_faces_do_not_set_the_acceleration_limit():
    dt = 1e-3  # [t0]
    s, st = _column(0.0)
    assert s.try_step(st, dt, 0.0, -1.0) == OK
    a_layer = s._info[INFO_AMAX]
    # the layer settles under gravity: its accelerations are of order g, not 1e3 g
    assert 0.0 < a_layer < 50.0
    s, st = _column(5.0)  # the fringe face is set to rest: |dw/dt| = 5 / 1e-3 = 5 000 g
    assert s.try_step(st, dt, 0.0, -1.0) == OK
    assert s._buf.w[0, 30] == 0.0  # it was the empty face (set to rest)
    assert s._info[INFO_AMAX] == a_layer  # and it did not count


def test_with_x_motion_every_face_sets_the_acceleration_limit():
    """With x-motion (u != 0 somewhere, nx > 1) the limit counts every z-face again: the
    fringe's explicit x-momentum is not stable at the larger steps (a side-wall run blew
    up, docs/continuum.md "Step size"). The empty face set to rest from w = 5 gives
    |dw/dt| = 5 / 1e-3 = 5 000 g."""
    dt = 1e-3
    s = make_solver(nx=2, nz=40, height=20.0, bc="old")
    z = s.grid.z_cells
    nu = np.where(z < 5.0, 0.5, 1e-12)
    rho = np.tile(nu * 4.0 / np.pi, (2, 1))
    w = np.zeros((2, 41))
    w[:, 30] = 5.0
    u = np.zeros((2, 40))
    st = State(rho.copy(), u.copy(), w.copy(), np.full((2, 40), 0.5))
    s.num.x_uniform_fast_path = False
    assert s.try_step(st, dt, 0.0, -1.0) == OK
    assert s._info[INFO_AMAX] < 50.0  # no x-motion: the faces with mass only
    u[:, 2] = 1e-3  # a little x-motion in the layer
    st = State(rho.copy(), u, w.copy(), np.full((2, 40), 0.5))
    assert s.try_step(st, dt, 0.0, -1.0) == OK
    assert s._info[INFO_AMAX] == pytest.approx(5000.0, rel=1e-12)
