"""Independent checks of the closures and the energy equation against numbers worked out by
hand from SPEC §3 (no package helper recomputes a reference here).

Torquato (disks): g = (1 - 7 nu/16)/(1 - nu)^2 below nu_f = 0.69, g_f (nu_c - nu_f)/(nu_c - nu)
above, nu_c = 0.82, g_f = (1 - 7*0.69/16)/0.31^2 = 0.698125/0.0961 = 7.2645681581685...
  nu = 0.1: 0.95625/0.81 = 1.1805555...      nu = 0.3: 0.86875/0.49 = 1.7729591...
  nu = 0.5: 0.78125/0.25 = 3.125             nu = 0.69: g_f = 7.2645682
  nu = 0.75: g_f 0.13/0.07 = 13.491341        nu = 0.8: g_f 0.13/0.02 = 47.219693

Homogeneous cooling (SPEC: rho dT/dt = -gamma, gamma = 4 rho G T^{3/2} (1-e^2)/sqrt(pi)):
dT/dt = -a T^{3/2} with a = 4 G (1-e^2)/sqrt(pi). With T = T0/(1+t/t_H)^2,
dT/dt = -(2/t_H) T0^{-1/2} T^{3/2}, so t_H = sqrt(pi) / (2 G (1-e^2) sqrt(T0)).
At nu = 0.3, e = 0.7, T0 = 1: G = 0.3 * 1.7729592 = 0.5318878, 1 - e^2 = 0.51,
t_H = 1.7724539 / (2 * 0.5318878 * 0.51) = 3.2670 (t0).

Late time under e(T) = 1 - (1-e0)(T/T0)^{1/10}: 1 - e^2 = (1-e)(1+e) -> 2(1-e0)(T/T0)^{1/10}
as T -> 0, so dT/dt ~ -T^{3/2 + 1/10} = -T^{8/5}; then T^{-3/5} grows linearly in t and
T ~ t^{-5/3}. The correction is O((1-e0)(T/T0)^{1/10}): 0.3 % at T = 1e-20.
"""
import math

import numpy as np
import pytest

from granflow.continuum.closures import closures_numpy, radial_distribution
from granflow.continuum.grid import StaggeredGrid, State
from granflow.continuum.kernels import OK
from granflow.continuum.solver import ContinuumSolver, Model, Numerics
from granflow.continuum.walls import CavitationWall, JenkinsWall, NoPenetrationWall

G_F = 0.698125 / 0.0961
TORQUATO = {0.1: 0.95625 / 0.81, 0.3: 0.86875 / 0.49, 0.5: 3.125, 0.69: G_F,
            0.75: G_F * 0.13 / 0.07, 0.8: G_F * 0.13 / 0.02}


@pytest.mark.parametrize("nu", sorted(TORQUATO))
def test_torquato_g_by_hand(nu):
    assert radial_distribution(nu, 0.69, 0.82, G_F) == pytest.approx(TORQUATO[nu], rel=1e-12)
    # and through the solver's own closure path (g_f computed by the package): with e = 1
    # and T = 1, p / (rho T chi_v) = 1 + 2 nu g
    s = _uniform_solver(nu, e0=1.0)
    rho = 4 * nu / math.pi
    p = closures_numpy(np.array([rho]), np.array([1.0]), s.par)["p"][0]
    chi_v = nu * nu / (nu * nu + 1e-6)
    assert (p / (rho * chi_v) - 1) / (2 * nu) == pytest.approx(TORQUATO[nu], rel=1e-10)


def _uniform_solver(nu, e0=0.7, e_exponent=0.1, e_w=1.0, C=0.6, T_floor=1e-8, nz=10, bc="new"):
    grid = StaggeredGrid(1, nz, 17.5, float(nz))
    wall = CavitationWall() if bc == "new" else NoPenetrationWall()
    return ContinuumSolver(grid, Model(e0=e0, e_exponent=e_exponent, wall=JenkinsWall(e_w=e_w, C=C)),
                           Numerics(T_floor=T_floor, dt_max=1e9), wall, wall)


def _uniform_state(nu, T, nz=10):
    return State(np.full((1, nz), 4 * nu / math.pi), np.zeros((1, nz)), np.zeros((1, nz + 1)),
                 np.full((1, nz), T))


def _cool(s, st, t_end, rel_dt):
    """Step a homogeneous state with dt = rel_dt * (t + 1e-2) until t_end; returns (t, T)."""
    ts, Ts = [st.t], [st.T.mean()]
    while st.t < t_end:
        dt = min(rel_dt * (st.t + 1e-2), t_end - st.t)
        assert s.try_step(st, dt, 0.0, 0.0) == OK
        b = s._buf
        st.rho, st.u, st.w, st.T = b.rho.copy(), b.u.copy(), b.w.copy(), b.T.copy()
        st.t += dt
        ts.append(st.t)
        Ts.append(st.T.mean())
    return np.array(ts), np.array(Ts)


def test_haff_cooling_constant_e():
    """Constant e (exponent 0), elastic walls: T = T0/(1+t/t_H)^2 with t_H = 3.2670 (by hand).
    Backward-Euler cooling with dt = 0.2 % of t: tolerance 0.5 % on T over 10 t_H."""
    t_H = math.sqrt(math.pi) / (2 * 0.3 * (0.86875 / 0.49) * 0.51)
    assert t_H == pytest.approx(3.2670, abs=1e-4)
    s = _uniform_solver(0.3, e_exponent=0.0)
    st = _uniform_state(0.3, 1.0)
    t, T = _cool(s, st, 10 * t_H, 2e-3)
    assert np.ptp(st.T) < 1e-12 and np.abs(st.w).max() < 1e-12  # stays homogeneous, at rest
    np.testing.assert_allclose(T, 1.0 / (1 + t / t_H) ** 2, rtol=5e-3)


def test_late_time_cooling_law_is_t_to_minus_five_thirds():
    """The paper's e(T) (exponent 1/10): local slope d ln T / d ln t -> -5/3 (3 % tolerance
    at T ~ 1e-20, where the O(0.3 T^0.1) correction is 0.3 % and the first-order time error
    about 0.5 %); with constant e the same run gives the Haff slope -2."""
    s = _uniform_solver(0.3, T_floor=1e-300)
    st = _uniform_state(0.3, 1.0)
    t, T = _cool(s, st, 1e13, 5e-3)
    assert T[-1] < 1e-18
    late = t > 1e11
    slope = np.polyfit(np.log(t[late]), np.log(T[late]), 1)[0]
    assert slope == pytest.approx(-5 / 3, rel=0.03)
    s2 = _uniform_solver(0.3, e_exponent=0.0, T_floor=1e-300)
    t2, T2 = _cool(s2, _uniform_state(0.3, 1.0), 1e6, 5e-3)
    slope2 = np.polyfit(np.log(t2[t2 > 1e4]), np.log(T2[t2 > 1e4]), 1)[0]
    assert slope2 == pytest.approx(-2.0, rel=0.01)


def test_jenkins_wall_energy_flux_budget_in_one_step():
    """Elastic collisions (e0 = 1), fluid at rest, both walls in contact, e_w = 0.5, C = 0.6:
    the column's energy drops by dt C (1-e_w) sqrt(T) p_w (T'_w / T) per wall (the flux is
    implicit in T), nothing else changes T. p_w = rho T (1 + 2 G) chi_v at nu = 0.5, T = 1:
    (2/pi) * 4.125 * 0.25/0.250001."""
    nz, dt = 10, 0.05
    s = _uniform_solver(0.5, e0=1.0, e_w=0.5, C=0.6, nz=nz)
    st = _uniform_state(0.5, 1.0, nz)
    assert s.try_step(st, dt, 0.0, 0.0) == OK
    assert s.report.contact_bot[0] == 1.0 and s.report.contact_top[0] == 1.0
    T1 = s._buf.T[0]
    rho = 2 / math.pi
    p_w = rho * 4.125 * 0.25 / 0.250001
    loss = (rho * (1.0 - T1)).sum() * 1.0  # dz = 1
    expect = dt * 0.6 * 0.5 * 1.0 * p_w * (T1[0] + T1[-1])
    assert loss == pytest.approx(expect, rel=1e-9)
    assert loss > 0.01  # the flux is not negligible in this step


def test_no_wall_energy_flux_while_released():
    """The same column moving off the plate under an upward pull: bottom released, its wall
    cell's T' is the same with e_w = 0.5 as with elastic walls (e_w = 1) to round-off; the
    top, in contact, loses energy only with e_w < 1."""
    out = {}
    for e_w in (0.5, 1.0):
        s = _uniform_solver(0.5, e0=1.0, e_w=e_w, C=0.6)
        st = _uniform_state(0.5, 1.0)
        st.w[0, :-1] = 0.5  # moving up, off the plate, into the lid
        assert s.try_step(st, 0.01, 0.0, 1.0) == OK
        assert s.report.contact_bot[0] == 0.0 and s.report.contact_top[0] == 1.0
        out[e_w] = s._buf.T[0].copy()
    assert out[0.5][0] == pytest.approx(out[1.0][0], rel=1e-13)
    assert out[0.5][-1] < out[1.0][-1] * (1 - 1e-4)
