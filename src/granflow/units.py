"""Physical constants and unit conversions shared by every layer (layer 1: imports nothing).

SI unless a name says otherwise: lengths in m (``_mm``: mm), times in s, accelerations in
m/s^2, masses in kg. Gamma is the peak plate acceleration in units of g.
"""

from __future__ import annotations

import math

#: standard gravity [m/s^2], the paper's value and the default of ``cell.g``
G_SI = 9.81

#: density of the paper's steel balls [kg/m^3], the default of ``dem.density``
STEEL_DENSITY = 7900.0


def time_unit(diameter_mm: float, g: float = G_SI) -> float:
    """The time unit t0 = sqrt(D/g) [s] of a ball of diameter ``diameter_mm`` [mm]."""
    return math.sqrt(diameter_mm * 1e-3 / g)


def ball_mass(diameter: float, density: float) -> float:
    """Mass [kg] of a (3D) sphere of ``diameter`` [m] and ``density`` [kg/m^3]."""
    return density * math.pi / 6.0 * diameter**3


def amplitude_mm(gamma: float, frequency: float, g: float = G_SI) -> float:
    """Drive amplitude A [mm] of a sine of ``frequency`` [Hz] with peak acceleration
    Gamma g: A = Gamma g / (2 pi f)^2."""
    return gamma * g / (2.0 * math.pi * frequency) ** 2 * 1e3


def gamma_from_amplitude(amplitude: float, frequency: float, g: float = G_SI) -> float:
    """Gamma = A (2 pi f)^2 / g of a sine of amplitude ``amplitude`` [mm] and ``frequency`` [Hz]."""
    return amplitude * (2.0 * math.pi * frequency) ** 2 / (g * 1e3)
