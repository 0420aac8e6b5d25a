"""The ``granflow`` command line. Thin: each command calls a function of a sub-package.

User errors (``GranflowError``) print one line to stderr and exit with code 2.
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path
from typing import List, Optional

import typer

from .errors import GranflowError

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="granflow: granular-fluid continuum, particles and experiment analysis.")


def user_errors(fn):
    """Turn GranflowError into a one-line message and exit code 2 (no traceback)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except GranflowError as exc:
            typer.echo(f"granflow: error: {exc}", err=True)
            raise typer.Exit(2) from None
        except OSError as exc:  # files and folders the user named: unwritable, missing, full
            where = f" '{exc.filename}'" if exc.filename else ""
            what = exc.strerror or type(exc).__name__
            msg = f"granflow: error: cannot access{where}: {what}".replace("\n", "\\n")
            typer.echo(msg, err=True)
            raise typer.Exit(2) from None

    return wrapper


@app.callback()
def _main() -> None:
    """granflow: granular-fluid continuum, particles and experiment analysis."""


@app.command("run")
@user_errors
def run_command(
    preset_or_config: str = typer.Argument(..., help="preset (freefall, vibrated) or TOML config"),
    bc: Optional[str] = typer.Option(None, "--bc", help="normal wall condition: old or new"),
    set_: Optional[List[str]] = typer.Option(None, "--set", help="override, e.g. vibration.gamma=2.5"),
    out: Optional[Path] = typer.Option(None, "--out", help="output NetCDF (default: SCENARIO-BC.nc)"),
    resume: bool = typer.Option(False, "--resume", help="continue from OUT.ckpt.npz if present"),
    quiet: bool = typer.Option(False, "--quiet", help="no progress bar"),
) -> None:
    """One continuum run -> NetCDF (SPEC §10 variables)."""
    from .scenarios.api import run_to_file

    path, ds = run_to_file(preset_or_config, bc, set_, out, resume=resume, progress=not quiet)
    typer.echo(f"wrote {path} ({ds.attrs['steps']} steps, {ds.attrs['solver_wall_seconds']:.2f} s solver time)")
    if "periodicity_change" in ds.attrs:
        typer.echo(f"cycle-to-cycle change of nu over the last two cycles: "
                   f"{100 * ds.attrs['periodicity_change']:.1f} % of its range")


@app.command("plot")
@user_errors
def plot_command(
    files: List[Path] = typer.Argument(..., help="NetCDF files from run, fields or sweep"),
    out: Optional[Path] = typer.Option(None, "--out", help="folder for the PNGs (default: beside each file)"),
) -> None:
    """Figures of runs: space-time nu(z,t), a_b(t), flux(t); sweeps: flight fraction vs Gamma."""
    from .plotting import plot_file

    for f in files:
        for p in plot_file(f, out):
            typer.echo(f"wrote {p}")


@app.command("dem")
@user_errors
def dem_command(
    preset_or_config: str = typer.Argument(..., help="preset (freefall, vibrated) or TOML config"),
    repeats: int = typer.Option(1, "--repeats", help="number of seeded repeats"),
    out: Path = typer.Option(Path("dem-out"), "--out", help="folder for repeat-XXXX.parquet"),
    set_: Optional[List[str]] = typer.Option(None, "--set", help="override, e.g. dem.youngs_modulus=2e9"),
    workers: Optional[int] = typer.Option(None, "--workers", help="processes (default: all cores)"),
) -> None:
    """Particle simulation of the experiment (LAMMPS) -> tracks, one file per repeat."""
    from .config import load_config
    from .particles import run_repeats

    s = run_repeats(load_config(preset_or_config, set_), repeats, out, workers)
    typer.echo(f"{len(s.ran)} repeat(s) run, {len(s.skipped)} already done, in '{s.out_dir}'")


@app.command("fields")
@user_errors
def fields_command(
    tracks: List[Path] = typer.Argument(..., help="tracks files (.parquet/.csv), one per repeat"),
    out: Path = typer.Option(Path("fields.nc"), "--out", help="output NetCDF"),
    keep_2d: bool = typer.Option(False, "--keep-2d", help="also store nu2d(time, z, x)"),
    frame_rate: Optional[float] = typer.Option(None, "--frame-rate", help="[Hz] overrides metadata"),
    diameter: Optional[float] = typer.Option(None, "--diameter", help="ball diameter [mm]"),
    cell_width: Optional[float] = typer.Option(None, "--cell-width", help="[mm]"),
    cell_height: Optional[float] = typer.Option(None, "--cell-height", help="[mm]"),
    scenario: Optional[str] = typer.Option(None, "--scenario", help="freefall or vibrated"),
    frequency: Optional[float] = typer.Option(None, "--frequency", help="drive frequency [Hz]"),
    time_bin: Optional[float] = typer.Option(None, "--time-bin", help="free-fall bin [s] (default: one frame)"),
    phase_bins: Optional[int] = typer.Option(None, "--phase-bins", help="vibrated: bins per cycle"),
    workers: int = typer.Option(1, "--workers", help="processes (parallel over repeats)"),
    drop_bad: bool = typer.Option(False, "--drop-bad", help="drop bad rows and report them"),
) -> None:
    """Tracks -> modified-Voronoi nu(z, t), flux and a_b (NetCDF)."""
    from .fields.run import cli_fields

    cli_fields(tracks, out, keep_2d, workers, drop_bad, time_bin, phase_bins, frame_rate=frame_rate,
               diameter=diameter, cell_width=cell_width, cell_height=cell_height,
               scenario=scenario, frequency=frequency)


@app.command("track")
@user_errors
def track_command(
    frames: List[Path] = typer.Argument(..., help="image files (one frame each, or stacks), in order"),
    calibration: str = typer.Option(..., "--calibration",
                                    help="JSON file or 'mm_per_pixel=..,origin_col=..,origin_row=..'"),
    out: Path = typer.Option(Path("tracks.parquet"), "--out", help="tracks file (.parquet/.csv)"),
    diameter: float = typer.Option(3.175, "--diameter", help="ball diameter [mm]"),
    frame_rate: float = typer.Option(840.0, "--frame-rate", help="[Hz]"),
) -> None:
    """Camera frames -> tracks (trackpy locate + link)."""
    from .fields.camera import cli_track

    cli_track(frames, calibration, out, diameter, frame_rate)


@app.command("sweep")
@user_errors
def sweep_command(
    sweep_file: Path = typer.Argument(..., help="sweep TOML: base, set and grid tables (docs/sweeps.md)"),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="dask scheduler address (default: local cluster)"),
    workers: Optional[int] = typer.Option(None, "--workers", min=1, help="local cluster worker processes (default: all cores)"),
    out: Optional[Path] = typer.Option(None, "--out", help="output folder (default: the sweep file's stem)"),
    quiet: bool = typer.Option(False, "--quiet", help="no progress bar"),
) -> None:
    """Parameter sweep on dask.distributed -> DIR/points/*.nc and DIR/sweep.nc (resumable)."""
    from .sweep import run_sweep

    path, _, c = run_sweep(sweep_file, out, scheduler, workers, progress=not quiet)
    typer.echo(f"wrote {path} ({c['points']} points: {c['ran']} run, {c['skipped']} already done)")


@app.command("reproduce")
@user_errors
def reproduce_command(
    out: Path = typer.Option(Path("reproduce"), "--out", help="output folder (reused pieces are skipped)"),
    repeats: Optional[int] = typer.Option(None, "--repeats", help="DEM repeats per scenario (default 30; paper: 100)"),
    quick: bool = typer.Option(False, "--quick", help="smoke run in under a minute (docs/reproduce.md)"),
    workers: Optional[int] = typer.Option(None, "--workers", help="processes (default: all cores)"),
    set_: Optional[List[str]] = typer.Option(None, "--set", help="override for DEM and continuum, e.g. dem.restitution=0.7"),
) -> None:
    """The paper's comparison end to end: DEM vs new vs old -> figures, summary.json, report.html."""
    from .compare.reproduce import reproduce

    s = reproduce(out, repeats, quick, workers, extra=set_)
    for v in s["verdicts"]:
        typer.echo(f"{v['status']:>13}: {v['title']}")
    typer.echo(f"wrote {out / 'summary.json'} and {out / 'report.html'}")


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


def main() -> None:  # pragma: no cover - entry point helper
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(app())
