"""Hertz contact estimates (SI): effective modulus, contact time, peak overlap, time step.

LAMMPS ``pair_style granular`` with ``hertz/material E e nu`` uses, for two identical
balls, E* = E / (2 (1 - nu^2)) and R* = R/2, m* = m/2; a ball on a granular wall uses the
same E* with R* = R, m* = m (the wall is given the balls' material).

Two collision laws (``dem.collision_law``):

* ``constant``: ``damping coeff_restitution``, e = ``dem.restitution`` at every speed.
* ``viscoelastic``: ``damping viscoelastic`` (Brilliantov et al. 1996), damping force
  eta_n0 m* a v_n with a = sqrt(R* delta) the Hertz contact radius, which gives
  1 - e ~ v^(1/5) at small dissipation (the paper's T^(1/10) law). eta_n0 is solved
  here so that e(``dem.viscoelastic_speed``) = ``dem.restitution`` (ball-ball) and
  ``dem.wall_restitution`` (ball-wall) in the two-body Hertz impact that LAMMPS integrates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ..config import ConfigError, RunConfig
from .geometry import Cell

HERTZ_TIME = 2.868  # t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5), elastic Hertz impact


def effective_modulus(youngs_modulus: float, poisson: float) -> float:
    """E* [Pa] of two identical bodies."""
    return youngs_modulus / (2.0 * (1.0 - poisson**2))


def contact_time(e_star: float, m_star: float, r_star: float, speed: float) -> float:
    """Duration [s] of an elastic Hertz impact at normal speed ``speed`` [m/s]."""
    return HERTZ_TIME * (m_star**2 / (r_star * e_star**2 * speed)) ** 0.2


def peak_overlap(e_star: float, m_star: float, r_star: float, speed: float) -> float:
    """Largest overlap [m] of an elastic Hertz impact: (15 m* v^2 / (16 E* sqrt R*))^(2/5)."""
    return (15.0 * m_star * speed**2 / (16.0 * e_star * math.sqrt(r_star))) ** 0.4


def hertz_constant(e_star: float, r_star: float) -> float:
    """k in the Hertz force F = k delta^(3/2) [N/m^1.5] (LAMMPS hertz/material: 4/3 E* sqrt R*)."""
    return 4.0 / 3.0 * e_star * math.sqrt(r_star)


def viscoelastic_restitution_scaled(beta: float) -> float:
    """e of the scaled impact x'' = -x^(3/2) - beta x^(1/2) x', x(0) = 0, x'(0) = 1.

    x = delta / delta_0, s = t v / delta_0 with delta_0 = (m* v^2 / k)^(2/5); beta =
    eta_n0 sqrt(R*) delta_0^(3/2) / v (grows as v^(1/5)). The contact ends when x returns
    to 0 (LAMMPS lets the damping pull at the end of a contact: no force limit).
    """
    if beta == 0.0:
        return 1.0

    def rhs(_s, y):
        x = max(y[0], 0.0)
        return [y[1], -x**1.5 - beta * math.sqrt(x) * y[1]]

    def out(_s, y):
        return y[0]

    out.terminal, out.direction = True, -1
    sol = solve_ivp(rhs, (0.0, 50.0), [0.0, 1.0], events=out, rtol=1e-10, atol=1e-12,
                    first_step=1e-6, max_step=0.01)
    if not sol.t_events[0].size:  # overdamped: the balls never separate
        return 0.0
    return float(-sol.y_events[0][0][1])


def viscoelastic_damping(restitution: float, speed: float, e_star: float, m_star: float,
                         r_star: float) -> float:
    """eta_n0 [1/(s m)] of LAMMPS ``damping viscoelastic`` giving ``restitution`` at ``speed``."""
    if restitution >= 1.0:
        return 0.0
    delta0 = (m_star * speed**2 / hertz_constant(e_star, r_star)) ** 0.4
    hi = 1.0
    while viscoelastic_restitution_scaled(hi) > restitution:
        hi *= 2.0
        if hi > 1e3:
            raise ConfigError(f"viscoelastic law: restitution {restitution} at {speed} m/s "
                              f"is out of reach")
    beta = brentq(lambda b: viscoelastic_restitution_scaled(b) - restitution, 0.0, hi, xtol=1e-12)
    return beta * speed / (math.sqrt(r_star) * delta0**1.5)


@dataclass(frozen=True)
class ContactModel:
    """The contact parameters of one run, and the LAMMPS model strings they give."""

    youngs_modulus: float
    poisson: float
    restitution: float
    friction: float
    wall_restitution: float
    wall_friction: float
    law: str = "constant"  # or "viscoelastic"
    law_speed: float = 0.5  # m/s, viscoelastic: the speed at which e = restitution
    mass: float = 0.0  # kg, ball (needed by the viscoelastic law)
    radius: float = 0.0  # m, ball

    @classmethod
    def from_config(cls, cfg: RunConfig) -> "ContactModel":
        d = cfg.dem
        cell = Cell.from_config(cfg)
        return cls(d.youngs_modulus, d.poisson, d.restitution, d.friction,
                   d.wall_restitution, d.wall_friction, d.collision_law, d.viscoelastic_speed,
                   cell.mass, cell.radius)

    @property
    def e_star(self) -> float:
        return effective_modulus(self.youngs_modulus, self.poisson)

    def _lammps(self, restitution: float, friction: float, m_star: float, r_star: float) -> str:
        # Hertz normal force with restitution damping (exact e for Hertz in LAMMPS) or
        # viscoelastic damping (eta_n0 solved for e at law_speed), Mindlin tangential spring
        # (k_t from E, nu), tangential damping = normal damping, Coulomb mu.
        if self.law == "viscoelastic":
            if self.mass <= 0 or self.radius <= 0:
                raise ValueError("the viscoelastic law needs the ball mass and radius")
            damp = viscoelastic_damping(restitution, self.law_speed, self.e_star, m_star, r_star)
            name = "viscoelastic"
        else:
            damp, name = restitution, "coeff_restitution"
        return (f"hertz/material {self.youngs_modulus:.10g} {damp:.10g} {self.poisson:.10g} "
                f"tangential mindlin NULL 1.0 {friction:.10g} damping {name}")

    @property
    def ball_ball(self) -> str:
        """``pair_coeff`` model text for ball-ball contacts."""
        return self._lammps(self.restitution, self.friction, self.mass / 2, self.radius / 2)

    @property
    def ball_wall(self) -> str:
        """``fix wall/gran`` model text for ball-wall contacts."""
        return self._lammps(self.wall_restitution, self.wall_friction, self.mass, self.radius)

    def contact_time(self, cell: Cell, speed: float) -> float:
        """The shorter of the ball-ball and ball-wall contact times [s] at ``speed``."""
        bb = contact_time(self.e_star, cell.mass / 2, cell.radius / 2, speed)
        bw = contact_time(self.e_star, cell.mass, cell.radius, speed)
        return min(bb, bw)

    def peak_overlap(self, cell: Cell, speed: float) -> float:
        """The larger of the ball-ball and ball-wall peak overlaps [m] at ``speed``."""
        bb = peak_overlap(self.e_star, cell.mass / 2, cell.radius / 2, speed)
        bw = peak_overlap(self.e_star, cell.mass, cell.radius, speed)
        return max(bb, bw)


def reference_speed(cfg: RunConfig, cell: Cell, plate_speed: float = 0.0) -> float:
    """Impact speed the time step must resolve [m/s]: a fall through the cell plus the plate."""
    if cfg.dem.impact_speed > 0:
        return cfg.dem.impact_speed
    return math.sqrt(2.0 * cell.g * cell.height) + plate_speed


def automatic_timestep(cfg: RunConfig, cell: Cell, speed: float) -> float:
    """The configured time step, or the Hertz contact time at ``speed`` / steps_per_contact [s]."""
    if cfg.dem.timestep > 0:
        return cfg.dem.timestep
    return ContactModel.from_config(cfg).contact_time(cell, speed) / cfg.dem.steps_per_contact
