"""Hertz contact estimates (SI): effective modulus, contact time, peak overlap, time step.

LAMMPS ``pair_style granular`` with ``hertz/material E e nu`` uses, for two identical
balls, E* = E / (2 (1 - nu^2)) and R* = R/2, m* = m/2; a ball on a granular wall uses the
same E* with R* = R, m* = m (the wall is given the balls' material).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..config import RunConfig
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


@dataclass(frozen=True)
class ContactModel:
    """The contact parameters of one run, and the LAMMPS model strings they give."""

    youngs_modulus: float
    poisson: float
    restitution: float
    friction: float
    wall_restitution: float
    wall_friction: float

    @classmethod
    def from_config(cls, cfg: RunConfig) -> "ContactModel":
        d = cfg.dem
        return cls(d.youngs_modulus, d.poisson, d.restitution, d.friction,
                   d.wall_restitution, d.wall_friction)

    @property
    def e_star(self) -> float:
        return effective_modulus(self.youngs_modulus, self.poisson)

    def _lammps(self, restitution: float, friction: float) -> str:
        # Hertz normal force with restitution damping (exact e for Hertz in LAMMPS), Mindlin
        # tangential spring (k_t from E, nu), tangential damping = normal damping, Coulomb mu.
        return (f"hertz/material {self.youngs_modulus:.10g} {restitution:.10g} {self.poisson:.10g} "
                f"tangential mindlin NULL 1.0 {friction:.10g} damping coeff_restitution")

    @property
    def ball_ball(self) -> str:
        """``pair_coeff`` model text for ball-ball contacts."""
        return self._lammps(self.restitution, self.friction)

    @property
    def ball_wall(self) -> str:
        """``fix wall/gran`` model text for ball-wall contacts."""
        return self._lammps(self.wall_restitution, self.wall_friction)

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
