"""Build the labelled output dataset of a continuum run (SPEC §10 names, dims and units)."""

from __future__ import annotations

import numpy as np
import xarray as xr

from .. import __version__
from ..atomic import CF_CONVENTIONS, json_text
from ..config import RunConfig
from ..drive import drive_numbers
from ..observables import flight_events
from ..signal import second_difference_at
from ..units import variable_attrs

_CF = {"Conventions": CF_CONVENTIONS}

#: the resolved config is in ``config_json``; each value is also a global attribute
#: ``config__<section>__<key>`` (the dotted key with "__": CF names carry no dots)
CONFIG_ATTR_PREFIX = "config__"


def config_attr_name(key: str) -> str:
    """Global attribute of a dotted config key: ``vibration.gamma`` -> ``config__vibration__gamma``."""
    return CONFIG_ATTR_PREFIX + key.replace(".", "__")


def config_attrs(cfg: RunConfig) -> dict:
    """The flattened resolved config as global attributes (booleans as 0/1)."""
    return {config_attr_name(k): (int(v) if isinstance(v, bool) else v) for k, v in cfg.flat().items()}


def _var(dims, data, units, long_name, **extra):
    return (dims, np.asarray(data), variable_attrs(units, long_name, **extra))


def centre_intervals(x: np.ndarray) -> np.ndarray:
    """Interval averages over (t_{j-1}, t_j] -> averages over (t_{j-1}, t_{j+1}) centred on t_j."""
    out = x.copy()
    out[1:-1] = 0.5 * (x[1:-1] + x[2:])
    return out


_NET_LONG = {
    "empty_cell": "cells below rho_floor with zeroed closures (vacuum)",
    "inertia_floor": "faces whose inertia was raised to rho_floor (vacuum)",
    "rest_face": "interior z- and x-faces with no mass on either side set to rest (vacuum)",
    "order_fallback": "cells of second-order steps that kept (part of) the first-order result (contact switch in their column or row, limited density correction, or T below the floor)",
    "limiter": "positivity-limiter activations (cells)",
    "muscl_drop": "cells whose T MUSCL correction was dropped",
    "muscl_drop_u": "u-faces whose MUSCL correction was dropped (mass-flux Courant number > 1)",
    "muscl_drop_w": "w-faces whose x-MUSCL correction was dropped (mass-flux Courant number > 1)",
    "x_upwind_implicit": "u-, w-faces and T cells whose x-upwind advection was point-implicit (inflow Courant number > 1)",
    "limiter_dense": "positivity-limiter activations in cells with nu >= 0.01",
    "vacuum_speed": "faces between two cells below nu_vacuum whose speed was bounded (10 x max(fastest face with mass, sqrt(2 g H)))",
    "vacuum_T": "cells below nu_vacuum whose T was bounded (100 x max(hottest cell with mass, 2 g H))",
    "stress_bound": "cells whose shear viscosity was bounded so that the deviatoric stress mu |S| stays <= p + p_jam (realizability of the pressure tensor; material.stress_bound)",
    "cap": "dense-cap (nu <= solver.nu_max) activations (cells, summed over passes)",
    "negative_density": "round-off negative densities set to 0",
    "T_rhs_clip": "cells whose explicit T right-hand side was clipped to 0",
    "T_floor": "temperature-floor activations (cells)",
    "friction_cap": "wall faces where Coulomb friction stopped the slip",
}


def net_variables(rec, n: int) -> dict:
    """``<net>_count(time)`` (activations per frame interval) of every safety net, and the
    interval maxima ``nu_max``, ``limiter_nu_max``, ``muscl_nu_max`` (cell values)."""
    from ..continuum.solver import NET_GROUPS, NET_NAMES

    out = {f"{k}_count": _var(("time",), rec.nets[:n, j], "1", _NET_LONG[k] + " per frame interval",
                              net_group=NET_GROUPS[j]) for j, k in enumerate(NET_NAMES)}
    out["nu_max"] = _var(("time",), rec.series["nu_max"][:n], "1", "largest cell nu over the frame interval")
    out["limiter_nu_max"] = _var(("time",), rec.series["limiter_nu_max"][:n], "1",
                                 "densest cell the positivity limiter acted in over the frame interval (0: none)")
    out["muscl_nu_max"] = _var(("time",), rec.series["muscl_nu_max"][:n], "1",
                               "densest cell whose T MUSCL correction was dropped over the frame interval (0: none)")
    return out


def net_attributes(rec, n: int) -> dict:
    """Run totals of every safety net (``<net>_total``, summed over the Euler sub-steps of
    every step: attribute ``substeps_per_step``) and the run's largest cell nu."""
    from ..continuum.solver import NET_NAMES

    tot = rec.nets[:n].sum(axis=0)
    out = {f"{k}_total": int(tot[j]) for j, k in enumerate(NET_NAMES)}
    out["nu_max"] = float(rec.series["nu_max"][:n].max())
    out["limiter_nu_max"] = float(rec.series["limiter_nu_max"][:n].max())
    return out


def build_dataset(cfg: RunConfig, setup, solver, rec, times: np.ndarray, cost: dict) -> xr.Dataset:
    """Dataset of one continuum run: profiles, wall series, observables, resolved config."""
    t0 = cfg.cell.t0
    D = cfg.cell.diameter_mm
    g_mm = cfg.cell.g * 1e3
    n = rec.n
    t_s = (times[:n] - setup.t_zero) * t0
    z_mm = solver.grid.z_cells * D
    ser = {k: v[:n] for k, v in rec.series.items()}
    gd = {"g": cfg.cell.g, "diameter_mm": D}  # fixes the SI value of the reduced units
    for k in ("force_bottom", "force_top", "contact_bottom", "contact_top", "g_eff",
              "force_left", "force_right", "contact_left", "contact_right"):
        ser[k] = centre_intervals(ser[k])
    sign = setup.normal_sign
    a_b = ser["force_top"] if setup.reference_wall == "top" else ser["force_bottom"]
    # centre-of-mass check: (a_cm - g_eff,z) . n_z in g, in the solver's frame
    gz = ser["g_eff"]  # interval-averaged like the wall forces
    a_cm = second_difference_at(t_s, ser["z_cm"] * D) / g_mm  # centre-of-mass acceleration [g]
    a_b_cm = (a_cm - gz) * sign
    data = {
        "nu": _var(("time", "z"), rec.nu[:n], "1", "horizontally averaged volume fraction"),
        "w": _var(("time", "z"), rec.w[:n] * D / t0, "mm/s",
                  "horizontally averaged vertical velocity (mass weighted)"),
        "T": _var(("time", "z"), rec.T[:n], "g*D", "granular temperature (mass weighted)", **gd),
        "a_b": _var(("time",), a_b, "g", "reference wall force on the grains along its inward normal per unit mass",
                    **gd, reference_wall=("lid" if setup.reference_wall == "top" else "plate")),
        "a_b_cm": _var(("time",), a_b_cm, "g", "a_b from the centre-of-mass acceleration", **gd),
        "force_bottom": _var(("time",), ser["force_bottom"], "g",
                             "bottom wall force on the grains along +z per unit mass", **gd),
        "force_top": _var(("time",), ser["force_top"], "g",
                          "top wall force on the grains along -z per unit mass", **gd),
        "contact_bottom": _var(("time",), ser["contact_bottom"], "1",
                               "fraction of bottom wall columns in contact"),
        "contact_top": _var(("time",), ser["contact_top"], "1", "fraction of top wall columns in contact"),
        "mass": _var(("time",), ser["mass"], "1", "total mass relative to the start"),
        "z_cm": _var(("time",), ser["z_cm"] * D, "mm", "centre-of-mass height in the solver frame"),
        "g_eff": _var(("time",), gz, "g", "vertical body force per unit mass in the solver frame (frame-interval average)", **gd),
        **net_variables(rec, n),
        "floor_energy": _var(("time",), ser["floor_energy"], "m*g*D",
                             "cumulative energy added by the temperature floor"),
    }
    if solver.grid.x_walls:  # side walls (grid.x_boundary = "walls"): as the floor and lid
        data["force_left"] = _var(("time",), ser["force_left"], "g",
                                  "left side-wall force on the grains along +x per unit mass", **gd)
        data["force_right"] = _var(("time",), ser["force_right"], "g",
                                   "right side-wall force on the grains along -x per unit mass", **gd)
        data["contact_left"] = _var(("time",), ser["contact_left"], "1",
                                    "fraction of left side-wall rows in contact")
        data["contact_right"] = _var(("time",), ser["contact_right"], "1",
                                     "fraction of right side-wall rows in contact")
    flux_line_z = None
    if setup.flux_face is not None:
        M = ser["mass_above"]
        mass_total = solver.mass(setup.initial)
        n_per_mass = cfg.cell.n_balls / mass_total
        flux = -np.gradient(M, t_s) * n_per_mass
        data["flux"] = _var(("time",), flux, "1/s",
                            "number flux through the flux line, whole cell, downward positive")
        data["fraction_passed"] = _var(("time",), 1.0 - M / M[np.searchsorted(t_s, 0.0)],
                                       "1", "fraction of the mass that has crossed the flux line since t = 0")
        flux_line_z = setup.flux_face * solver.grid.dz * D
    else:
        data["flux"] = _var(("time",), np.zeros(n), "1/s", "number flux (no flux line in this scenario)")
    coords = {
        "time": ("time", t_s, {"units": "s", "long_name": "time" + (" since the gravity flip" if setup.name == "freefall" else " since the drive started"), "axis": "T"}),
        "z": ("z", z_mm, {"units": "mm", "long_name": f"height above the bottom wall ({setup.frame} frame)", "axis": "Z",
                          "positive": "up"}),
    }
    attrs = {**_CF, "title": f"granflow continuum run: {setup.name}, bc={cfg.bc}",
             "source": "continuum", "scenario": setup.name, "bc": cfg.bc, "frame": setup.frame,
             "granflow_version": __version__, "N": cfg.cell.n_balls,
             "grid": f"{cfg.grid.nx}x{cfg.grid.nz}", "e0": cfg.material.e0,
             "diameter_mm": D, "cell_width_mm": cfg.cell.width * D,
             "cell_height_mm": cfg.cell.height * D, "t0_s": t0,
             "steps": int(cost["steps"]), "retries": int(cost["retries"]),
             # the safety-net counts (<net>_count, <net>_total) sum the Euler sub-steps of each
             # step: a fraction of cell-steps is total / (steps x substeps_per_step x cells)
             "substeps_per_step": int(solver.substeps_per_step),
             "solver_wall_seconds": float(cost["solver_wall_seconds"]),
             "history": f"granflow {__version__}: continuum run ({setup.name}, bc={cfg.bc})",
             "config_json": json_text(cfg.model_dump(mode="json"), indent=None), **net_attributes(rec, n)}
    attrs.update(config_attrs(cfg))
    if flux_line_z is not None:
        attrs["flux_line_z"] = flux_line_z
    if setup.name == "vibrated":
        f = cfg.vibration.frequency
        attrs.update(gamma=cfg.vibration.gamma, frequency=f)
        dn = drive_numbers(cfg)
        attrs.update(waveform=dn["waveform"], shaking_parameter=dn["shaking_parameter"])
        coords["phase"] = ("time", np.mod(t_s * f, 1.0), {"units": "1", "long_name": "drive phase (0: plunger emerges)"})
        data["z_plate"] = _var(("time",), setup.drive.position(t_s), "mm", "plate (boundary) position, lab frame")
        data["a_plate"] = _var(("time",), setup.drive.acceleration(t_s) / g_mm, "g",
                               "processed plate acceleration (from the sampled position)", **gd)
        ev = flight_events(t_s, a_b, 1.0 / f, cfg.analysis.smoothing, cfg.analysis.takeoff_threshold,
                           cfg.analysis.landing_threshold)
        ncyc = int(round((t_s[-1] - t_s[0]) * f))  # cycles run (extended until periodic)
        to = np.full(ncyc, np.nan)
        la = np.full(ncyc, np.nan)
        for _, r in ev.iterrows():
            c = int(r["cycle"])
            if 0 <= c < ncyc:
                to[c], la[c] = r["takeoff_phase"], r["landing_phase"]
        coords["cycle"] = ("cycle", np.arange(ncyc), {"units": "1", "long_name": "drive cycle"})
        data["takeoff_phase"] = _var(("cycle",), to, "1", "take-off phase from a_b (hysteresis)")
        data["landing_phase"] = _var(("cycle",), la, "1", "landing phase from a_b, from the cycle start")
        # the cycle-to-cycle change, cycles used and period: attributes set by the runner
        # (scenarios.observers.Periodicity)
    return xr.Dataset(data, coords=coords, attrs=attrs)
