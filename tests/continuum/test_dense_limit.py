"""The dense limit: no closure is clamped, the cap cannot leak, nu >= nu_c is an error."""
import math

import numpy as np
import pytest

from granflow.continuum import kernels as K
from granflow.continuum.closures import closures_numpy
from granflow.errors import SolverError

from .conftest import layer, make_solver


def _mass_update(s, rho, w_face, dt):
    """Run the mass phase alone on one column with face velocities w_face (upwind face
    densities), returning (rho_n, status, limiter count, cap count, info)."""
    nx, nz = rho.shape
    Rh = np.zeros((nx, nz + 1))
    for k in range(1, nz):
        Rh[:, k] = np.where(w_face[:, k] > 0, rho[:, k - 1], rho[:, k])
    Fz, Fx, sc = np.zeros((nx, nz + 1)), np.zeros((nx, nz)), np.ones((nx, nz))
    rho_n, info = np.empty_like(rho), np.zeros(K.INFO_SIZE)
    u_n = np.zeros((nx, nz))
    st, lim, cap = K.mass_update(rho, u_n, w_face, dt, s.par, Rh, Fz, Fx, sc, rho_n, info)
    return rho_n, st, lim, cap, info


def test_dense_cap_is_a_fixed_point_and_does_not_leak():
    """A column falling onto a packed bed (cells 0-5 at nu_max): one pass of receiver
    scaling would leave the mass in cell 6, which then overfills (the old leak). The fixed
    point propagates the cap up the chain: no cell ends above nu_max, mass is exact."""
    s = make_solver(nz=20)
    rho_max = s.num.nu_max * 4 / math.pi
    rho = np.full((1, 20), 0.3)
    rho[0, :6] = rho_max
    rho[0, 6:10] = 0.99 * rho_max
    w = np.zeros((1, 21))
    w[0, 1:20] = -2.0  # everything falls, 0.05 cell per step at dt = 0.025, dz = 1
    rho_n, st, lim, cap, info = _mass_update(s, rho, w, 0.025 * 20)
    assert st == K.OK
    assert rho_n.max() <= rho_max * (1 + 1e-12)
    assert abs(rho_n.sum() - rho.sum()) <= 1e-13 * rho.sum()
    assert cap >= 2 and info[K.INFO_CAP_PASSES] >= 3  # a chain: more than one pass was needed
    assert info[K.INFO_NU_MAX] == pytest.approx(math.pi / 4 * rho_n.max(), rel=1e-14)


def test_dense_cap_on_an_overfull_cell_stops_its_inflow():
    """A cell already above nu_max (corrupted input) has negative room: the cap scales its
    inflow to zero in one pass and the fixed point is reached (the kernel terminates)."""
    s = make_solver(nz=10)
    rho = np.full((1, 10), 0.5)
    rho[0, 0] = 1.045  # nu = 0.8207 > nu_max (a corrupted input)
    w = np.zeros((1, 11))
    w[0, 1] = -1.0
    rho_n, st, lim, cap, info = _mass_update(s, rho, w, 0.1)
    assert st == K.OK and cap >= 1
    assert rho_n[0, 0] == rho[0, 0]  # no inflow into the overfull cell
    assert abs(rho_n.sum() - rho.sum()) <= 1e-14 * rho.sum()


def test_density_at_nu_c_is_a_solver_error_naming_place():
    s = make_solver(nz=41)
    st = layer(s)
    st.t = 0.5
    st.rho[0, 3] = 0.8201 * 4 / math.pi
    with pytest.raises(SolverError) as e:
        s.step(st, lambda t: (0.0, -1.0))
    msg = str(e.value)
    assert "nu_c" in msg and "column 0" in msg and "cell 3" in msg and "t = 0.5" in msg
    assert s.retries == 0  # no retries: a smaller step cannot help


def test_jam_pressure_diverges_above_old_cap():
    """No clamp: p_jam at nu = 0.818 is K (0.038)^2 / 0.002 = 72.2 (by hand), far above its
    value at the old clamp 0.815 (K 0.035^2/0.005 = 24.5)."""
    s = make_solver()
    nu = np.array([0.815, 0.818, 0.8199])
    cl = closures_numpy(nu * 4 / math.pi, np.full(3, 1e-4), s.par)
    assert cl["p_jam"] == pytest.approx([24.5, 72.2, 100 * 0.0399**2 / 0.0001], rel=1e-9)
    with pytest.raises(ValueError):
        closures_numpy(np.array([0.82 * 4 / math.pi]), np.array([1.0]), s.par)
