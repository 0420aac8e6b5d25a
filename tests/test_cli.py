"""The command line: runs write files; user errors are one line with exit code 2."""
import subprocess
import sys

import pytest
import xarray as xr

CMD = [sys.executable, "-m", "granflow.cli"]


def granflow(*args, cwd=None):
    return subprocess.run(CMD + list(args), capture_output=True, text=True, cwd=cwd, timeout=2400)


def test_run_and_plot(tmp_path):
    out = tmp_path / "ff.nc"
    r = granflow("run", "freefall", "--bc", "old", "--set", "freefall.fall_time=0.05",
                 "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    ds = xr.load_dataset(out)
    assert ds.attrs["bc"] == "old" and ds.attrs["config__freefall__fall_time"] == 0.05
    r = granflow("plot", str(out), "--out", str(tmp_path / "figs"))
    assert r.returncode == 0, r.stderr
    pngs = sorted(p.name for p in (tmp_path / "figs").glob("*.png"))
    assert pngs == ["ff-a_b.png", "ff-flux.png", "ff-spacetime.png"]
    assert all((tmp_path / "figs" / p).stat().st_size > 10_000 for p in pngs)


@pytest.mark.parametrize("args,needle", [
    (["run", "vibrated", "--set", "vibration.gamma=-1"], "vibration.gamma = -1"),
    (["run", "vibrated", "--bc", "maybe"], "bc = 'maybe'"),
    (["run", "nosuchfile.toml"], "not found"),
    (["run", "vibrated", "--set", "cell.n_balls=5000"], "cell.n_balls = 5000"),
    (["plot", "missing.nc"], "not found"),
])
def test_user_errors_are_one_line_exit_2(tmp_path, args, needle):
    r = granflow(*args, cwd=tmp_path)
    assert r.returncode == 2
    assert needle in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not list(tmp_path.glob("*.nc"))  # nothing half-written


# ----------------------------------------------------------------------------- in-process

def invoke(*args):
    """``granflow ARGS`` in-process (the console script's ``main``): (exit code, stdout, stderr)."""
    from typer.testing import CliRunner

    from granflow.cli import app

    r = CliRunner().invoke(app, [str(a) for a in args])
    assert r.exception is None or isinstance(r.exception, SystemExit), repr(r.exception)
    return r.exit_code, r.stdout, r.stderr


def one_line_error(code, err, *needles):
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("granflow: error: "), err
    for n in needles:
        assert n in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize("args,needles", [
    (["run", "vibrated", "--bogus"], ["No such option: --bogus", "granflow run --help"]),
    (["run"], ["Missing argument"]),
    (["run", "vibrated", "--max-memory", "lots"], ["--max-memory"]),
    (["dem", "vibrated", "--workers", "0"], ["--workers = 0", ">= 1"]),
    (["dem", "vibrated", "--repeats", "0"], ["--repeats"]),
    (["fields", "x.parquet", "--workers", "-1"], ["--workers = -1"]),
    (["fields", "x.parquet", "--phase-bins", "many"], ["--phase-bins"]),
    (["reproduce", "--workers", "0"], ["--workers = 0"]),
    (["sweep", "s.toml", "--workers", "0"], ["--workers = 0"]),
])
def test_option_errors_are_one_line(tmp_path, monkeypatch, args, needles):
    monkeypatch.chdir(tmp_path)
    one_line_error(*invoke(*args)[::2], *needles)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("sets,needles", [
    # the issue's probes: each a one-line refusal before anything runs
    (["vibration.frequency=1000"], ["vibration.sample_rate", "vibration.frequency = 1000"]),
    (["vibration.output_rate=1e6"], ["estimated memory", "vibration.output_rate", "--max-memory"]),
    (["grid.nz=10000"], ["estimated memory", "grid.nz", "--max-memory"]),
    (["grid.nz=10000", "--max-memory", "1e6", "--max-disk", "1e6"],
     ["estimated work", "grid.nz", "--max-cell-steps"]),
    (["solver.dt_min=0.1", "solver.dt_max=0.001"], ["solver.dt_min = 0.1", "solver.dt_max = 0.001"]),
    (["vibration.gamma=true"], ["vibration.gamma = True: must be a number"]),
])
def test_issue_probes_refused_in_one_line(tmp_path, monkeypatch, sets, needles):
    monkeypatch.chdir(tmp_path)
    args = ["run", "vibrated", "--quiet", "--out", tmp_path / "p.nc"]
    for s in sets:
        args += [s] if s.startswith("-") or not "=" in s else ["--set", s]
    code, _, err = invoke(*args)
    one_line_error(code, err, *needles)
    assert not list(tmp_path.iterdir())  # no output, no checkpoint, no lock


def test_dry_run_prints_the_estimate_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = invoke("run", "vibrated", "--dry-run")
    assert code == 0, err
    # the bound: a run goes on until periodic, up to vibration.max_cycles = 120 (12 s at 840 Hz)
    assert "10081 output frames" in out and "solver steps" in out and "memory" in out and "disk" in out
    assert "nothing run" in out
    code, out, err = invoke("run", "vibrated", "--dry-run", "--set", "grid.nz=10000")
    one_line_error(code, err, "estimated memory", "grid.nz")
    assert "grid 5 x 10000" in out  # the estimate is shown before the refusal
    code, out, err = invoke("run", "vibrated", "--dry-run", "--set", "grid.nz=10000", "--allow-large")
    assert code == 0, err
    assert not list(tmp_path.iterdir())


def test_estimate_against_a_real_run(tmp_path):
    """Frames exact; steps estimated high but within 2.5x; output size within 25 %."""
    from granflow.config import load_config
    from granflow.scenarios.api import run_to_file
    from granflow.scenarios.estimate import estimate_run

    # max_cycles = cycles: the run is not extended, so its length is the estimate's bound
    # (3 cycles: the least in which period 1 can be confirmed, the last three agreeing)
    for scenario, sets in (("vibrated", ["vibration.cycles=3", "vibration.max_cycles=3",
                                         "vibration.periodic_tolerance=1", "grid.nz=81"]),
                           ("freefall", ["freefall.fall_time=0.1", "grid.nz=321"])):
        cfg = load_config(scenario, sets)
        est = estimate_run(cfg)
        out = tmp_path / f"{scenario}.nc"
        _, ds = run_to_file(scenario, overrides=sets, out=out, progress=False, say=lambda s: None)
        assert est.frames == ds.sizes["time"]
        steps = ds.attrs["steps"]
        assert steps <= est.steps <= 2.5 * steps, (scenario, steps, est.steps)
        size = out.stat().st_size
        assert 0.75 * size <= est.output_bytes <= 1.25 * size, (scenario, size, est.output_bytes)


def test_work_budget_is_enforced_while_running():
    """The estimate can be low (a stiff config); the budget still holds while running."""
    import math

    from granflow.config import load_config
    from granflow.errors import GranflowError
    from granflow.scenarios.api import WorkBudget
    from granflow.scenarios.estimate import Budget
    from granflow.scenarios.runner import run

    cfg = load_config("vibrated", ["vibration.cycles=1", "grid.nz=41", "solver.time_scheme=extrap2"])
    # 100 steps of 3 Euler sub-steps (extrap2 counts its sub-steps); the run takes ~300 steps
    budget = Budget(max_cell_steps=100 * 3 * 5 * 41)
    with pytest.raises(GranflowError, match="work budget after 101 steps"):
        run(cfg, observers=[WorkBudget(budget, cfg)])
    assert WorkBudget(Budget(max_cell_steps=100 * 5 * 41),
                      load_config("vibrated", ["solver.time_scheme=euler"])).max_steps == pytest.approx(100 / 321 * 41)
    assert WorkBudget(Budget(max_cell_steps=1, allow_large=True), cfg).max_steps == math.inf


def test_second_writer_is_refused_and_stale_lock_taken(tmp_path):
    from granflow.atomic import lock_path, output_lock

    out = tmp_path / "v.nc"
    args = ["run", "vibrated", "--quiet", "--set", "vibration.cycles=1", "--set", "grid.nz=41",
            "--out", out]
    with output_lock(out):  # another writer holds it (this process is alive)
        code, _, err = invoke(*args)
        one_line_error(code, err, "being written by another granflow process")
        assert not out.exists()
    assert not lock_path(out).exists()
    # a lock whose writer is gone (a pid that does not run) is stale: taken over
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    lock_path(out).write_text(dead + "\n")
    code, _, err = invoke(*args)
    assert code == 0, err
    assert out.exists() and not lock_path(out).exists()


def test_output_under_a_regular_file(tmp_path):
    (tmp_path / "afile").write_text("x")
    code, _, err = invoke("run", "vibrated", "--out", tmp_path / "afile" / "x.nc")
    one_line_error(code, err, "is a file, not a folder")
    code, _, err = invoke("fields", tmp_path / "t.parquet", "--out", tmp_path / "afile" / "f.nc")
    one_line_error(code, err, "is a file, not a folder")


@pytest.mark.parametrize("command", ["run", "plot", "dem", "fields", "track", "sweep", "reproduce"])
def test_help_has_an_example_units_and_defaults(command):
    code, out, _ = invoke(command, "--help")
    assert code == 0
    flat = " ".join(out.split())
    assert f"Example: granflow {command}" in flat
    if command == "fields":
        for opt in ("--diameter", "--cell-width", "--cell-height", "--frame-rate"):
            assert opt in flat
        assert flat.count("[mm]") >= 3 and "[Hz]" in flat
    if command == "run":
        assert "default: the preset's, new" in flat and "[MB] [default: 2000.0]" in flat
    if command == "track":
        assert "ball diameter [mm] [default: 3.175]" in flat


def test_reproduce_summary_line_printed_once(monkeypatch, tmp_path):
    """The CLI prints the verdicts; the one 'wrote ... summary.json' line is reproduce's own."""
    import granflow.compare.reproduce as rp

    def fake(out, repeats, quick, workers, extra=None, overlay=None):
        print(f"wrote '{out}/summary.json' and '{out}/report.html' in 0.1 s", file=sys.stderr)
        return {"verdicts": [{"status": "confirmed", "title": "t"}]}

    monkeypatch.setattr(rp, "reproduce", fake)
    code, out, err = invoke("reproduce", "--quick", "--out", tmp_path / "r")
    assert code == 0
    assert (out + err).count("summary.json") == 1


def test_frames_side_files_skipped_by_fields(tmp_path):
    from granflow.tracks import main_tracks_files, side_file_of

    for n in ("repeat-0000.parquet", "repeat-0000.frames.parquet", "lonely.frames.csv"):
        (tmp_path / n).write_text("")
    paths = sorted(tmp_path.iterdir())
    assert side_file_of(tmp_path / "repeat-0000.frames.parquet") == tmp_path / "repeat-0000.parquet"
    assert side_file_of(tmp_path / "repeat-0000.parquet") is None
    # the side file with its main file is dropped; one without it is kept (its own error)
    assert main_tracks_files(paths) == [tmp_path / "lonely.frames.csv", tmp_path / "repeat-0000.parquet"]


def test_compile_notice_only_when_compiling(tmp_path):
    from granflow.scenarios.compiling import kernels_will_compile

    code, _, err = invoke("run", "vibrated", "--quiet", "--set", "vibration.cycles=1", "--set",
                          "grid.nz=41", "--out", tmp_path / "w.nc")
    assert code == 0, err
    assert not kernels_will_compile()  # compiled or cached now
    code, _, err = invoke("run", "vibrated", "--quiet", "--set", "vibration.cycles=1", "--set",
                          "grid.nz=41", "--out", tmp_path / "w2.nc")
    assert "compiling" not in err


def test_sweep_points_estimated_before_any_runs(tmp_path):
    sw = tmp_path / "s.toml"
    sw.write_text('base = "vibrated"\n[grid]\n"grid.nz" = [41, 10000]\n')
    code, _, err = invoke("sweep", sw, "--out", tmp_path / "out", "--quiet")
    one_line_error(code, err, "sweep point", "estimated memory", "--max-memory")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]  # nothing started
    sw.write_text('base = "vibrated"\n[grid]\n"vibration.noise_seed" = [0, 99999999999999999999]\n')
    code, _, err = invoke("sweep", sw, "--out", tmp_path / "out", "--quiet")
    one_line_error(code, err, "vibration.noise_seed", "9223372036854775807")


def test_dem_dry_run_estimate(tmp_path, monkeypatch):
    """Frames as the protocol makes them (12 cycles of 0.1 s at 840 Hz from t = 0: 1009), no LAMMPS run."""
    monkeypatch.chdir(tmp_path)
    code, out, err = invoke("dem", "vibrated", "--repeats", "4", "--dry-run")
    assert code == 0, err
    assert "4 repeat(s) of 1009 frames x 85 balls" in out and "steps each" in out
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("sets,needle", [
    (["vibration.cycles=5", "vibration.max_cycles=4"], "vibration.max_cycles = 4 must be >= vibration.cycles = 5"),
    (["solver.net_budget_warn=0.1"], "solver.net_budget_warn = 0.1 must be <= solver.net_budget_fail"),
    (["solver.fringe_budget_fail=0.001"], "solver.fringe_budget_warn = 0.01 must be <= solver.fringe_budget_fail"),
])
def test_run_config_checks_exit_2_with_one_line(sets, needle, tmp_path):
    args = ["run", "vibrated", "--quiet", "--out", tmp_path / "x.nc"]
    for s in sets:
        args += ["--set", s]
    code, out, err = invoke(*args)
    assert code == 2 and needle in err and err.strip().count("\n") == 0 and "Traceback" not in err
    assert not (tmp_path / "x.nc").exists()


def test_periodicity_lines_name_period_cycles_and_lag():
    from granflow.cli import periodicity_lines

    a = {"period_cycles": 2, "cycles_used": 17, "periodicity_change": 0.5,
         "periodicity_change_period": 0.0033, "config__vibration__periodic_tolerance": 0.01,
         "period_first_cycle": 15, "period_takeoff_phase": [0.1724, float("nan")],
         "period_landing_phase": [1.5, float("nan")]}
    lines = periodicity_lines(a)
    assert lines[0].startswith("period 2 after 17 cycles: change of nu from 2 cycles back 0.33 %")
    assert "tolerance 1 %" in lines[0] and "from the cycle before 50.0 %" in lines[0]
    assert lines[1] == "  cycle 15 (1 of 2): take-off 0.1724, landing 1.5000"
    assert lines[2].startswith("  cycle 16 (2 of 2): no take-off")
    one = periodicity_lines({"period_cycles": 1, "cycles_used": 13, "periodicity_change": 0.0081,
                             "config__vibration__periodic_tolerance": 0.01})
    assert one == ["period 1 after 13 cycles: change of nu from 1 cycle back 0.81 % of its range (tolerance 1 %)"]
    assert periodicity_lines({"period_cycles": 0, "cycles_used": 1}) == []
