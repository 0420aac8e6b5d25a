import os
import subprocess
import sys
from pathlib import Path

import pytest

GRANFLOW = [sys.executable, "-m", "granflow.cli"]


def run_reproduce(out: Path, *args: str, timeout: float = 2400):
    env = dict(os.environ, COLUMNS="120")
    return subprocess.run(GRANFLOW + ["reproduce", "--out", str(out), *args], capture_output=True,
                          text=True, timeout=timeout, env=env)


@pytest.fixture(name="run_reproduce")
def run_reproduce_fixture():
    return run_reproduce


@pytest.fixture(scope="session")
def quick_run(tmp_path_factory):
    """One ``granflow reproduce --quick`` into a fresh folder (shared by the end-to-end and browser tests)."""
    pytest.importorskip("lammps")
    out = tmp_path_factory.mktemp("reproduce") / "quick"
    # Compile the continuum kernels into numba's cache first, so that this run and the
    # tests' reruns all take the cached build: a process that compiles the kernels itself
    # computes different round-off than one that loads them (main on 2026-12-22, `granflow
    # run vibrated --bc old`, 3 cycles: rho differs by 1.8e-5 and the step count by 12;
    # docs/testing.md, "Compiled versus cached kernels"), and the rerun test compares to 1e-9.
    warm = subprocess.run(GRANFLOW + ["run", "freefall", "--bc", "old", "--quiet",
                                      "--out", str(out.parent / "warm-up.nc")],
                          capture_output=True, text=True, timeout=2400)
    assert warm.returncode == 0, warm.stderr[-3000:]
    r = run_reproduce(out, "--quick")
    assert r.returncode == 0, r.stderr[-3000:]
    return out, r
