"""The ``granflow`` command line. Thin: each command calls a function of a sub-package.

User errors (``GranflowError``), option errors (Typer/click usage errors) and file errors
print one line ``granflow: error: ...`` to stderr and exit with code 2. Every output path
is locked while it is written (``atomic.output_lock``).
"""

from __future__ import annotations

import contextlib
import errno
import functools
import sys
from pathlib import Path
from typing import List, Optional

import typer
from typer.core import TyperGroup

try:  # typer >= 0.20 carries its own click
    from typer._click.exceptions import ClickException as _ClickException
except ImportError:  # pragma: no cover - older typer on the installed click
    from click.exceptions import ClickException as _ClickException
_Abort = typer.Abort

from .atomic import OutputLocked, output_lock
from .errors import GranflowError


class OneLineErrors(TyperGroup):
    """Option and argument errors as one line ``granflow: error: ...`` with exit code 2
    (instead of Typer's multi-line boxes); the command's help is named."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        try:
            rv = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except _ClickException as exc:
            ctx = getattr(exc, "ctx", None)
            if type(exc).__name__ == "NoArgsIsHelpError" and ctx is not None:
                typer.echo(ctx.get_help())  # 'granflow' or 'granflow run' alone: the help
                if standalone_mode:
                    sys.exit(2)
                raise
            path = " ".join(["granflow", *ctx.command_path.split()[1:]]) if ctx is not None else ""
            where = f" (see '{path} --help')" if path else ""
            msg = " ".join(f"granflow: error: {exc.format_message()}{where}".split())
            typer.echo(msg, err=True)
            if standalone_mode:
                sys.exit(2)
            raise
        except _Abort:
            typer.echo("granflow: aborted", err=True)
            if standalone_mode:
                sys.exit(130)
            raise
        if standalone_mode:
            sys.exit(rv if isinstance(rv, int) else 0)
        return rv


app = typer.Typer(cls=OneLineErrors, add_completion=False, no_args_is_help=True, rich_markup_mode=None,
                  pretty_exceptions_enable=False,
                  help="granflow: granular-fluid continuum, particles and experiment analysis.")


def _os_error_text(exc: OSError) -> str:
    """One line for an OSError on a path the user named, saying what is wrong."""
    where = f" '{exc.filename}'" if exc.filename else ""
    if exc.filename and exc.errno in (errno.EEXIST, errno.ENOTDIR):
        for parent in Path(str(exc.filename)).parents:  # a path under a regular file
            if parent.exists() and not parent.is_dir():
                return f"cannot create{where}: '{parent}' is a file, not a folder"
    what = exc.strerror or str(exc) or type(exc).__name__
    return f"cannot access{where}: {what}"


def user_errors(fn):
    """Turn GranflowError and OSError into a one-line message and exit code 2 (no traceback)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except GranflowError as exc:
            typer.echo(f"granflow: error: {exc}", err=True)
            raise typer.Exit(2) from None
        except OutputLocked as exc:
            typer.echo(f"granflow: error: {exc}", err=True)
            raise typer.Exit(2) from None
        except OSError as exc:  # files and folders the user named: unwritable, missing, full
            msg = f"granflow: error: {_os_error_text(exc)}".replace("\n", "\\n")
            typer.echo(msg, err=True)
            raise typer.Exit(2) from None

    return wrapper


@contextlib.contextmanager
def locked(path: Path | None):
    """Hold the output lock of ``path`` (a file or a folder; nothing for None). A path that
    cannot be written (under a regular file, read-only) is a one-line error here."""
    if path is None:
        yield
        return
    for parent in Path(path).parents:
        if parent.exists():
            if not parent.is_dir():
                raise GranflowError(f"cannot write '{path}': '{parent}' is a file, not a folder")
            break
    lock = output_lock(path)
    try:
        lock.__enter__()
    except OutputLocked:
        raise
    except OSError as exc:
        raise GranflowError(f"cannot write '{path}': {exc.strerror or exc}") from None
    try:
        yield
    finally:
        lock.__exit__(None, None, None)


def _workers(value: Optional[int], flag: str = "--workers") -> Optional[int]:
    if value is not None and value < 1:
        raise GranflowError(f"invalid value {flag} = {value}: allowed: >= 1")
    return value


WORKERS_HELP = "worker processes, >= 1 (default: all cores)"


@app.callback()
def _main() -> None:
    """granflow: granular-fluid continuum, particles and experiment analysis.

    \b
    Example: granflow run vibrated --bc new --out vib-new.nc
    """


@app.command("run")
@user_errors
def run_command(
    preset_or_config: str = typer.Argument(..., help="preset (freefall, vibrated) or TOML config"),
    bc: Optional[str] = typer.Option(None, "--bc", help="normal wall condition: old or new "
                                     "(default: the preset's, new)"),
    set_: Optional[List[str]] = typer.Option(None, "--set", help="override KEY=VALUE, any config key, "
                                             "e.g. vibration.gamma=2.5 (repeatable)"),
    out: Optional[Path] = typer.Option(None, "--out", help="output NetCDF (default: SCENARIO-BC.nc)"),
    resume: bool = typer.Option(False, "--resume", help="continue from OUT.ckpt.npz if present "
                                "(says whether it resumed)"),
    quiet: bool = typer.Option(False, "--quiet", help="no progress bar"),
    dry_run: bool = typer.Option(False, "--dry-run", help="validate, print the estimate "
                                 "(frames, steps, memory, disk) and stop"),
    max_memory: float = typer.Option(2000.0, "--max-memory", help="memory budget [MB]"),
    max_disk: float = typer.Option(2000.0, "--max-disk", help="disk budget, output + checkpoint [MB]"),
    max_cell_steps: float = typer.Option(5e9, "--max-cell-steps", help="solver work budget [steps x cells] "
                                         "(5e9: ~20 min on a 2-core machine)"),
    allow_large: bool = typer.Option(False, "--allow-large", help="lift every budget"),
) -> None:
    """One continuum run -> NetCDF (SPEC §10 variables).

    The run's memory, disk and solver work are estimated before it starts; a run over a budget is refused (raise it with --max-memory, --max-disk, --max-cell-steps or --allow-large).

    \b
    Example: granflow run vibrated --bc old --set vibration.gamma=2.5 --out vib-old.nc
    """
    from .scenarios.api import plan_run, run_to_file
    from .scenarios.estimate import Budget

    budget = Budget(max_memory, max_disk, max_cell_steps, allow_large)
    if dry_run:
        cfg, est = plan_run(preset_or_config, bc, set_, Budget(allow_large=True))
        for line in est.lines():
            typer.echo(line)
        from .scenarios.estimate import check_budget

        check_budget(est, cfg, budget)
        typer.echo(f"config valid ({cfg.scenario}, bc={cfg.bc}); within the budget; nothing run")
        return
    path, ds = run_to_file(preset_or_config, bc, set_, out, resume=resume, progress=not quiet,
                           budget=budget)
    typer.echo(f"wrote {path} ({ds.attrs['steps']} steps, {ds.attrs['solver_wall_seconds']:.2f} s solver time)")
    if "shaking_parameter" in ds.attrs:
        typer.echo(f"drive: {ds.attrs['waveform']}, Gamma = {ds.attrs['gamma']:.4g}, "
                   f"S = A^2 omega^2/(g D) = {ds.attrs['shaking_parameter']:.4g}")
    for line in periodicity_lines(ds.attrs):
        typer.echo(line)


def periodicity_lines(a) -> list[str]:
    """What ``granflow run`` says of a vibrated run's period (attributes of
    ``scenarios.observers.Periodicity``): period k, cycles used, the change at lag k and at
    lag 1, and for k >= 2 the take-off / landing of each cycle of the period."""
    import numpy as np

    k = int(a.get("period_cycles", 0))
    if k < 1 or "periodicity_change" not in a:
        return []
    lag_k = a["periodicity_change"] if k == 1 else a.get("periodicity_change_period", float("nan"))
    tol = a.get("config__vibration__periodic_tolerance", float("nan"))
    back = f"from {k} cycle{'s' if k > 1 else ''} back"
    if a.get("periodic_measure", "nu") == "mass":  # the second look (observers.Periodicity)
        what = (f"change of the mass distribution {back} {100 * lag_k:.2f} % of the mass "
                f"(tolerance {100 * tol:g} %; the change of nu {back} stayed at "
                f"{100 * a.get('periodicity_change_nu', float('nan')):.2f} % of its range, as "
                f"at sharp fronts that shift by a fraction of a cell)")
    else:
        what = f"change of nu {back} {100 * lag_k:.2f} % of its range (tolerance {100 * tol:g} %)"
    lines = [f"period {k} after {int(a['cycles_used'])} cycles: {what}"
             + (f", from the cycle before {100 * a['periodicity_change']:.1f} %" if k > 1 else "")]
    if k > 1 and "period_takeoff_phase" in a:
        first = int(a["period_first_cycle"])
        for i, (to, la) in enumerate(zip(np.atleast_1d(a["period_takeoff_phase"]),
                                         np.atleast_1d(a["period_landing_phase"]))):
            what = (f"take-off {to:.4f}, landing {la:.4f}" if np.isfinite(to)
                    else "no take-off (in contact, or in a flight from an earlier cycle)")
            lines.append(f"  cycle {first + i} ({i + 1} of {k}): {what}")
    return lines


@app.command("plot")
@user_errors
def plot_command(
    files: List[Path] = typer.Argument(..., help="NetCDF files from run, fields or sweep"),
    out: Optional[Path] = typer.Option(None, "--out", help="folder for the PNGs (default: beside each file)"),
) -> None:
    """Figures of runs: space-time nu(z,t), a_b(t), flux(t); sweeps: flight fraction vs Gamma.

    \b
    Example: granflow plot vib-new.nc --out figures
    """
    from .analysis import summarize
    from .plotting import plot_file

    for f in files:
        for p in plot_file(f, out, summarize=summarize):
            typer.echo(f"wrote {p}")


@app.command("dem")
@user_errors
def dem_command(
    preset_or_config: str = typer.Argument(..., help="preset (freefall, vibrated) or TOML config"),
    repeats: int = typer.Option(1, "--repeats", min=1, help="number of seeded repeats, >= 1"),
    out: Path = typer.Option(Path("dem-out"), "--out", help="folder for repeat-XXXX.parquet"),
    set_: Optional[List[str]] = typer.Option(None, "--set", help="override KEY=VALUE, e.g. dem.youngs_modulus=2e9"),
    workers: Optional[int] = typer.Option(None, "--workers", help=WORKERS_HELP),
    dry_run: bool = typer.Option(False, "--dry-run", help="validate, print the estimate and stop"),
) -> None:
    """Particle simulation of the experiment (LAMMPS) -> tracks, one file per repeat.

    \b
    Example: granflow dem vibrated --repeats 4 --out dem-vib
    """
    from .config import load_config

    _workers(workers)
    cfg = load_config(preset_or_config, set_)
    if dry_run:
        from .particles.protocols import prepare

        s = prepare(cfg)
        frames = len(s.times)
        steps = (s.times[-1] - s.t_start) / s.info.dt
        rows = frames * cfg.cell.n_balls
        typer.echo(f"estimate: {repeats} repeat(s) of {frames} frames x {cfg.cell.n_balls} balls, "
                   f"time step {s.info.dt:.3g} s, ~{steps:.3g} steps each")
        typer.echo(f"estimate: tracks ~{repeats * rows * 48 / 1e6:.3g} MB on disk (uncompressed)")
        typer.echo("config valid; nothing run")
        return
    from .particles import run_repeats

    with locked(out):
        s = run_repeats(cfg, repeats, out, workers)
    typer.echo(f"{len(s.ran)} repeat(s) run, {len(s.skipped)} already done, in '{s.out_dir}'")
    if cfg.scenario == "vibrated":
        from .fields.run import transient_summary

        line = transient_summary([s.out_dir / f"repeat-{k:04d}.parquet" for k in range(repeats)], cfg)
        if line:
            typer.echo(line)


@app.command("fields")
@user_errors
def fields_command(
    tracks: List[Path] = typer.Argument(..., help="tracks files (.parquet/.csv), one per repeat; "
                                        "side files NAME.frames.* given with NAME.* are skipped"),
    out: Path = typer.Option(Path("fields.nc"), "--out", help="output NetCDF"),
    keep_2d: bool = typer.Option(False, "--keep-2d", help="also store nu2d(time, z, x)"),
    frame_rate: Optional[float] = typer.Option(None, "--frame-rate", help="camera frame rate [Hz] "
                                               "(default: from the metadata)"),
    diameter: Optional[float] = typer.Option(None, "--diameter", help="ball diameter [mm] "
                                             "(default: from the metadata, else 3.175)"),
    cell_width: Optional[float] = typer.Option(None, "--cell-width", help="cell width [mm] "
                                               "(default: from the metadata)"),
    cell_height: Optional[float] = typer.Option(None, "--cell-height", help="cell height, floor to "
                                                "lid [mm] (default: from the metadata)"),
    scenario: Optional[str] = typer.Option(None, "--scenario", help="freefall or vibrated "
                                           "(default: from the metadata)"),
    frequency: Optional[float] = typer.Option(None, "--frequency", help="drive frequency [Hz] "
                                              "(vibrated; default: from the metadata)"),
    time_bin: Optional[float] = typer.Option(None, "--time-bin", help="free-fall bin [s] (default: one frame)"),
    phase_bins: Optional[int] = typer.Option(None, "--phase-bins", help="vibrated: bins per cycle, "
                                             ">= 2 (default 40)"),
    workers: int = typer.Option(1, "--workers", help="processes, parallel over repeats, >= 1"),
    drop_bad: bool = typer.Option(False, "--drop-bad", help="drop bad rows and report them"),
) -> None:
    """Tracks -> modified-Voronoi nu(z, t), flux and a_b (NetCDF).

    \b
    Example: granflow fields dem-vib/repeat-*.parquet --out vib-particles.nc
    """
    from .fields.run import cli_fields
    from .tracks import main_tracks_files

    _workers(workers)
    with locked(out):
        cli_fields(main_tracks_files(tracks), out, keep_2d, workers, drop_bad, time_bin, phase_bins,
                   frame_rate=frame_rate, diameter=diameter, cell_width=cell_width,
                   cell_height=cell_height, scenario=scenario, frequency=frequency)


@app.command("track")
@user_errors
def track_command(
    frames: List[Path] = typer.Argument(..., help="image files (one frame each, or stacks), in order"),
    calibration: str = typer.Option(..., "--calibration",
                                    help="JSON file or 'mm_per_pixel=..,origin_col=..,origin_row=..'"),
    out: Path = typer.Option(Path("tracks.parquet"), "--out", help="tracks file (.parquet/.csv)"),
    diameter: float = typer.Option(3.175, "--diameter", help="ball diameter [mm]"),
    frame_rate: float = typer.Option(840.0, "--frame-rate", help="camera frame rate [Hz]"),
) -> None:
    """Camera frames -> tracks (trackpy locate + link).

    \b
    Example: granflow track frames/*.png --calibration mm_per_pixel=0.1,origin_col=0,origin_row=480
    """
    from .fields.camera import cli_track

    with locked(out):
        cli_track(frames, calibration, out, diameter, frame_rate)


@app.command("sweep")
@user_errors
def sweep_command(
    sweep_file: Path = typer.Argument(..., help="sweep TOML: base, set and grid tables (docs/sweeps.md)"),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="dask scheduler address (default: local cluster)"),
    workers: Optional[int] = typer.Option(None, "--workers", help="local cluster " + WORKERS_HELP),
    out: Optional[Path] = typer.Option(None, "--out", help="output folder (default: the sweep file's stem)"),
    quiet: bool = typer.Option(False, "--quiet", help="no progress bar"),
    max_memory: float = typer.Option(2000.0, "--max-memory", help="memory budget per point [MB]"),
    max_disk: float = typer.Option(2000.0, "--max-disk", help="disk budget per point [MB]"),
    max_cell_steps: float = typer.Option(5e9, "--max-cell-steps", help="solver work budget per "
                                         "point [steps x cells]"),
    allow_large: bool = typer.Option(False, "--allow-large", help="lift every budget"),
) -> None:
    """Parameter sweep on dask.distributed -> DIR/points/*.nc and DIR/sweep.nc (resumable).

    \b
    Example: granflow sweep examples/flight-time-vs-gamma.toml --out sweep-gamma
    """
    from .scenarios.estimate import Budget, check_budget, estimate_run
    from .sweep import load_sweep, run_sweep

    _workers(workers)
    spec = load_sweep(sweep_file)
    budget = Budget(max_memory, max_disk, max_cell_steps, allow_large)
    if spec.engine == "continuum":
        for p in spec.points:  # every point is estimated before any runs
            try:
                check_budget(estimate_run(p.cfg), p.cfg, budget)
            except GranflowError as exc:
                raise GranflowError(f"sweep point {p.name}: {exc}") from None
    with locked(out if out is not None else Path(sweep_file.stem)):
        path, _, c = run_sweep(spec, out, scheduler, workers, progress=not quiet)
    typer.echo(f"wrote {path} ({c['points']} points: {c['ran']} run, {c['skipped']} already done)")


@app.command("reproduce")
@user_errors
def reproduce_command(
    out: Path = typer.Option(Path("reproduce"), "--out", help="output folder, reused pieces are skipped"),
    repeats: Optional[int] = typer.Option(None, "--repeats", min=1, help="DEM repeats per scenario, "
                                          ">= 1 (default 30; paper: 100)"),
    quick: bool = typer.Option(False, "--quick", help="smoke run in under a minute (docs/reproduce.md)"),
    workers: Optional[int] = typer.Option(None, "--workers", help=WORKERS_HELP),
    set_: Optional[List[str]] = typer.Option(None, "--set", help="override for DEM and continuum, e.g. dem.restitution=0.7"),
    calibration: Optional[Path] = typer.Option(None, "--calibration", help="calibration overlay for the "
                                               "calibrated rows (default: the checked-in steel overlay)"),
) -> None:
    """The paper's comparison end to end: DEM vs new vs old -> figures, summary.json, report.html.

    \b
    Example: granflow reproduce --quick --out results-quick
    """
    from .compare.reproduce import reproduce

    _workers(workers)
    with locked(out):
        s = reproduce(out, repeats, quick, workers, extra=set_, overlay=calibration)
    cal = s.get("calibrated", {})
    cal_status = {v["claim"]: v["status"] for v in cal.get("verdicts", [])}
    for v in s["verdicts"]:
        c = cal_status.get(v.get("claim"), "unavailable")
        typer.echo(f"{v['status']:>13} (calibrated: {c}): {v['title']}")
    if not cal.get("available"):
        typer.echo(f"calibrated rows unavailable: {cal.get('message')}")
    # reproduce itself says "wrote 'OUT/summary.json' and 'OUT/report.html'" once


@app.command("calibrate")
@user_errors
def calibrate_command(
    dem_config: str = typer.Argument("vibrated", help="DEM preset (freefall, vibrated) or TOML config"),
    out: Path = typer.Option(Path("calibration.toml"), "--out", help="overlay TOML of continuum keys"),
    set_: Optional[List[str]] = typer.Option(None, "--set", help="override, e.g. dem.friction=0"),
    quick: bool = typer.Option(False, "--quick", help="smoke run (fewer, shorter cooling runs)"),
    workers: Optional[int] = typer.Option(None, "--workers", help="processes (default: all cores)"),
) -> None:
    """The DEM's dissipation (homogeneous cooling, wall impacts) -> material.e0, e_exponent, wall.e_w."""
    from .particles.calibrate import cli_calibrate

    for line in cli_calibrate(dem_config, set_, out, quick, workers):
        typer.echo(line)


@app.command("validate")
@user_errors
def validate_command(
    out: Path = typer.Option(Path("validate"), "--out", help="output folder, finished points are reused"),
    quick: bool = typer.Option(False, "--quick", help="2 x 2 matrix, 2 repeats, short runs (CI smoke run)"),
    repeats: Optional[int] = typer.Option(None, "--repeats", min=1, help="DEM repeats per point (default 8)"),
    workers: Optional[int] = typer.Option(None, "--workers", help="dask worker processes (default: all cores)"),
    calibration: Optional[Path] = typer.Option(None, "--calibration", help="calibration overlay (default: the "
                                               "checked-in steel overlay; must match the DEM config)"),
    gamma: Optional[List[float]] = typer.Option(None, "--gamma", help="Gamma values instead of 2, 2.5, 3, 4 "
                                                "(repeatable: a sub-matrix)"),
    n_balls: Optional[List[int]] = typer.Option(None, "--n-balls", help="N values instead of 51, 85, 117 (repeatable)"),
) -> None:
    """Both wall conditions, calibrated, against the particles over Gamma x N -> validate.nc, report.html.

    \b
    Example: granflow validate --quick --out validate-quick
    """
    from .validate import validate

    _workers(workers)
    with locked(out):
        s = validate(out, quick, repeats, workers, calibration, gammas=gamma, n_balls=n_balls)
    n = len(s["points"])
    for bc, what in (("new", "new condition leaves the plate like the particles"), ("old", "old condition sticks")):
        c = s["counts"][bc]
        typer.echo(f"{what}: confirmed at {c['confirmed']} of {n} points "
                   f"({c['not confirmed']} not confirmed, {c['undetermined']} undetermined)")


@app.command("study")
@user_errors
def study_command(
    name: str = typer.Argument(..., help="waves (subharmonic standing waves) or leidenfrost "
                               "(Leidenfrost state and convection)"),
    quick: bool = typer.Option(False, "--quick", help="tiny cell, two scan points, few cycles: a smoke "
                               "run of the whole pipeline (under a minute)"),
    out: Optional[Path] = typer.Option(None, "--out", help="output folder (default: study-NAME)"),
    sources: str = typer.Option("particles,new,old", "--sources", help="comma-separated subset of "
                                "particles, new, old"),
    values: Optional[str] = typer.Option(None, "--values", help="comma-separated scan values (Gamma for "
                                         "waves, S for leidenfrost) instead of the plan's"),
    frequencies: Optional[str] = typer.Option(None, "--frequencies", help="comma-separated drive "
                                              "frequencies [Hz] instead of the plan's"),
    cycles: Optional[int] = typer.Option(None, "--cycles", help="drive cycles per run (>= 4)"),
    transient: Optional[int] = typer.Option(None, "--transient", help="cycles dropped before measuring"),
    set_: Optional[List[str]] = typer.Option(None, "--set", help="override KEY=VALUE in every run's config, "
                                             "e.g. grid.nx=50 (repeatable)"),
) -> None:
    """Wide-cell study: particles and the continuum (new and old walls) -> figures, summary.json, report.html.

    \b
    Example: granflow study waves --quick --out study-waves
    """
    from .study import plan_of, run_study
    from .study.run import with_choices

    srcs = tuple(s.strip() for s in sources.split(",") if s.strip())
    bad = [s for s in srcs if s not in ("particles", "new", "old")]
    if bad or not srcs:
        raise GranflowError(f"--sources {sources!r}: allowed: a comma-separated subset of particles, new, old")
    plan = plan_of(name, quick, srcs)
    plan = with_choices(plan, values, frequencies, cycles, transient, set_)
    folder = out or Path(f"study-{name}")
    summary = run_study(plan, folder, say=lambda m: typer.echo(m, err=True))
    typer.echo(f"wrote {folder}/report.html and summary.json ({summary['wall_seconds']:.0f} s)")


def main() -> None:  # pragma: no cover - entry point helper
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(app())
