"""The acceleration limit of the step (SPEC §5: dt <= c sqrt(dz / |a|max)) is the layer's:
|a|max is taken over the z-faces with mass (nu >= nu_vacuum on either side), as the CFL limit
is. A face of the vacuum fringe (nu ~ 1e-10 on both sides), whose velocity the step sets to
rest or to anything, is not the layer's motion: in the default vibrated run such faces gave
|a|max ~ 100-1 300 g while the layer's own accelerations were a few g, and the step
alternated between the limit and 1.25x growth (1 201 steps per cycle; 705 without them)."""
import numpy as np

from granflow.continuum.grid import State
from granflow.continuum.kernels import INFO_AMAX, INFO_X_UPWIND_IMPLICIT, OK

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


def _stream_into_vacuum():
    """nx = 4 periodic, no gravity: column 1 dense (nu = 0.3), the others near-vacuum (nu =
    1e-8, above the density floor 1e-10); the x-faces 1 and 2 (either side of the dense
    column) move at u = 1 to the right, the rest at 0; the dense column's w-faces at w = 1.
    Column 2's w-faces and x-face 3 receive momentum only from upwind (the left), through
    a mass flux ~0.19 m/(sigma t0) against their own mass ~1e-8 m/sigma^2 per unit length:
    at dt = 1e-3 t0 and dx = 4.4 sigma the mass Courant number is ~4e3."""
    s = make_solver(nx=4, nz=10, height=10.0, bc="old")
    s.num.x_uniform_fast_path = False
    nu = np.full((4, 10), 1e-8)
    nu[1] = 0.3
    u = np.zeros((4, 10))
    u[1:3] = 1.0
    w = np.zeros((4, 11))
    w[1, 1:10] = 1.0
    return s, State(nu * 4.0 / np.pi, u, w, np.ones((4, 10)))


def test_x_advection_into_near_vacuum_stays_within_its_upwind_values():
    """First-order upwind x-advection is point-implicit where its explicit form is unstable
    (inflow Courant number > 1, kernels._x_upwind): the new value of a node fed from upwind
    then lies between its own and its upwind neighbours' old values for any step. The
    explicit upwind form gave w' = C (w_up - w) ~ 4e3 here (and u ~ 1e6 in the fringe of
    a side-wall run, which is why the step limit counted every face there until
    2026-12-22). Worked by hand: both nodes start at 0 and their upwind value is 1,
    so they must end in [0, 1]; at C ~ 4e3 the point-implicit value is C / (1 + C) ~ 1."""
    s, st = _stream_into_vacuum()
    assert s.try_step(st, 1e-3, 0.0, 0.0) == OK
    w2 = s._buf.w[2, 1:10]
    u3 = s._buf.u[3]
    assert np.all(w2 >= -1e-9) and np.all(w2 <= 1.0 + 1e-9), w2
    assert np.all(u3 >= -1e-9) and np.all(u3 <= 1.0 + 1e-9), u3
    # and the inflow does reach them (not set to rest, not dropped): C / (1 + C) > 0.99
    assert w2.min() > 0.99 and u3.min() > 0.99
    # counted (u-face 3, column 2's w-faces and T cells; group "fringe")
    assert s._info[INFO_X_UPWIND_IMPLICIT] >= 1 + 8 + 9
