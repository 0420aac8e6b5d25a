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


def shaking_parameter(gamma: float, frequency: float, diameter_mm: float, g: float = G_SI) -> float:
    """Shaking parameter S = A^2 omega^2 / (g D) of a sine of peak acceleration Gamma g at
    ``frequency`` [Hz], ball diameter ``diameter_mm`` [mm] (Eshuis et al. 2005): the plate's
    kinetic energy scale over g D. With A omega^2 = Gamma g: S = Gamma^2 g / (omega^2 D)."""
    omega = 2.0 * math.pi * frequency
    amp = gamma * g / omega**2  # m
    return amp**2 * omega**2 / (g * diameter_mm * 1e-3)


#: granflow's reduced units, with what each stands for (m: the mass of one ball). UDUNITS
#: does not know them ("g" even reads as gram), so outputs write values in these units with
#: ``units = "1"`` and the unit named in the ``long_name`` ("..., in units of g").
REDUCED_UNITS = {"g": "g (the gravitational acceleration)", "D": "D (the ball diameter)",
                 "g*D": "g D", "m*g*D": "m g D (m: the mass of one ball)", "1/D": "1/D",
                 "m*g/D": "m g / D (m: the mass of one ball)"}


def cf_unit(unit: str) -> tuple[str, str | None]:
    """(``units`` string that CF/UDUNITS accepts, the reduced unit's words or None) for a
    unit as granflow names it (config schema, SPEC §10): ``"g"`` -> ``("1", "g (the
    gravitational acceleration)")``, ``"mm/s"`` -> ``("mm/s", None)``; ``"s (wall)"`` -> ``"s"``."""
    if unit in REDUCED_UNITS:
        return "1", REDUCED_UNITS[unit]
    return unit.split(" (")[0], None


def si_value_of(unit: str, g: float = G_SI, diameter_mm: float | None = None) -> str | None:
    """One reduced ``unit`` in SI as a UDUNITS string ("9.81 m s-2" for g), where g and D
    determine it; None otherwise. Written as the non-CF attribute ``in_units_of``."""
    if unit == "g":
        return f"{g:.10g} m s-2"
    if diameter_mm is None:
        return None
    if unit == "D":
        return f"{diameter_mm:.10g} mm"
    if unit == "g*D":
        return f"{g * diameter_mm * 1e-3:.10g} m2 s-2"
    return None


def variable_attrs(unit: str, long_name: str, g: float = G_SI, diameter_mm: float | None = None,
                   **extra) -> dict:
    """The attributes of one output variable whose values are in ``unit`` (as SPEC §10 names
    it): a CF ``units`` string; a reduced unit goes into the ``long_name`` ("..., in units of
    g") and, where g and D fix it, into ``in_units_of`` (e.g. "9.81 m s-2": value x
    in_units_of = the SI quantity)."""
    units, words = cf_unit(unit)
    attrs = {"units": units, "long_name": long_name if words is None else f"{long_name}, in units of {words}"}
    si = si_value_of(unit, g, diameter_mm) if words is not None else None
    if si is not None:
        attrs["in_units_of"] = si
    return {**attrs, **extra}
