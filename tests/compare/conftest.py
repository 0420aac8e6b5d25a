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
    r = run_reproduce(out, "--quick")
    assert r.returncode == 0, r.stderr[-3000:]
    return out, r
