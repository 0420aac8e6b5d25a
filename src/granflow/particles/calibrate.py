"""``granflow calibrate``: the particles' dissipation, measured by experiments that are not
the compared observables (SPEC §9), written as continuum keys.

Two LAMMPS experiments with the DEM configuration's contact model (docs/calibrate.md):

* **Homogeneous cooling** of a periodic 2D gas (no gravity, no walls) at a few volume
  fractions nu. The translational granular temperature T(t) (per component, centre-of-mass
  velocity removed) follows Haff's law with the continuum's own energy sink (SPEC §3),
  dT/dt = -gamma/rho = -4 G T^(3/2) (1 - e^2) / (sqrt(pi) sigma), G = nu g(nu) with the
  Torquato g of ``granflow.continuum.closures``: 1/sqrt(T) is linear in t with slope
  2 G (1 - e^2) / (sqrt(pi) sigma), which gives e_eff. The fit is done in temperature
  windows (a factor ``window_ratio`` each), which gives e_eff(T), and 1 - e_eff =
  (1 - e0) (T/T0)^x gives ``material.e0`` and ``material.e_exponent``.
  Clustering: the box is sized below the linear shear-instability length L_c (at the
  configured restitution, ``box_fraction`` L_c) and every sample is checked for
  homogeneity (velocity and density structure factors of the longest modes); the fit uses
  only the samples before the first inhomogeneous one.
* **Single-ball impacts** on a flat granular wall (the ball-wall model of the plate) at
  several normal speeds: e_w = v_out / v_in, written as ``wall.e_w`` at the speed of a ball
  with kinetic energy m g D T0 (``wall_reference_speed``).

Lengths in metres, times in seconds, temperatures in m^2/s^2 inside; T in g D (the
continuum's unit) in the results.
"""

from __future__ import annotations

import contextlib
import math
import os
import time as _time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..config import RunConfig
from ..continuum.closures import g_at_freezing, radial_distribution
from ..errors import GranflowError, SolverError
from .contact import ContactModel, contact_time
from .engine import new_instance
from .geometry import Cell


#: the checked-in overlay of the default (steel) DEM and its record (steel.json): docs/calibrate.md
DEFAULT_OVERLAY = Path(__file__).resolve().parents[1] / "presets" / "calibrated" / "steel.toml"

MONITOR_SAMPLES = 5  # the homogeneity monitor averages this many samples


@contextlib.contextmanager
def _lammps(what: str):
    """A fresh LAMMPS instance, closed at the end; an engine failure becomes a one-line
    ``SolverError`` naming ``what`` (granflow's own errors pass through)."""
    lmp = new_instance()
    try:
        yield lmp
    except GranflowError:
        raise
    except Exception as exc:
        raise SolverError(f"LAMMPS {what} failed: {str(exc).strip().splitlines()[0]}") from None
    finally:
        lmp.close()


# --------------------------------------------------------------------------- the plan
@dataclass(frozen=True)
class Plan:
    """What calibrate runs. Temperatures in units of g D (the continuum's unit)."""

    volume_fractions: tuple[float, ...] = (0.05, 0.1, 0.2)
    T_start: float = 8.0  # g D: start of every cooling run
    T_end: float = 0.2  # g D: runs stop here (two windows: 3.2 -> 0.8 -> 0.2)
    window_ratio: float = 4.0  # T drops by this factor in one fit window
    T_fit: float = 3.2  # g D: the first window starts here (0.4 T_start: spins and the
    # velocity distribution settle in the ~0.6 Haff times before; they start at zero)
    box_fraction: float = 0.6  # box side / L_c(restitution); L_c: linear shear instability
    min_balls: int = 40
    max_balls: int = 600
    atoms_per_run: int = 1000  # replicas per LAMMPS instance ~ this / balls per gas (cooling_runs)
    min_replicas: int = 2
    max_replicas: int = 32
    max_steps: int = 20_000_000
    equilibrate_collisions: float = 3.0  # elastic, frictionless collisions per ball first
    samples_per_window: int = 40
    homogeneity_limit: float = 8.0  # running mean of S_v, S_rho (max over the 4 longest modes;
    # ~2 in a uniform gas, ~3 near L_c; O(N) for a shear band or a cluster). 4 dropped a
    # quarter of the replicas by fluctuation, and selectively (docs/calibrate.md)
    wall_speeds: tuple[float, ...] = (0.05, 0.1, 0.2, 0.5, 1.0, 2.0)  # m/s
    steps_per_contact: float | None = None  # None: the config's dem.steps_per_contact
    target_se: float = 0.003  # batches are added until SE(e) per volume fraction is below
    min_batches: int = 2
    max_batches: int = 8

    @classmethod
    def quick(cls) -> "Plan":
        """A smoke run (CI, --quick): two fractions, two seeds, one window, three speeds."""
        return cls(volume_fractions=(0.1, 0.2), atoms_per_run=500, T_end=0.8, target_se=0.01,
                   min_batches=1, max_batches=2, wall_speeds=(0.1, 0.5, 2.0))


# --------------------------------------------------------------------------- results
@dataclass
class CoolingRun:
    """One homogeneous-cooling run: samples and the homogeneity monitor."""

    nu: float
    seed: int
    n_balls: int
    box: float  # m, side of the periodic square
    box_over_lc: float  # box side / L_c at the configured restitution
    time: np.ndarray  # s
    T: np.ndarray  # m^2/s^2, translational, per component
    T_rot: np.ndarray  # m^2/s^2, rotational energy per ball / mass (0 without friction)
    S_v: np.ndarray  # max over the longest modes of the velocity structure factor
    S_rho: np.ndarray  # same for the density
    homogeneous_until: float  # s, last sample before the monitor tripped (inf: never)
    steps: int
    dt: float
    wall_seconds: float


@dataclass
class WindowFit:
    """The Haff fit in one temperature window of one run."""

    nu: float
    seed: int
    T_hi: float  # g D
    T_lo: float  # g D
    T_mid: float  # g D, geometric mean
    t_start: float  # s
    t_end: float  # s
    samples: int
    slope: float  # d(1/sqrt T)/dt [s/m / s]
    slope_se: float
    e: float
    e_se: float
    cut_by_monitor: bool


@dataclass
class Calibration:
    """What calibrate measured and the continuum keys it gives."""

    e0: float
    e0_se: float
    e_exponent: float
    e_exponent_se: float
    e_exponent_raw: float  # before clipping to the continuum's range [0, 2]
    T0: float  # g D
    e_w: float
    e_w_se: float
    wall_speed: float  # m/s, speed at which e_w is taken
    per_fraction: dict  # nu -> (mean e over windows and seeds, SE, n)
    windows: list[WindowFit]
    wall: list[tuple[float, float, float]]  # (speed m/s, e_w, e_w at twice the steps per contact)
    runs: list[dict]  # per cooling run: nu, seed, N, box/L_c, homogeneous_until, steps, seconds
    source: dict  # the DEM values used (restitution, friction, law, ...)
    wall_seconds: float
    notes: list[str] = field(default_factory=list)

    def overrides(self) -> dict[str, float]:
        """The continuum keys (dotted) this calibration sets."""
        return {"material.e0": round(self.e0, 4), "material.e_exponent": round(self.e_exponent, 4),
                "material.T0": self.T0, "wall.e_w": round(self.e_w, 4)}


# --------------------------------------------------------------------------- physics
def enskog_g(nu: float, cfg: RunConfig) -> float:
    """The continuum's contact value g(nu) (Torquato, SPEC §3) with the config's nu_f, nu_c."""
    m = cfg.material
    return float(radial_distribution(nu, m.nu_f, m.nu_c, g_at_freezing(m.nu_f)))


def haff_slope_to_e(slope: float, nu: float, g: float, sigma: float) -> float:
    """e from d(1/sqrt T)/dt = 2 nu g (1 - e^2) / (sqrt(pi) sigma) (continuum gamma)."""
    one_minus_e2 = slope * math.sqrt(math.pi) * sigma / (2.0 * nu * g)
    if one_minus_e2 >= 1.0:
        return 0.0
    return math.sqrt(1.0 - one_minus_e2)


def shear_instability_length(nu: float, e: float, g: float, sigma: float) -> float:
    """L_c [m] of the homogeneous cooling state: the shear mode grows for k < k_c with
    k_c^2 = zeta rho / (2 mu), mu the continuum's shear viscosity (SPEC §3 closures)."""
    G = nu * g
    bracket = 1.0 / G + 2.0 + (1.0 + 8.0 / math.pi) * G
    kc2 = 16.0 * G * (1.0 - e * e) / (math.pi * sigma**2 * bracket)
    return math.inf if kc2 <= 0 else 2.0 * math.pi / math.sqrt(kc2)


def collision_rate(nu: float, g: float, T: float, sigma: float) -> float:
    """Enskog collision frequency per ball [1/s] of 2D disks: 8 nu g sqrt(pi T) / (pi sigma)."""
    return 8.0 * nu * g * math.sqrt(math.pi * T) / (math.pi * sigma)


def _random_disks(n: int, box: float, d: float, rng: np.random.Generator) -> np.ndarray:
    """n non-overlapping disk centres in a periodic square (random sequential addition)."""
    pts = np.empty((n, 2))
    k = 0
    tries = 0
    while k < n:
        tries += 1
        if tries > 200 * n:
            raise GranflowError(f"cannot place {n} disks in a {box / d:.3g} D box")
        p = rng.uniform(0.0, box, 2)
        if k:
            dv = pts[:k] - p
            dv -= box * np.round(dv / box)
            if np.min(np.einsum("ij,ij->i", dv, dv)) < (1.0 + 1e-3) ** 2 * d * d:
                continue
        pts[k] = p
        k += 1
    return pts


def dem_timestep(cfg: RunConfig) -> float:
    """The time step [s] the DEM run of ``cfg`` uses (its scenario, cell and drive)."""
    from .protocols import prepare

    return prepare(cfg).info.dt


def _structure_factors(x: np.ndarray, v: np.ndarray, box: float) -> tuple[float, float]:
    """max over the four longest modes k of |sum v e^{ikx}|^2 / sum |v|^2 and |sum e^{ikx}|^2 / N.

    Both are ~1 in a homogeneous gas (uncorrelated balls); a growing shear mode or cluster
    makes them O(N).
    """
    kk = 2.0 * math.pi / box * np.array([[1, 0], [0, 1], [1, 1], [1, -1]], float)
    phase = np.exp(1j * (x @ kk.T))  # (N, 4)
    sv = np.abs(v.T @ phase) ** 2  # (2, 4)
    s_v = float(np.max(sv.sum(axis=0)) / np.sum(v * v))
    s_rho = float(np.max(np.abs(phase.sum(axis=0)) ** 2) / len(x))
    return s_v, s_rho


# --------------------------------------------------------------------------- LAMMPS runs
def _state(lmp, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions, velocities [SI] and spins (z) of the n balls, ordered by id."""
    nlocal = int(lmp.extract_global("nlocal"))  # the arrays may include ghost atoms
    ids = np.array(lmp.numpy.extract_atom("id")[:nlocal])
    if nlocal != n:
        raise SolverError(f"calibrate: {n - nlocal} ball(s) lost")
    order = np.argsort(ids)
    x = np.array(lmp.numpy.extract_atom("x")[:nlocal][order, :2])
    v = np.array(lmp.numpy.extract_atom("v")[:nlocal][order, :2])
    w = np.array(lmp.numpy.extract_atom("omega")[:nlocal][order, 2])
    return x, v, w


def _set_velocities(lmp, v: np.ndarray) -> None:
    lmp.commands_string("\n".join(f"set atom {i} vx {a:.17g} vy {b:.17g} omega 0 0 0"
                                  for i, (a, b) in enumerate(v, 1)))


def _thermalise(v: np.ndarray, T: float, k: int) -> np.ndarray:
    """v of one replica with its mean removed, scaled to temperature T (2N - 2 dof)."""
    v = v - v.mean(axis=0)
    return v * math.sqrt(T * (k - 1) / (0.5 * np.sum(v * v)))


def cooling_runs(cfg: RunConfig, nu: float, seed: int, plan: Plan) -> list[CoolingRun]:
    """Homogeneous-cooling runs of the DEM's ball-ball contact model: about
    ``plan.atoms_per_run`` / N replicas of N balls each (N from the box size).

    The replicas share one LAMMPS instance and one periodic box but never interact (one
    atom type each, ``neigh_modify exclude type`` between types): independent gases at the
    cost of one run's per-step overhead. SI inside.
    """
    cell = Cell.from_config(cfg)
    contact = ContactModel.from_config(cfg)
    d, m = cell.diameter, cell.mass
    gD = cell.g * d
    g = enskog_g(nu, cfg)
    lc = shear_instability_length(nu, cfg.dem.restitution, g, d)
    n_density = 4.0 * nu / (math.pi * d * d)  # balls per m^2
    k = int(round(n_density * (plan.box_fraction * lc) ** 2)) if math.isfinite(lc) else plan.max_balls
    k = int(min(max(k, plan.min_balls), plan.max_balls))
    box = math.sqrt(k / n_density)
    R = int(min(max(round(plan.atoms_per_run / k), plan.min_replicas), plan.max_replicas))
    rng = np.random.default_rng(np.random.SeedSequence([seed, int(round(nu * 1e6))]))
    xy = np.concatenate([_random_disks(k, box, d, rng) for _ in range(R)])
    n = k * R
    T_s, T_e = plan.T_start * gD, plan.T_end * gD
    v_top = 4.0 * math.sqrt(2.0 * T_s)  # fast relative normal speed in the Maxwellian tail
    dt = min(dem_timestep(cfg), contact_time(contact.e_star, m / 2, cell.radius / 2, v_top)
             / (plan.steps_per_contact or cfg.dem.steps_per_contact))

    elastic = ContactModel(contact.youngs_modulus, contact.poisson, 1.0, 0.0, 1.0, 0.0)
    t_wall = 0.0
    steps = 0
    part = [slice(r * k, (r + 1) * k) for r in range(R)]
    with _lammps("cooling run") as lmp:
        lines = ["units si", "dimension 2", "atom_style sphere", "boundary p p p",
                 "comm_modify vel yes", "atom_modify sort 0 0.0",
                 f"region box block 0 {box:.17g} 0 {box:.17g} {-d:.17g} {d:.17g} units box",
                 f"create_box {R} box"]
        for i, (x, y) in enumerate(xy):
            lines.append(f"create_atoms {i // k + 1} single {x:.17g} {y:.17g} 0 units box")
        lines += [f"set group all diameter {d:.17g}", f"set group all mass {m:.17g}",
                  "pair_style granular", f"pair_coeff * * {elastic.ball_ball}",
                  f"neighbor {cfg.dem.neighbor_skin * d:.17g} bin",
                  "neigh_modify delay 0 every 1 check yes"]
        lines += [f"neigh_modify exclude type {i} {j}" for i in range(1, R + 1) for j in range(i + 1, R + 1)]
        lines += ["fix integrate all nve/sphere", "fix flat all enforce2d",
                  f"timestep {dt:.17g}", "thermo 0"]
        lmp.commands_string("\n".join(lines))
        v0 = rng.normal(0.0, math.sqrt(T_s), (n, 2))
        _set_velocities(lmp, np.concatenate([_thermalise(v0[p], T_s, k) for p in part]))
        # 1. elastic, frictionless equilibration: the structure of a hot uniform gas
        n_eq = int(math.ceil(plan.equilibrate_collisions / collision_rate(nu, g, T_s, d) / dt))
        t0 = _time.perf_counter()
        lmp.command(f"run {n_eq}")
        t_wall += _time.perf_counter() - t0
        steps += n_eq
        _, v, _ = _state(lmp, n)
        _set_velocities(lmp, np.concatenate([_thermalise(v[p], T_s, k) for p in part]))
        # 2. the DEM's own contacts: cooling from T_s
        lmp.command(f"pair_coeff * * {contact.ball_ball}")
        rate = collision_rate(nu, g, T_s, d)
        e_guess = min(cfg.dem.restitution, 0.95)
        tau = 4.0 / (rate * (1.0 - e_guess**2))  # Haff time 2/zeta at the start
        chunk_t = tau * (math.sqrt(plan.window_ratio) - 1.0) / plan.samples_per_window
        times: list[float] = []
        rec = [dict(T=[], Tr=[], sv=[], sr=[], until=math.inf) for _ in range(R)]
        t = 0.0
        inertia = 0.4 * m * cell.radius**2
        first = True
        while True:
            x, v, w = _state(lmp, n)
            times.append(t)
            for p, q in zip(part, rec):
                vv = v[p] - v[p].mean(axis=0)
                q["T"].append(0.5 * np.sum(vv * vv) / (k - 1))
                q["Tr"].append(0.5 * inertia * np.sum(w[p] ** 2) / (k * m))
                s_v, s_rho = _structure_factors(x[p], vv, box)
                q["sv"].append(s_v)
                q["sr"].append(s_rho)
                if q["until"] == math.inf and len(times) > MONITOR_SAMPLES:
                    lim, m_ = plan.homogeneity_limit, MONITOR_SAMPLES
                    if np.mean(q["sv"][-m_:]) > lim or np.mean(q["sr"][-m_:]) > lim:
                        q["until"] = times[-m_ - 1]
            if all(q["T"][-1] <= T_e or q["until"] < math.inf for q in rec) or steps > plan.max_steps:
                break
            T = float(np.median([q["T"][-1] for q in rec]))
            # the interval grows with the Haff time: T ~ (1+t/tau)^-2 -> tau_local ~ 1/sqrt T
            nk = max(1, int(round(chunk_t * math.sqrt(T_s / T) / dt)))
            t0 = _time.perf_counter()
            lmp.command(f"run {nk} pre {'yes' if first else 'no'} post no")
            first = False
            t_wall += _time.perf_counter() - t0
            steps += nk
            t += nk * dt
    tt = np.array(times)
    return [CoolingRun(nu, seed * 1000 + r, k, box, box / lc, tt, np.array(q["T"]), np.array(q["Tr"]),
                       np.array(q["sv"]), np.array(q["sr"]), q["until"], steps, dt, t_wall / R)
            for r, q in enumerate(rec)]


def fit_windows(run: CoolingRun, cfg: RunConfig, plan: Plan) -> list[WindowFit]:
    """Haff fits of 1/sqrt(T) against t in windows of T ratio ``window_ratio``."""
    d = cfg.cell.diameter_mm * 1e-3
    gD = cfg.cell.g * d
    g = enskog_g(run.nu, cfg)
    ok = run.time <= run.homogeneous_until
    t, T = run.time[ok], run.T[ok]
    hi = min(plan.T_fit, plan.T_start) * gD
    fits = []
    while True:
        lo = hi / plan.window_ratio
        if lo < plan.T_end * gD * (1 - 1e-9):
            break
        sel = (T <= hi) & (T >= lo)
        i = np.nonzero(sel)[0]
        complete = len(i) and i[-1] + 1 < len(T)  # the window's end was reached
        if len(i) < 6:
            break
        y = 1.0 / np.sqrt(T[i])
        A = np.vstack([t[i], np.ones(len(i))]).T
        coef, *_ = np.linalg.lstsq(A, y, rcond=None)
        resid = y - A @ coef
        # successive samples are correlated; the seeds' scatter is the honest error bar
        cov = np.linalg.inv(A.T @ A) * (resid @ resid) / max(len(i) - 2, 1)
        s, s_se = float(coef[0]), float(math.sqrt(cov[0, 0]))
        e = haff_slope_to_e(s, run.nu, g, d)
        de = s_se * math.sqrt(math.pi) * d / (2 * run.nu * g) / (2 * max(e, 1e-9))
        fits.append(WindowFit(run.nu, run.seed, hi / gD, lo / gD, math.sqrt(hi * lo) / gD,
                              float(t[i[0]]), float(t[i[-1]]), len(i), s, s_se, e, de,
                              cut_by_monitor=bool(not complete and run.homogeneous_until < math.inf)))
        if not complete:
            break
        hi = lo
    return fits


def wall_impact(cfg: RunConfig, speed: float, steps_per_contact: float | None = None) -> float:
    """e_w of one ball hitting the flat granular wall (the plate's ball-wall model) normally
    at ``speed`` [m/s], no gravity: rebound speed / impact speed."""
    cell = Cell.from_config(cfg)
    contact = ContactModel.from_config(cfg)
    d, r = cell.diameter, cell.radius
    spc = steps_per_contact or cfg.dem.steps_per_contact
    tc = contact_time(contact.e_star, cell.mass, r, speed)
    dt = tc / spc
    gap = 0.01 * d
    with _lammps("wall impact") as lmp:
        lmp.commands_string("\n".join([
            "units si", "dimension 2", "atom_style sphere", "boundary f f p",
            "comm_modify vel yes",
            f"region box block {-d:.17g} {d:.17g} {-d:.17g} {2 * d:.17g} {-d:.17g} {d:.17g} units box",
            "create_box 1 box",
            f"create_atoms 1 single 0 {r + gap:.17g} 0 units box",
            f"set type 1 diameter {d:.17g}", f"set type 1 mass {cell.mass:.17g}",
            f"set atom 1 vx 0 vy {-speed:.17g}",
            "pair_style granular", f"pair_coeff * * {contact.ball_ball}",
            "fix integrate all nve/sphere",
            f"fix plate all wall/gran granular {contact.ball_wall} yplane 0 NULL",
            "fix flat all enforce2d", f"timestep {dt:.17g}", "thermo 0",
        ]))
        n = int(math.ceil((gap / speed + 3.0 * tc) / dt))
        lmp.command(f"run {n}")
        _, v, _ = _state(lmp, 1)
        y = float(lmp.numpy.extract_atom("x")[0, 1])
    if y <= r:
        raise SolverError(f"wall impact at {speed} m/s: the ball is still in contact after 3 t_c")
    return float(v[0, 1]) / speed


# --------------------------------------------------------------------------- reduction
def power_law_fit(T: np.ndarray, e: np.ndarray, T0: float) -> tuple[float, float, float, float]:
    """(e0, SE, x, SE) of ln(1 - e) = ln(1 - e0) + x ln(T/T0), least squares over windows."""
    y = np.log(1.0 - np.asarray(e))
    X = np.log(np.asarray(T) / T0)
    if len(set(np.round(X, 9))) < 2:  # one temperature: no exponent
        m = float(np.mean(y))
        se = float(np.std(y, ddof=1) / math.sqrt(len(y))) if len(y) > 1 else math.nan
        return 1.0 - math.exp(m), math.exp(m) * se, 0.0, math.nan
    A = np.vstack([np.ones_like(X), X]).T
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = y - A @ coef
    cov = np.linalg.inv(A.T @ A) * (resid @ resid) / max(len(y) - 2, 1)
    e0 = 1.0 - math.exp(coef[0])
    return e0, math.exp(coef[0]) * math.sqrt(cov[0, 0]), float(coef[1]), float(math.sqrt(cov[1, 1]))


def wall_reference_speed(cfg: RunConfig) -> float:
    """Speed [m/s] of a ball with kinetic energy m g D T0 (T0 = material.T0): sqrt(2 g D T0)."""
    return math.sqrt(2.0 * cfg.cell.g * cfg.cell.diameter_mm * 1e-3 * cfg.material.T0)


def _cooling_task(cfg_json: str, nu: float, seed: int, plan_d: dict):
    cfg = RunConfig.model_validate_json(cfg_json)
    plan = Plan(**plan_d)
    return [(run, fit_windows(run, cfg, plan)) for run in cooling_runs(cfg, nu, seed, plan)]


def _wall_task(cfg_json: str, speed: float, spc):
    cfg = RunConfig.model_validate_json(cfg_json)
    spc = spc or cfg.dem.steps_per_contact
    # the resolution error: the same impact at twice the steps per contact
    return wall_impact(cfg, speed, spc), wall_impact(cfg, speed, 2 * spc)


def _se(x) -> float:
    x = np.asarray(x, float)
    return float(np.std(x, ddof=1) / math.sqrt(len(x))) if len(x) > 1 else math.nan


def calibrate(cfg: RunConfig, plan: Plan | None = None, workers: int | None = None,
              progress: bool = True) -> Calibration:
    """Run the cooling and wall experiments of ``plan`` for the DEM of ``cfg``.

    Cooling runs come in batches (one LAMMPS instance of replica gases per volume fraction,
    see :func:`cooling_runs`); batches are added until the standard error of e over the windows of every
    volume fraction is at most ``plan.target_se`` (at least ``min_batches``, at most
    ``max_batches``).
    """
    from ..pool import pool_map
    from ..progress import progress_bar

    plan = plan or Plan()
    t_start = _time.perf_counter()
    new_instance().close()  # a missing LAMMPS fails here, once
    cfg_json = cfg.model_dump_json()
    plan_d = asdict(plan)
    workers = max(1, workers or os.cpu_count() or 1)
    results: list[tuple[CoolingRun, list[WindowFit]]] = []
    notes: list[str] = []
    batch = 0
    with progress_bar("calibrate: cooling batches", unit="batches", enabled=progress) as bar:
        while batch < plan.max_batches:
            n_new = max(plan.min_batches - batch, 1) if batch < plan.min_batches else 1
            seeds = [cfg.dem.seed + batch + j for j in range(n_new)]
            tasks = [(cfg_json, nu, sd, plan_d) for sd in seeds for nu in plan.volume_fractions]
            out = pool_map(_cooling_task, tasks, min(workers, len(tasks)), start_method="spawn")
            results += [rf for b in out for rf in b]
            batch += n_new
            bar(batch, plan.max_batches)
            ses = [_se([w.e for _, f in results for w in f if w.nu == nu]) for nu in plan.volume_fractions]
            if batch >= plan.min_batches and all(np.isfinite(ses)) and max(ses) <= plan.target_se:
                break
        else:
            notes.append(f"stopped at max_batches = {plan.max_batches} before the standard error "
                         f"reached {plan.target_se}")
    walls = pool_map(_wall_task, [(cfg_json, v, plan.steps_per_contact) for v in plan.wall_speeds], 1)

    windows = [w for _, fits in results for w in fits]
    if not windows:
        raise SolverError("calibrate: no cooling run gave a fit window (all inhomogeneous at once?)")
    cut = sum(w.cut_by_monitor for w in windows)
    lost = sum(1 for _, f in results if not f)
    if cut or lost:
        notes.append(f"homogeneity monitor: {cut} of {len(windows)} fit windows cut short, "
                     f"{lost} of {len(results)} runs without a window")
    T0 = cfg.material.T0
    e0, e0_se, x, x_se = power_law_fit(np.array([w.T_mid for w in windows]),
                                       np.array([w.e for w in windows]), T0)
    if not np.isfinite(x_se):
        notes.append("one temperature window only: e_exponent not measured, written as 0")
    x_clipped = min(max(x, 0.0), 2.0)
    if x_clipped != x:
        notes.append(f"e_exponent {x:.4f} +- {x_se:.4f} is outside the continuum's range [0, 2]: "
                     f"written as {x_clipped:g}")
    per_fraction = {}
    for nu in plan.volume_fractions:
        es = [w.e for w in windows if w.nu == nu]
        if es:
            per_fraction[nu] = (float(np.mean(es)), _se(es), len(es))
    # e_w at the reference speed: ln(1 - e_w) interpolated linearly in ln v
    v_ref = wall_reference_speed(cfg)
    sp = np.array(plan.wall_speeds)
    ew = np.array([a for a, _ in walls])
    ew2 = np.array([b for _, b in walls])

    def at_ref(e):
        if np.all(e >= 1.0):
            return 1.0
        yy = np.log(np.clip(1.0 - e, 1e-12, None))
        return float(1.0 - math.exp(np.interp(math.log(v_ref), np.log(sp), yy)))

    e_w = at_ref(ew)
    e_w_se = abs(e_w - at_ref(ew2))  # time-step (resolution) error
    runs = [{"nu": r.nu, "seed": r.seed, "n_balls": r.n_balls,
             "box_D": r.box / (cfg.cell.diameter_mm * 1e-3), "box_over_Lc": r.box_over_lc,
             "homogeneous_until_s": r.homogeneous_until,
             "T_final_gD": float(r.T[-1] / (cfg.cell.g * cfg.cell.diameter_mm * 1e-3)),
             "max_S_v": float(r.S_v.max()), "max_S_rho": float(r.S_rho.max()),
             "T_rot_over_T_final": float(r.T_rot[-1] / r.T[-1]),
             "steps": r.steps, "lammps_seconds": r.wall_seconds} for r, _ in results]
    sigma = cfg.cell.diameter_mm * 1e-3
    for row in runs:  # the box against L_c at the *measured* e_eff of its volume fraction
        e_m = per_fraction.get(row["nu"], (cfg.dem.restitution,))[0]
        row["box_over_Lc_measured"] = row["box_D"] * sigma / shear_instability_length(
            row["nu"], e_m, enskog_g(row["nu"], cfg), sigma)
    d = cfg.dem
    source = {"restitution": d.restitution, "friction": d.friction, "wall_restitution": d.wall_restitution,
              "wall_friction": d.wall_friction, "collision_law": d.collision_law,
              "viscoelastic_speed": d.viscoelastic_speed, "youngs_modulus": d.youngs_modulus,
              "poisson": d.poisson}
    return Calibration(e0, e0_se, x_clipped, x_se, x, T0, e_w, e_w_se, v_ref, per_fraction, windows,
                       [(float(v), float(a), float(b)) for v, (a, b) in zip(plan.wall_speeds, walls)],
                       runs, source, _time.perf_counter() - t_start, notes)


# --------------------------------------------------------------------------- the overlay
def overlay_text(cal: Calibration, base: str) -> str:
    """The TOML overlay: ``base = ...`` plus the calibrated continuum keys; the measurement
    and its uncertainty as comments (the config loader accepts no unknown keys)."""
    o = cal.overrides()
    src = ", ".join(f"{k} = {v}" for k, v in cal.source.items())
    lines = [
        "# granflow calibrate: the DEM's dissipation as continuum keys (docs/calibrate.md).",
        "# Measured by homogeneous cooling (Haff fit with the continuum's gamma) and single-ball",
        "# wall impacts, not fitted to any compared observable.",
        f"# DEM: {src}",
        f"# e_eff(T) = 1 - (1 - e0) (T/T0)^x over {len(cal.windows)} fit windows:",
        f"#   e0 = {cal.e0:.4f} +- {cal.e0_se:.4f} (SE) at T0 = {cal.T0:g} g D",
        f"#   x  = {cal.e_exponent_raw:.4f} +- {cal.e_exponent_se:.4f} (SE)",
    ]
    for nu, (m, se, n) in cal.per_fraction.items():
        lines.append(f"#   nu = {nu:g}: e_eff = {m:.4f} +- {se:.4f} (SE over {n} windows)")
    lines.append(f"# e_w at {cal.wall_speed:.3g} m/s = {cal.e_w:.4f} +- {cal.e_w_se:.4f} "
                 f"(time-step error); per speed [m/s: e_w]:")
    lines.append("#   " + ", ".join(f"{v:g}: {a:.4f}" for v, a, _ in cal.wall))
    for n in cal.notes:
        lines.append(f"# note: {n}")
    sets = " ".join(f"--set {k}={v}" for k, v in o.items())
    lines += [f"# use: granflow run THIS.toml, or granflow run {base} {sets}",
              f'base = "{base}"', "", "[material]",
              f"e0 = {o['material.e0']}", f"e_exponent = {o['material.e_exponent']}",
              f"T0 = {o['material.T0']}", "", "[wall]", f"e_w = {o['wall.e_w']}", ""]
    return "\n".join(lines)


def write_overlay(cal: Calibration, path, base: str = "vibrated"):
    """Write :func:`overlay_text` atomically; returns the path."""
    from ..atomic import write_text

    return write_text(path, overlay_text(cal, base))


def write_record(cal: Calibration, path, dem_cfg: RunConfig | None = None):
    """Every window and run of ``cal`` as JSON (beside the overlay), atomically; with ``dem_cfg``
    also its :func:`calibration_key` (``dem_key``) and the values it hashes (``dem_key_fields``)."""
    import json

    from ..atomic import write_text

    def clean(o):
        if isinstance(o, float) and not math.isfinite(o):
            return str(o)
        if isinstance(o, dict):
            return {str(k): clean(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [clean(v) for v in o]
        return o

    data = {k: v for k, v in asdict(cal).items()}
    data["overrides"] = cal.overrides()
    if dem_cfg is not None:
        data["dem_key"] = calibration_key(dem_cfg)
        data["dem_key_fields"] = calibration_fields(dem_cfg)
    return write_text(path, json.dumps(clean(data), indent=1))


# --------------------------------------------------------------------------- which DEM it fits
#: the DEM keys a calibration depends on: the contact physics, the time-step rule, the ball size,
#: g and the continuum's g(nu) and T0 used by the fit. Not in it: the drive (Gamma), the number
#: of balls, the run length, the seed, the analysis (docs/calibrate.md, "Which DEM an overlay fits").
KEY_FIELDS = {"dem": ("youngs_modulus", "poisson", "density", "restitution", "friction", "wall_restitution",
                      "wall_friction", "collision_law", "viscoelastic_speed", "glass_drag", "steps_per_contact"),
              "cell": ("diameter_mm", "g"), "material": ("nu_f", "nu_c", "T0")}


def calibration_fields(cfg: RunConfig) -> dict:
    """The values of :data:`KEY_FIELDS` in ``cfg`` (dotted key -> value)."""
    return {f"{sec}.{k}": getattr(getattr(cfg, sec), k) for sec, ks in KEY_FIELDS.items() for k in ks}


def calibration_key(cfg: RunConfig) -> str:
    """16-character hash of :func:`calibration_fields`: an overlay fits a DEM config with the same key."""
    from ..hashing import config_hash

    return config_hash(calibration_fields(cfg), length=16)


@dataclass(frozen=True)
class Overlay:
    """A calibration overlay checked against the DEM config in use (``check_overlay``)."""

    path: str
    available: bool
    overrides: dict  # dotted continuum keys (empty if not available)
    message: str  # why it is not available, or what it is
    key: str | None  # the DEM config's calibration key
    recorded_key: str | None  # the key in the overlay's record


def read_overlay(path) -> dict:
    """The dotted continuum keys of an overlay TOML (``material.*``, ``wall.*``; ``base`` dropped)."""
    import tomllib
    from pathlib import Path

    data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    out = {}
    for sec in ("material", "wall"):
        for k, v in (data.get(sec) or {}).items():
            out[f"{sec}.{k}"] = v
    return out


def check_overlay(path, dem_cfg: RunConfig) -> Overlay:
    """Whether the overlay at ``path`` (with its record ``path.with_suffix('.json')``) was measured
    on a DEM config with the same :func:`calibration_key` as ``dem_cfg``. Never raises for a
    missing, unreadable or foreign overlay: it comes back ``available=False`` with the reason."""
    import json
    from pathlib import Path

    path = Path(path)
    key = calibration_key(dem_cfg)
    rec_path = path.with_suffix(".json")
    try:
        over = read_overlay(path)
        rec = json.loads(rec_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        why = getattr(exc, "strerror", None) or str(exc).splitlines()[0]
        return Overlay(str(path), False, {}, f"calibration overlay '{path}' (or its record) unreadable: {why}",
                       key, None)
    recorded = rec.get("dem_key")
    if recorded != key:
        theirs = rec.get("dem_key_fields") or {}
        mine = calibration_fields(dem_cfg)
        diff = [f"{k} = {mine[k]!r} (overlay: {theirs.get(k)!r})" for k in mine if theirs.get(k) != mine[k]]
        return Overlay(str(path), False, {},
                       f"calibration overlay '{path}' was measured on another DEM config (key {recorded}, this "
                       f"one {key}: {'; '.join(diff) or 'no record of its DEM'}); run `granflow calibrate` "
                       "on this DEM config and pass the overlay", key, recorded)
    return Overlay(str(path), True, over, f"calibration overlay '{path}' (DEM key {key})", key, recorded)


def cli_calibrate(dem_config: str, overrides: list[str] | None, out, quick: bool = False,
                  workers: int | None = None, progress: bool = True) -> list[str]:
    """``granflow calibrate``: run, write the overlay, return the lines to print."""
    from pathlib import Path

    from ..atomic import probe_writable
    from ..config import load_config
    from ..config.loading import PRESETS

    cfg = load_config(dem_config, overrides)
    out = Path(out)
    probe_writable(out.parent if str(out.parent) else Path("."))  # fail before the runs
    base = dem_config if dem_config in PRESETS else cfg.scenario
    cal = calibrate(cfg, Plan.quick() if quick else Plan(), workers, progress)
    write_overlay(cal, out, base)
    write_record(cal, out.with_suffix(".json"), cfg)
    lines = [f"{'nu':>6} {'e_eff':>8} {'SE':>7} {'windows':>7}"]
    lines += [f"{nu:6.3g} {m:8.4f} {se:7.4f} {n:7d}" for nu, (m, se, n) in cal.per_fraction.items()]
    lines += [f"e0 = {cal.e0:.4f} +- {cal.e0_se:.4f} at T0 = {cal.T0:g} g D, "
              f"e_exponent = {cal.e_exponent_raw:.4f} +- {cal.e_exponent_se:.4f}",
              f"e_w = {cal.e_w:.4f} +- {cal.e_w_se:.4f} at {cal.wall_speed:.3g} m/s "
              f"(per speed: {', '.join(f'{v:g}: {a:.4f}' for v, a, _ in cal.wall)})"]
    lines += [f"note: {n}" for n in cal.notes]
    lines.append(f"wrote {out} and {out.with_suffix('.json')} in {cal.wall_seconds:.0f} s "
                 f"(use: granflow run {out})")
    return lines
