"""The schema: every section and value of a run, each value with a unit and a range.

Defaults are the paper's (SPEC §2). Lengths the user gives are in ball diameters D unless
the key says ``_mm``; times in seconds; accelerations in g.
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator
from pydantic_core import PydanticCustomError

from ..units import G_SI, STEEL_DENSITY, time_unit
from .dotted import flatten


def q(default: Any, unit: str, description: str = "", **ranges: Any) -> Any:
    """A field with a unit and a validated range (pydantic ``ge/gt/le/lt``)."""
    return Field(default, description=description, json_schema_extra={"unit": unit}, **ranges)


#: the largest integer a config value may take: every integer ends up in a NetCDF attribute
#: or a numpy array as int64 (``config_json`` keeps the config; seeds go to numpy)
INT64_MAX = 2**63 - 1

#: samples (of the plate position, of the output frames) per drive cycle, at least
MIN_SAMPLES_PER_CYCLE = 20
#: output frames after the flip of gravity (free fall), at least
MIN_FALL_FRAMES = 2
#: samples a top-hat smoothing window must span, at least (narrower is no smoothing)
MIN_SAMPLES_PER_WINDOW = 2


class _Section(BaseModel):
    # strict: a boolean is not a number and a string is not a number (ints are still
    # accepted for floats); NaN and +-inf are refused everywhere
    model_config = ConfigDict(extra="forbid", validate_assignment=True, frozen=False, strict=True,
                              allow_inf_nan=False)


def cross_field_error(text: str) -> PydanticCustomError:
    """A check across two keys: ``text`` names both (``config.messages`` prints it as is)."""
    return PydanticCustomError("granflow_cross_field", text)


class Cell(_Section):
    """The experimental cell and the balls (SPEC §2)."""

    diameter_mm: float = q(3.175, "mm", "ball diameter D", gt=0.01, le=1000.0)
    width: float = q(17.5, "D", "cell width", ge=2.0, le=1000.0)
    height: float = q(20.0, "D", "cell height (floor to lid)", ge=2.0, le=1000.0)
    n_balls: int = q(85, "1", "number of balls N (paper: 51-117)", ge=1, le=100000)
    g: float = q(G_SI, "m/s^2", "gravitational acceleration", gt=0.0, le=1000.0)

    @property
    def t0(self) -> float:
        """Time unit sqrt(D/g) [s]."""
        return time_unit(self.diameter_mm, self.g)


class Material(_Section):
    """Collisional closures of the kinetic theory and the jammed-state pressure (SPEC §3)."""

    e0: float = q(0.7, "1", "restitution coefficient at T >= T0", gt=0.0, le=1.0)
    T0: float = q(1.0, "g*D", "temperature above which e = e0", gt=0.0, le=1e6)
    e_exponent: float = q(0.1, "1", "exponent of e(T) = 1-(1-e0)(T/T0)^x", ge=0.0, le=2.0)
    l0: float = q(20.0, "D", "transport cutoff mean free path; nu0 = 1/(6 sqrt2 l0)", gt=0.0, le=1e6)
    nu_vacuum: float = q(1e-3, "1", "vacuum cutoff of the pressure, p *= nu^2/(nu_v^2+nu^2)", gt=0.0, le=0.1)
    nu_f: float = q(0.69, "1", "freezing volume fraction of the Torquato g(nu)", gt=0.1, lt=0.9)
    nu_c: float = q(0.82, "1", "random close packing of the Torquato g(nu)", gt=0.1, lt=0.9069)
    jam_nu: float = q(0.78, "1", "onset nu_j of the jammed-state pressure", gt=0.1, lt=0.9)
    jam_stiffness: float = q(100.0, "m*g/D", "K of p_jam = K (nu-nu_j)^2/(nu_c-nu)", ge=0.0, le=1e8)
    stress_bound: bool = Field(False, description="bound the viscous stress by the pressure, "
                               "mu |S| <= p + p_jam (realizability; off: the paper's Navier-Stokes "
                               "stress, which carries the old wall's tension; docs/continuum.md)",
                               json_schema_extra={"unit": "choice"})

    @property
    def nu0(self) -> float:
        """Low-density transport cutoff volume fraction [1]."""
        return 1.0 / (6.0 * math.sqrt(2.0) * self.l0)


class Wall(_Section):
    """Jenkins (1992) flat-wall conditions, both walls (SPEC §4)."""

    e_w: float = q(0.5, "1", "wall restitution", ge=0.0, le=1.0)
    mu_w: float = q(0.0, "1", "wall friction (0: free slip)", ge=0.0, le=10.0)
    energy_constant: float = q(
        4.0 * math.sqrt(2.0) / (3.0 * math.pi), "1",
        "C in the wall energy flux C(1-e_w)sqrt(T)p_w", ge=0.0, le=10.0,
    )


class GridSettings(_Section):
    """The continuum grid: nx columns (periodic, or between two side walls), nz cells wall to wall."""

    nx: int = q(5, "1", "columns in x", ge=1, le=4096)
    nz: int = q(321, "1", "cells in z, wall to wall", ge=9, le=20001)
    x_boundary: Literal["periodic", "walls"] = q(
        "periodic", "1", "x periodic, or side walls at x = 0 and x = cell.width with the Jenkins "
        "tangential and energy conditions and the run's normal condition (bc; needs nx >= 2)")


class Solver(_Section):
    """Time stepping and its safety measures: the dense cap nu_max, the T floor (SPEC §3, §5)."""

    cfl: float = q(0.4, "1", "acoustic/advective Courant number", gt=0.0, le=1.0)
    accel_c: float = q(0.25, "1", "c in dt <= c sqrt(dz/|a|max)", gt=0.0, le=2.0)
    dt_min: float = q(1e-9, "s", "smallest time step before the run stops", gt=0.0, le=1.0)
    dt_max: float = q(2e-4, "s", "largest time step", gt=0.0, le=1.0)
    nu_max: float = q(0.8195, "1", "safety net behind the diverging p_jam: mass fluxes keep nu <= this (< nu_c)",
                      gt=0.1, lt=0.9)
    T_floor: float = q(1e-8, "g*D", "temperature floor (energy added is reported)", gt=0.0, le=1.0)
    time_scheme: Literal["euler", "extrap2"] = Field(
        "extrap2", description="time integration: IMEX Euler (order 1) or its Richardson "
        "extrapolation (order 2, docs/continuum.md)", json_schema_extra={"unit": "choice"})
    density_limiter: Literal["superbee", "van_leer", "mc", "koren"] = Field(
        "superbee", description="slope limiter of the face density in the mass flux (MUSCL): "
        "superbee keeps the layer's fronts sharpest (docs/continuum.md)",
        json_schema_extra={"unit": "choice"})
    wall_face_density: Literal["upwind", "mean"] = Field(
        "upwind", description="face density of the mass flux out of a wall cell: the donor's own "
        "value (upwind) or the mean of the two cells (docs/continuum.md)",
        json_schema_extra={"unit": "choice"})
    x_uniform_fast_path: bool = Field(
        True, description="step a state that is the same in every column (x periodic, u = 0, no "
        "x force, mu_w = 0) on one column and copy it: the same result to round-off, nx times "
        "cheaper (docs/continuum.md)", json_schema_extra={"unit": "choice"})
    x_implicit: bool = Field(
        True, description="with nx > 1: the x-pressure increment, the x-normal viscous stress, "
        "the x-shear of w and the x-conduction implicit (a tridiagonal per row after the column "
        "solves), so no x-acoustic or x-diffusive step limit; false: explicit, as before "
        "2026-12-22 (docs/continuum.md)", json_schema_extra={"unit": "choice"})
    threads: int = q(1, "1", "numba threads of the continuum kernels (0: all cores; 1: the serial "
                     "kernel); results are bit-identical for any count", ge=0, le=1024)
    net_budget_warn: float = q(1e-5, "1", "safety nets that move mass/energy/momentum: warn past this "
                               "fraction of cell-steps", ge=0.0, le=1.0)
    net_budget_fail: float = q(1e-3, "1", "... and stop with an error past this fraction", ge=0.0, le=1.0)
    fringe_budget_warn: float = q(1e-2, "1", "positivity limiter / dropped T MUSCL correction (dilute "
                                  "fringe): warn past this fraction of cell-steps", ge=0.0, le=1.0)
    fringe_budget_fail: float = q(0.2, "1", "... and stop with an error past this fraction", ge=0.0, le=1.0)
    order_fallback_warn: float = q(0.1, "1", "extrap2: warn when more than this fraction of the "
                                   "cell-steps kept their first-order result (order_fallback: the "
                                   "run is then first order in time there)", ge=0.0, le=1.0)
    checkpoint_seconds: float = q(60.0, "s (wall)", "checkpoint interval", gt=0.0, le=1e6)


class FreeFall(_Section):
    """Free fall from the lid (SPEC §6); time zero is the flip of gravity."""

    pack_time: float = q(0.15, "s", "gravity up at full strength, packs against the lid", ge=0.0, le=100.0)
    ramp_time: float = q(0.15, "s", "slow ramp of |g| to zero", ge=0.0, le=100.0)
    fall_time: float = q(0.25, "s", "time after the flip", gt=0.0, le=100.0)
    flux_line_depth: float = q(5.0, "D", "flux line below the lid", gt=0.0, le=1000.0)
    output_rate: float = q(840.0, "Hz", "output frames per second", gt=0.0, le=1e6)


class Vibration(_Section):
    """The vibrated plate (SPEC §6): half-sine z_b = A max(0, sin 2 pi f t), or a sine
    z_b = A sin 2 pi f t (``waveform = "sine"``, the literature's drive; docs/dem.md)."""

    waveform: Literal["half_sine", "sine"] = Field(
        "half_sine", description="plate motion: the paper's half-sine A max(0, sin 2 pi f t) or a "
        "full sine A sin 2 pi f t (ignored with trajectory_csv)", json_schema_extra={"unit": "choice"},
    )

    gamma: float = q(3.0, "1", "Gamma = A (2 pi f)^2 / g", gt=0.0, le=100.0)
    frequency: float = q(10.0, "Hz", "drive frequency f", gt=0.0, le=10000.0)
    cycles: int = q(10, "1", "cycles simulated at least (the last is reported)", ge=1, le=100000)
    periodic_tolerance: float = q(0.01, "1", "run on until the cycle-to-cycle change of nu (max over "
                                  "z and phase, relative to its range) is below this", gt=0.0, le=1.0)
    max_cycles: int = q(120, "1", "hard limit: give up (error) if not periodic after this many "
                        "cycles (at least vibration.cycles)", ge=1, le=100000)
    patience_cycles: int = q(40, "1", "a run not periodic after this many cycles goes on (up to "
                             "vibration.max_cycles) only while it converges: the change at some lag "
                             "falling over two successive windows at a rate that reaches "
                             "vibration.periodic_tolerance by max_cycles", ge=2, le=100000)
    max_period: int = q(4, "1", "longest period, in drive cycles, the periodicity check looks for "
                        "(period k: each of the last k cycles repeats the one k back)", ge=1, le=16)
    sample_rate: float = q(840.0, "Hz", "position sampling rate (camera)", gt=0.0, le=1e7)
    smoothing: float = q(5e-3, "s", "top-hat width applied to the acceleration", ge=0.0, le=1.0)
    noise_mm: float = q(0.0, "mm", "rms noise added to the sampled position", ge=0.0, le=100.0)
    noise_seed: int = q(0, "1", "seed of the position noise", ge=0, le=INT64_MAX)
    trajectory_csv: str | None = Field(
        None, description="measured plate trajectory CSV (time [s], position [mm])",
        json_schema_extra={"unit": "path"},
    )
    output_rate: float = q(840.0, "Hz", "output frames per second", gt=0.0, le=1e6)


class Analysis(_Section):
    """Experiment analysis and flight timing (SPEC §7, §8)."""

    pixels_per_diameter: int = q(20, "1/D", "raster resolution", ge=2, le=200)
    average_diameters: float = q(2.0, "D", "mask-preserving average width", ge=0.0, le=100.0)
    phase_bins: int = q(40, "1", "phase bins per cycle (vibrated)", ge=2, le=10000)
    time_bin: float = q(1.0 / 840.0, "s", "time bin (free fall)", gt=0.0, le=10.0)
    smoothing: float = q(5e-3, "s", "top-hat width for a_b before timing", ge=0.0, le=1.0)
    takeoff_threshold: float = q(0.05, "g", "take-off where a_b drops below", ge=-10.0, le=10.0)
    landing_threshold: float = q(0.25, "g", "landing where a_b next rises above", ge=-10.0, le=10.0)
    transient_min_cycles: int = q(4, "1", "vibrated particles: drive cycles always dropped as transient",
                                  ge=0, le=100000)
    transient_tolerance: float = q(0.5, "D", "vibrated particles: the first periodic cycle is the first whose "
                                   "mean centre-of-mass height differs from the next cycle's by at most this",
                                   gt=0.0, le=100.0)


class DEM(_Section):
    """Particle simulation on LAMMPS (SPEC §9). Steel balls; see docs/dem.md.

    ``youngs_modulus`` defaults to a *softened* 20 GPa (steel: 193 GPa): it lengthens the
    Hertz contact time and so the time step, and docs/dem.md shows that the take-off,
    landing and passage-time observables change by less than the run-to-run spread.
    """

    youngs_modulus: float = q(20e9, "Pa", "Young's modulus of the balls (softened; steel 193e9)",
                              gt=1e3, le=1e13)
    poisson: float = q(0.29, "1", "Poisson ratio", ge=0.0, lt=0.5)
    density: float = q(STEEL_DENSITY, "kg/m^3", "ball material density", gt=1.0, le=1e5)
    restitution: float = q(0.9, "1", "ball-ball restitution", gt=0.0, le=1.0)
    friction: float = q(0.15, "1", "ball-ball friction", ge=0.0, le=10.0)
    wall_restitution: float = q(0.9, "1", "ball-wall restitution", gt=0.0, le=1.0)
    wall_friction: float = q(0.15, "1", "ball-wall friction", ge=0.0, le=10.0)
    collision_law: Literal["constant", "viscoelastic"] = Field(
        "constant", description="constant restitution, or viscoelastic damping (1-e ~ v^(1/5))",
        json_schema_extra={"unit": "choice"},
    )
    viscoelastic_speed: float = q(0.5, "m/s", "viscoelastic law: impact speed at which e = restitution "
                                  "(ball-ball) and wall_restitution (ball-wall)", gt=1e-4, le=100.0)
    glass_drag: float = q(0.0, "1/s", "optional front/back glass dissipation rate (0: off)", ge=0.0, le=1e6)
    timestep: float = q(0.0, "s", "DEM time step (0: automatic from the contact time)", ge=0.0, le=1e-2)
    steps_per_contact: float = q(20.0, "1", "automatic time step: Hertz contact time / this",
                                 ge=5.0, le=1000.0)
    impact_speed: float = q(0.0, "m/s", "speed the automatic time step resolves (0: from cell and drive)",
                            ge=0.0, le=1000.0)
    neighbor_skin: float = q(0.3, "D", "neighbour-list skin", gt=0.0, le=10.0)
    jitter_position: float = q(1e-3, "D", "rms random displacement of the initial positions", ge=0.0, le=0.05)
    jitter_velocity: float = q(1.0, "mm/s", "rms random initial velocity", ge=0.0, le=1000.0)
    seed: int = q(12345, "1", "master seed; repeat k uses a seed derived from it", ge=0, le=INT64_MAX)
    withdraw_accel: float = q(4.0, "g", "plunger withdrawal acceleration (free fall)", gt=0.0, le=1000.0)
    hold_time: float = q(0.01, "s", "free fall: plunger holds the packing before release (recorded, t < 0)",
                         ge=0.0, le=100.0)
    settle_time: float = q(0.15, "s", "vibrated: settling on the plate at rest before the drive starts",
                           ge=0.0, le=100.0)
    fall_time: float = q(0.15, "s", "free fall: time recorded after release", gt=0.0, le=100.0)
    cycles: int = q(12, "1", "vibrated: drive cycles simulated (analysis.transient_min_cycles of them dropped)",
                    ge=1, le=100000)
    frame_rate: float = q(840.0, "Hz", "camera frame rate of the output", gt=0.0, le=1e7)
    initial_state: str | None = Field(
        None, description="CSV of initial ball centres (x [mm], z [mm]); replaces the generated packing",
        json_schema_extra={"unit": "path"},
    )


class RunConfig(_Section):
    """A complete resolved configuration of one run (continuum or particles)."""

    scenario: Literal["freefall", "vibrated"] = "vibrated"
    bc: Literal["old", "new"] = "new"
    cell: Cell = Field(default_factory=Cell)
    material: Material = Field(default_factory=Material)
    wall: Wall = Field(default_factory=Wall)
    grid: GridSettings = Field(default_factory=GridSettings)
    solver: Solver = Field(default_factory=Solver)
    freefall: FreeFall = Field(default_factory=FreeFall)
    vibration: Vibration = Field(default_factory=Vibration)
    analysis: Analysis = Field(default_factory=Analysis)
    dem: DEM = Field(default_factory=DEM)

    @model_validator(mode="after")
    def _cross_fields(self) -> "RunConfig":
        for text in cross_field_problems(self):
            raise cross_field_error(text)
        return self

    def flat(self) -> dict[str, Any]:
        """Flattened ``{"section.key": value}`` (None dropped) for NetCDF attributes."""
        return flatten(self.model_dump(), drop_none=True)


def _g(x: float) -> str:
    return f"{x:.6g}"


def cross_field_problems(cfg: RunConfig) -> list[str]:
    """Checks across keys, each a one-line text naming both keys, their values and the rule
    (docs/inputs.md). Ordering of volume fractions; time-step bounds; for the vibrated
    scenario, rates that resolve the drive: ``MIN_SAMPLES_PER_CYCLE`` samples per cycle and
    top-hat windows ``MIN_SAMPLES_PER_WINDOW`` samples wide."""
    out: list[str] = []
    s, m = cfg.solver, cfg.material
    if not s.dt_min < s.dt_max:
        out.append(f"solver.dt_min = {_g(s.dt_min)} s must be < solver.dt_max = {_g(s.dt_max)} s")
    for key, v in (("material.jam_nu", m.jam_nu), ("material.nu_f", m.nu_f),
                   ("solver.nu_max", s.nu_max)):
        if not v < m.nu_c:
            out.append(f"{key} = {_g(v)} must be < material.nu_c = {_g(m.nu_c)}")
    for key, warn, fail in (("net", s.net_budget_warn, s.net_budget_fail),
                            ("fringe", s.fringe_budget_warn, s.fringe_budget_fail)):
        if not warn <= fail:
            out.append(f"solver.{key}_budget_warn = {_g(warn)} must be <= solver.{key}_budget_fail = "
                       f"{_g(fail)} (allowed: 0 to {_g(fail)})")
    if cfg.grid.x_boundary == "walls" and cfg.grid.nx < 2:
        out.append(f"grid.nx = {cfg.grid.nx} with grid.x_boundary = walls: allowed: nx >= 2")
    if not m.nu0 < m.nu_f:
        out.append(f"material.l0 = {_g(m.l0)} gives nu0 = {_g(m.nu0)}, which must be < "
                   f"material.nu_f = {_g(m.nu_f)} (raise material.l0)")
    if cfg.scenario == "vibrated":
        v, f = cfg.vibration, cfg.vibration.frequency
        if v.max_cycles < v.cycles:
            out.append(f"vibration.max_cycles = {v.max_cycles} must be >= vibration.cycles = {v.cycles} "
                       f"(allowed: {v.cycles} to 100000)")
        need = MIN_SAMPLES_PER_CYCLE * f
        for key, rate in (("vibration.sample_rate", v.sample_rate),
                          ("vibration.output_rate", v.output_rate), ("dem.frame_rate", cfg.dem.frame_rate)):
            if rate < need:
                out.append(f"{key} = {_g(rate)} Hz does not resolve vibration.frequency = {_g(f)} Hz: "
                           f"allowed: >= {_g(need)} Hz ({MIN_SAMPLES_PER_CYCLE} samples per cycle)")
        for key, width, rkey, rate in (
                ("vibration.smoothing", v.smoothing, "vibration.sample_rate", v.sample_rate),
                ("analysis.smoothing", cfg.analysis.smoothing, "vibration.output_rate", v.output_rate)):
            if 0.0 < width * rate < MIN_SAMPLES_PER_WINDOW:
                out.append(f"{key} = {_g(width)} s is narrower than {MIN_SAMPLES_PER_WINDOW} samples "
                           f"at {rkey} = {_g(rate)} Hz: allowed: 0 (off) or >= "
                           f"{_g(MIN_SAMPLES_PER_WINDOW / rate)} s")
    else:
        ff = cfg.freefall
        if ff.flux_line_depth >= cfg.cell.height:
            out.append(f"freefall.flux_line_depth = {_g(ff.flux_line_depth)} D must be < "
                       f"cell.height = {_g(cfg.cell.height)} D")
        if ff.output_rate * ff.fall_time < MIN_FALL_FRAMES:
            out.append(f"freefall.output_rate = {_g(ff.output_rate)} Hz gives fewer than "
                       f"{MIN_FALL_FRAMES} frames in freefall.fall_time = {_g(ff.fall_time)} s: "
                       f"allowed: >= {_g(MIN_FALL_FRAMES / ff.fall_time)} Hz")
    return out
