"""The Hertz estimates behind the DEM time step and the viscoelastic damping (no LAMMPS).

Reference numbers are worked out by hand (written in below) or by an independent
integration of the two-body impact m* x'' = -k x^(3/2) - eta m* sqrt(R* x) x' (the force
LAMMPS' ``hertz/material`` with ``damping viscoelastic`` applies, k = 4/3 E* sqrt R*).
"""

import math

import pytest
from scipy.integrate import solve_ivp

from granflow.config import load_config
from granflow.particles.contact import (
    ContactModel, automatic_timestep, contact_time, effective_modulus, hertz_constant,
    peak_overlap, reference_speed, viscoelastic_damping, viscoelastic_restitution_scaled,
)
from granflow.particles.geometry import Cell

# E = 20 GPa, nu = 0.29: E* = 2e10 / (2 (1 - 0.0841)) = 1.0918222513e10 Pa
E_STAR = 1.0918222513374823e10
# d = 2 mm, m = 3.3e-5 kg: ball-ball (m/2, R/2) and ball-wall (m, R) at 1 m/s
CELL = Cell(diameter=2e-3, width=0.04, height=0.05, n_balls=10, mass=3.3e-5, g=9.81)
T_BB, T_BW = 1.5470984371893323e-05, 1.77714942981787e-05  # 2.868 (m*^2/(R* E*^2 v))^(1/5)
D_BB, D_BW = 5.256870892566191e-06, 6.038558946722579e-06  # (15 m* v^2/(16 E* sqrt R*))^(2/5)


def _impact(k, m, r, eta, v):
    """Independent two-body impact: (duration, peak overlap, restitution)."""
    scale = (m * v * v / k) ** 0.4 / v  # delta_0 / v, the natural time

    def rhs(_t, y):
        x = max(y[0], 0.0)
        return [y[1], -(k / m) * x**1.5 - eta * math.sqrt(r * x) * y[1]]

    def apart(_t, y):
        return y[0]

    def turn(_t, y):
        return y[1]

    apart.terminal, apart.direction = True, -1
    sol = solve_ivp(rhs, (0.0, 50 * scale), [0.0, v], events=[apart, turn], rtol=1e-10,
                    atol=[1e-12 * v * scale, 1e-12 * v], max_step=0.01 * scale)
    return sol.t_events[0][0], sol.y_events[1][0][0], -sol.y_events[0][0][1] / v


def test_effective_modulus_and_hertz_formulas_by_hand():
    assert effective_modulus(2e10, 0.29) == pytest.approx(E_STAR, rel=1e-12)
    # E* = 5, m* = 2, R* = 3, v = 7
    assert contact_time(5.0, 2.0, 3.0, 7.0) == pytest.approx(1.0813325708400208, rel=1e-12)
    assert peak_overlap(5.0, 2.0, 3.0, 7.0) == pytest.approx(2.571974676034085, rel=1e-12)
    assert hertz_constant(5.0, 3.0) == pytest.approx(11.547005383792513, rel=1e-12)


def test_contact_time_and_overlap_match_an_integrated_hertz_impact():
    m, r, v = 1.65e-5, 5e-4, 0.8
    k = 4.0 / 3.0 * E_STAR * math.sqrt(r)
    t_end, peak, e = _impact(k, m, r, 0.0, v)
    assert e == pytest.approx(1.0, abs=1e-6)
    assert contact_time(E_STAR, m, r, v) == pytest.approx(t_end, rel=2e-3)
    assert peak_overlap(E_STAR, m, r, v) == pytest.approx(peak, rel=1e-6)


def test_model_takes_the_shorter_contact_time_and_the_larger_overlap():
    cm = ContactModel(2e10, 0.29, 0.9, 0.3, 0.8, 0.3)
    assert cm.e_star == pytest.approx(E_STAR, rel=1e-12)
    assert cm.contact_time(CELL, 1.0) == pytest.approx(T_BB, rel=1e-9)  # ball-ball is shorter
    assert cm.peak_overlap(CELL, 1.0) == pytest.approx(D_BW, rel=1e-9)  # ball-wall is deeper
    assert T_BB < T_BW and D_BB < D_BW


def test_reference_speed_is_the_fall_through_the_cell_plus_the_plate():
    cfg = load_config("freefall")
    assert cfg.dem.impact_speed == 0.0
    # sqrt(2 g H) + plate = sqrt(2 * 9.81 * 0.05) + 0.3
    assert reference_speed(cfg, CELL, 0.3) == pytest.approx(1.2904544411531507, rel=1e-12)
    assert reference_speed(cfg, CELL) == pytest.approx(0.9904544411531507, rel=1e-12)
    fixed = load_config("freefall", ["dem.impact_speed=0.7"])
    assert reference_speed(fixed, CELL, 0.3) == 0.7


def test_automatic_timestep_is_the_contact_time_over_steps_per_contact():
    cfg = load_config("freefall", ["dem.youngs_modulus=2e10", "dem.poisson=0.29",
                                   "dem.steps_per_contact=25", "dem.timestep=0"])
    assert automatic_timestep(cfg, CELL, 1.0) == pytest.approx(T_BB / 25, rel=1e-9)
    fixed = load_config("freefall", ["dem.timestep=2e-6"])
    assert automatic_timestep(fixed, CELL, 1.0) == 2e-6


def test_elastic_limit_has_no_damping_and_a_strong_damping_never_separates():
    assert viscoelastic_damping(1.0, 0.5, E_STAR, 1e-5, 1e-3) == 0.0
    assert viscoelastic_restitution_scaled(0.0) == 1.0
    # scaled damping beta = 16: overdamped, x never returns to 0 within s = 50 -> e = 0
    assert viscoelastic_restitution_scaled(16.0) == 0.0


def test_viscoelastic_damping_gives_the_restitution_in_an_integrated_impact():
    m, r, v = 1.65e-5, 5e-4, 0.5
    eta = viscoelastic_damping(0.8, v, E_STAR, m, r)
    k = 4.0 / 3.0 * E_STAR * math.sqrt(r)
    assert _impact(k, m, r, eta, v)[2] == pytest.approx(0.8, abs=1e-5)
    # a strong damping (beta between 2 and 4: the bracket must keep doubling)
    eta = viscoelastic_damping(0.05, v, E_STAR, m, r)
    assert _impact(k, m, r, eta, v)[2] == pytest.approx(0.05, abs=1e-5)
    eta = viscoelastic_damping(0.8, v, E_STAR, m, r)
    # the viscoelastic law: 1 - e grows with the speed (as v^(1/5) at small dissipation)
    assert _impact(k, m, r, eta, 2 * v)[2] < 0.8 - 0.01


def test_viscoelastic_model_strings_give_each_pair_its_own_restitution():
    # ball-ball: m* = m/2, R* = R/2, e = 0.8; ball-wall: m* = m, R* = R, e = 0.9, both at
    # dem.viscoelastic_speed = 0.4 m/s. Mass of the 3D steel sphere by hand: pi/6 rho d^3.
    cfg = load_config("freefall", ["dem.collision_law=viscoelastic", "dem.restitution=0.8",
                                   "dem.wall_restitution=0.9", "dem.viscoelastic_speed=0.4",
                                   "dem.youngs_modulus=2e10", "dem.poisson=0.29",
                                   "dem.friction=0.2", "dem.wall_friction=0.35"])
    d = cfg.cell.diameter_mm * 1e-3
    m, r = math.pi / 6 * cfg.dem.density * d**3, d / 2
    cm = ContactModel.from_config(cfg)
    for text, e, mu, ms, rs in ((cm.ball_ball, 0.8, 0.2, m / 2, r / 2),
                                (cm.ball_wall, 0.9, 0.35, m, r)):
        w = text.split()
        assert w[0] == "hertz/material" and float(w[1]) == 2e10 and float(w[3]) == 0.29
        assert w[4:] == ["tangential", "mindlin", "NULL", "1.0", str(mu), "damping",
                         "viscoelastic"]
        k = 4.0 / 3.0 * E_STAR * math.sqrt(rs)
        assert _impact(k, ms, rs, float(w[2]), 0.4)[2] == pytest.approx(e, abs=1e-5)


@pytest.mark.parametrize("mass,radius", [(0.0, 0.0), (0.0, 1e-3), (3e-5, 0.0)])
def test_viscoelastic_law_needs_mass_and_radius(mass, radius):
    cm = ContactModel(2e10, 0.29, 0.8, 0.3, 0.9, 0.3, law="viscoelastic", mass=mass,
                      radius=radius)
    with pytest.raises(ValueError) as e:
        cm.ball_ball
    assert str(e.value) == "the viscoelastic law needs the ball mass and radius"
