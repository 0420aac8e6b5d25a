"""One LAMMPS instance holding the cell: balls, walls, plunger; run in half-frame chunks.

SI units throughout (``units si``). LAMMPS runs ``dimension 2``: the lab z axis is the
LAMMPS y axis. Walls: side walls (``xplane``), the lid and, for free fall, the floor
(``yplane``) are fixed granular walls; the plunger is a granular wall on a moving ``plane``
region whose displacement variable Python re-defines every half frame (see ``plunger.py``).

Sampling (no dump files): positions and velocities are pulled with
``lmp.numpy.extract_atom`` at each frame time; wall forces are the *mean* force over the
frame interval centred on the frame (``fix ave/time`` of the summed per-atom wall forces),
i.e. impulse per frame time, which is what a camera-rate a_b measures.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field

import numpy as np

from ..errors import SolverError
from .contact import ContactModel
from .engine import new_instance
from .geometry import Cell
from .plunger import hermite_coefficients, lammps_displacement_formula

FORCE_COLUMNS = ("fz_plate", "fz_lid", "fz_floor", "fx_walls")


@dataclass
class Recording:
    """Camera-rate samples of one run. Shapes: (frames,), (frames, N, 2); SI units."""

    time: np.ndarray  # s
    position: np.ndarray  # m, (x, z)
    velocity: np.ndarray  # m/s, (vx, vz)
    z_plate: np.ndarray  # m
    forces: dict[str, np.ndarray]  # N, on the balls, frame-interval means
    dt: float  # s
    steps: int
    wall_seconds: float  # time spent in LAMMPS runs
    max_overlap: float | None = None  # m, largest overlap seen at any step (diagnostics only)
    extra: dict = field(default_factory=dict)


def frame_plan(frame_rate: float, dt_max: float) -> tuple[int, float]:
    """(steps per half frame, time step [s]): the largest dt <= dt_max with whole half frames."""
    half = 0.5 / frame_rate
    n_half = max(1, math.ceil(half / dt_max - 1e-9))
    return n_half, half / n_half


class CellSimulation:
    """The cell in LAMMPS, ready to run from lab time ``t_start`` [s].

    ``xz``/``vxz`` are initial centres [m] and velocities [m/s] (N, 2); ``path`` has
    ``position(t)`` [m]; ``floor`` adds the fixed floor wall (free fall). ``glass_drag``
    [1/s] adds the optional front/back glass dissipation (``fix viscous``, rate m b).
    """

    def __init__(self, cell: Cell, contact: ContactModel, xz: np.ndarray, vxz: np.ndarray,
                 path, *, floor: bool, n_half: int, dt: float, t_start: float,
                 skin: float = 0.3, glass_drag: float = 0.0, diagnostics: bool = False):
        self.cell, self.path, self.n_half, self.dt = cell, path, n_half, dt
        self.t_start = t_start
        self.step = 0
        self.wall_seconds = 0.0
        self.diagnostics = diagnostics
        self.z_ref = float(path.position(t_start))
        self.lmp = new_instance()
        self._build(contact, xz, vxz, floor, skin, glass_drag)

    # ------------------------------------------------------------------ setup
    def _cmd(self, text: str) -> None:
        try:
            self.lmp.commands_string(text)
        except Exception as exc:  # LAMMPS raises plain Exception
            raise SolverError(f"LAMMPS failed at t = {self.time:.6g} s: {_one_line(exc)}") from None

    def _build(self, contact: ContactModel, xz, vxz, floor: bool, skin: float, glass_drag: float):
        c = self.cell
        d, w, h = c.diameter, c.width, c.height
        lines = [
            "units si", "dimension 2", "atom_style sphere", "boundary f f p",
            "comm_modify vel yes", "atom_modify sort 0 0.0",
            f"region box block 0 {w:.17g} {-d:.17g} {h + d:.17g} {-d:.17g} {d:.17g} units box",
            "create_box 1 box",
        ]
        for x, z in xz:
            lines.append(f"create_atoms 1 single {x:.17g} {z:.17g} 0 units box")
        lines += [
            f"set type 1 diameter {d:.17g}",
            f"set type 1 mass {c.mass:.17g}",  # a 3D steel sphere; inertia 0.4 m r^2
            "pair_style granular",
            f"pair_coeff * * {contact.ball_ball}",
            f"neighbor {skin * d:.17g} bin",
            "neigh_modify delay 0 every 1 check yes",
            "fix integrate all nve/sphere",
            f"fix gravity all gravity {c.g:.17g} vector 0 -1 0",
            f"variable zp equal {self._formula(self.t_start, self.t_start + self.n_half * self.dt)}",
            f"region plunger plane 0 {self.z_ref:.17g} 0 0 1 0 side in move NULL v_zp NULL units box",
            f"fix plate all wall/gran/region granular {contact.ball_wall} region plunger contacts",
            f"fix lid all wall/gran granular {contact.ball_wall} yplane NULL {h:.17g} contacts",
            f"fix sides all wall/gran granular {contact.ball_wall} xplane 0 {w:.17g} contacts",
        ]
        if floor:
            lines.append(f"fix floor all wall/gran granular {contact.ball_wall} yplane 0 NULL contacts")
        if glass_drag > 0:
            lines.append(f"fix glass all viscous {c.mass * glass_drag:.17g}")
        lines += [
            "fix flat all enforce2d",
            "compute fplate all reduce sum f_plate[3]",
            "compute flid all reduce sum f_lid[3]",
            "compute fsides all reduce sum f_sides[2]",
        ]
        floor_ref = "c_ffloor" if floor else "v_zero"
        if floor:
            lines.append("compute ffloor all reduce sum f_floor[3]")
        else:
            lines.append("variable zero equal 0.0")
        n_frame = 2 * self.n_half
        lines += [
            f"fix fmean all ave/time 1 {n_frame} {n_frame} c_fplate c_flid {floor_ref} c_fsides",
            f"timestep {self.dt:.17g}",
            "thermo 0",
            "thermo_modify lost error",
        ]
        if self.diagnostics:
            lines += self._overlap_diagnostics(floor)
        self._cmd("\n".join(lines))
        for i, (vx, vz) in enumerate(vxz, 1):
            self.lmp.command(f"set atom {i} vx {vx:.17g} vy {vz:.17g}")
        self._first_run = True

    def _overlap_diagnostics(self, floor: bool) -> list[str]:
        """Per-step largest overlap [m] of any contact, stored in ``fix vector``."""
        c = self.cell
        r, d = c.radius, c.diameter
        wall_terms = [
            f"{r:.17g}-(c_ymin-v_zpl)",  # plunger
            f"c_ymax+{r:.17g}-{c.height:.17g}",  # lid
            f"{r:.17g}-c_xmin", f"c_xmax+{r:.17g}-{c.width:.17g}",  # sides
            f"{d:.17g}-c_dmin",  # ball-ball
        ]
        if floor:
            wall_terms.append(f"{r:.17g}-c_ymin")
        expr = wall_terms[0]
        for t in wall_terms[1:]:
            expr = f"0.5*(({expr})+({t})+abs(({expr})-({t})))"
        return [
            "compute ymin all reduce min y", "compute ymax all reduce max y",
            "compute xmin all reduce min x", "compute xmax all reduce max x",
            "compute pairs all pair/local dist", "compute dmin all reduce min c_pairs inputs local",
            f"variable zpl equal {self.z_ref:.17g}+v_zp",
            f"variable overlap equal {expr}",
            "fix overlaps all vector 1 v_overlap",
        ]

    # ------------------------------------------------------------------ stepping
    @property
    def time(self) -> float:
        """Current lab time [s]."""
        return self.t_start + self.step * self.dt

    def _formula(self, t_a: float, t_b: float) -> str:
        coeffs = hermite_coefficients(self.path, t_a, t_b)
        return lammps_displacement_formula(coeffs, (t_a - self.t_start), self.z_ref)

    def run_half_frame(self) -> None:
        """Advance one half frame with the plunger on its cubic over that interval."""
        t_a = self.time
        t_b = self.t_start + (self.step + self.n_half) * self.dt
        if not self._first_run:
            self.lmp.command(f"variable zp equal {self._formula(t_a, t_b)}")
        pre = "yes" if self._first_run else "no"
        t0 = _time.perf_counter()
        self._cmd(f"run {self.n_half} pre {pre} post no")
        self.wall_seconds += _time.perf_counter() - t0
        self._first_run = False
        self.step += self.n_half

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Current centres (x, z) [m] and velocities [m/s], ordered by ball id."""
        ids = self.lmp.numpy.extract_atom("id")
        order = np.argsort(ids)
        x = np.array(self.lmp.numpy.extract_atom("x")[order, :2])
        v = np.array(self.lmp.numpy.extract_atom("v")[order, :2])
        if len(ids) != self.cell.n_balls:
            raise SolverError(f"at t = {self.time:.6g} s {self.cell.n_balls - len(ids)} ball(s) left the cell")
        return x, v

    def mean_forces(self) -> dict[str, float]:
        """Frame-interval mean wall forces on the balls [N] (last completed interval)."""
        from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR

        return {name: float(self.lmp.extract_fix("fmean", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, i))
                for i, name in enumerate(FORCE_COLUMNS)}

    def plunger_position(self) -> float:
        """Plunger position LAMMPS is using now [m] (lab frame)."""
        return self.z_ref + float(self.lmp.extract_variable("zp"))

    def max_overlap(self) -> float | None:
        """Largest overlap [m] seen at any step so far (diagnostics runs only)."""
        if not self.diagnostics or self.step == 0:
            return None
        from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR

        vals = []
        for i in range(self.step + 1):  # fix vector stores one value per step run
            try:
                vals.append(self.lmp.extract_fix("overlaps", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, i))
            except Exception:  # past the last stored value
                break
        return float(max(vals)) if vals else None

    def close(self) -> None:
        self.lmp.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def record(sim: CellSimulation, frame_times: np.ndarray) -> Recording:
    """Run ``sim`` through ``frame_times`` (uniform, one frame apart, sim.time = t0 - half frame
    plus whole frames before) and sample every frame."""
    n_f = len(frame_times)
    n_b = sim.cell.n_balls
    pos = np.empty((n_f, n_b, 2))
    vel = np.empty((n_f, n_b, 2))
    zpl = np.empty(n_f)
    forces = {k: np.empty(n_f) for k in FORCE_COLUMNS}
    half = sim.n_half * sim.dt
    while sim.time < frame_times[0] - half - 0.5 * sim.dt:  # preparation (settling), unrecorded
        sim.run_half_frame()
    for k, t in enumerate(frame_times):
        sim.run_half_frame()
        if abs(sim.time - t) > 1e-6 * half:
            raise SolverError(f"frame clock drifted: LAMMPS at {sim.time:.9g} s, frame at {t:.9g} s")
        pos[k], vel[k] = sim.state()
        zpl[k] = sim.plunger_position()
        sim.run_half_frame()
        for name, value in sim.mean_forces().items():
            forces[name][k] = value
    _check_inside(pos, sim.cell, frame_times)
    return Recording(np.asarray(frame_times, float), pos, vel, zpl, forces, sim.dt, sim.step,
                     sim.wall_seconds, sim.max_overlap())


def _check_inside(pos: np.ndarray, cell: Cell, times: np.ndarray) -> None:
    tol = 0.05 * cell.diameter
    x, z = pos[..., 0], pos[..., 1]
    bad = (x < -tol) | (x > cell.width + tol) | (z < -cell.diameter - tol) | (z > cell.height + tol)
    if bad.any():
        k, i = np.argwhere(bad)[0]
        raise SolverError(f"ball {i} left the cell at t = {times[k]:.6g} s "
                          f"(x = {x[k, i] * 1e3:.4g} mm, z = {z[k, i] * 1e3:.4g} mm)")


def _one_line(exc: Exception) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__
