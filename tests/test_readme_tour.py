"""The README's quick tour, run from the README text itself (so that it cannot drift).

The ```bash block under "## Quick tour" is parsed, and each line runs with bash in a fresh
folder (holding a copy of ``examples/``), with ``.venv/bin/granflow`` a wrapper around the
interpreter running the tests. Three variants:

- ``test_quick_tour_ci`` (fast set): in-process (``granflow.cli.app``, the console
  script's entry point; globs expanded as bash does), every line with the commands' own
  options that make it small appended (typer takes the last value of a repeated option),
  except that the ``dem`` line's LAMMPS repeats are replaced by two synthetic repeats
  written in the tracks format to the same folder (so the ``fields`` line's glob meets real
  side files), and the ``sweep`` line (a dask cluster) is left to the slow variants;
- ``test_quick_tour_fast`` (slow): every line in bash with the venv's granflow, small
  options, the sweep on a two-point copy of the example;
- ``test_quick_tour_as_written`` (slow): the lines exactly as written.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import xarray as xr

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"

#: options appended per command in the fast variant (the commands' own flags)
FAST = {
    "run": ["--set", "grid.nz=41", "--quiet"],
    "dem": ["--repeats", "2", "--set", "dem.cycles=5", "--set", "dem.settle_time=0.02",
            "--set", "cell.n_balls=20"],
    "sweep": ["--quiet", "--workers", "1"],
}


def tour_lines() -> list[str]:
    text = README.read_text(encoding="utf-8")
    section = text.split("## Quick tour", 1)[1]
    block = re.search(r"```bash\n(.*?)```", section, re.S)
    assert block, "no ```bash block under '## Quick tour' in README.md"
    lines = [re.sub(r"\s+#.*$", "", ln).strip() for ln in block.group(1).splitlines()]
    return [ln for ln in lines if ln]


def prepare(tmp: Path) -> dict:
    shutil.copytree(ROOT / "examples", tmp / "examples")
    bindir = tmp / ".venv" / "bin"
    bindir.mkdir(parents=True)
    wrapper = bindir / "granflow"
    wrapper.write_text(f"#!/bin/sh\nexec {sys.executable} -m granflow.cli \"$@\"\n")
    wrapper.chmod(0o755)
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + env.get("PYTHONPATH", "")
    return env


def synthetic_repeats(tmp: Path, line: str) -> None:
    """Two synthetic vibrated repeats in the tracks format, in the dem line's --out folder."""
    from granflow.fields.synthetic import vibrated_tracks
    from granflow.tracks import write_tracks

    words = line.split()
    folder = tmp / words[words.index("--out") + 1]
    folder.mkdir(parents=True, exist_ok=True)
    for k in range(2):
        tr, fr, meta, _ = vibrated_tracks(n=20, cycles=6, seed=k)  # 4 transient cycles are dropped
        write_tracks(folder / f"repeat-{k:04d}.parquet", tr, meta, fr)


def run_tour(tmp: Path, fast: bool, ci: bool = False) -> list[str]:
    env = prepare(tmp)
    lines = tour_lines()
    assert lines and all(ln.startswith(".venv/bin/granflow ") for ln in lines), lines
    if fast:  # the same sweep file name, with two points of one cycle
        p = tmp / "examples" / "flight-time-vs-gamma.toml"
        text = p.read_text()
        text = re.sub(r'"vibration.cycles" = \d+', '"vibration.cycles" = 1', text)
        text = re.sub(r'"vibration.gamma" = \[[^\]]*\]', '"vibration.gamma" = [3.0]', text)
        p.write_text(text + '\n"grid.nz" = [41]\n' if "[grid]" in text else text)
    ran = []
    for line in lines:
        cmd = line.split()[1]
        if ci and cmd == "dem":
            synthetic_repeats(tmp, line)
            continue
        if ci and cmd == "sweep":
            continue
        full = line + (" " + " ".join(FAST.get(cmd, [])) if fast else "")
        p = subprocess.run(["bash", "-c", full], cwd=tmp, env=env, capture_output=True, text=True,
                           timeout=1800)
        assert p.returncode == 0, f"README tour line failed: {full}\n{p.stderr[-3000:]}"
        assert "Traceback" not in p.stderr, p.stderr
        ran.append(cmd)
    return ran


def check_outputs(tmp: Path) -> None:
    with xr.open_dataset(tmp / "vib-new.nc", engine="h5netcdf") as ds:
        assert ds.attrs["bc"] == "new" and ds.sizes["time"] > 10
    with xr.open_dataset(tmp / "vib-particles.nc", engine="h5netcdf") as ds:
        assert ds.attrs["n_repeats"] >= 2  # all repeats read, the side files skipped
    assert (tmp / "sweep-gamma" / "sweep.nc").exists()
    assert list(tmp.glob("vib-new*.png"))


def test_tour_block_is_found_and_uses_the_glob():
    """The parser finds the tour, and its fields line has the glob that also matches the
    per-frame side files (the failure this test guards against)."""
    lines = tour_lines()
    assert [ln.split()[1] for ln in lines][:3] == ["run", "run", "plot"]
    assert any("repeat-*.parquet" in ln for ln in lines if ln.split()[1] == "fields")


def test_quick_tour_ci(tmp_path, monkeypatch):
    import glob
    import shlex

    from typer.testing import CliRunner

    from granflow.cli import app

    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    ran = []
    for line in tour_lines():
        words = shlex.split(line)
        assert words[0] == ".venv/bin/granflow", line
        cmd = words[1]
        if cmd == "dem":
            synthetic_repeats(tmp_path, line)
            continue
        if cmd == "sweep":
            continue
        args = []
        for w in words[1:] + FAST.get(cmd, []):
            args += sorted(glob.glob(w)) if any(c in w for c in "*?[") else [w]
        r = CliRunner().invoke(app, args)
        assert r.exit_code == 0, f"README tour line failed: {line}\n{r.stderr}\n{r.exception!r}"
        ran.append(cmd)
    assert {"run", "plot", "fields"} <= set(ran) and not {"dem", "sweep"} & set(ran)
    with xr.open_dataset(tmp_path / "vib-particles.nc", engine="h5netcdf") as ds:
        assert ds.attrs["n_repeats"] == 2  # both repeats read, the side files skipped
    assert list(tmp_path.glob("vib-new*.png"))


@pytest.mark.slow
def test_quick_tour_fast(tmp_path):
    ran = run_tour(tmp_path, fast=True)
    assert {"run", "plot", "dem", "fields", "sweep"} <= set(ran)
    check_outputs(tmp_path)


@pytest.mark.slow
def test_quick_tour_as_written(tmp_path):
    run_tour(tmp_path, fast=False)
    check_outputs(tmp_path)
