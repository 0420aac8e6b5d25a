"""Fixtures of the fault tests (helpers live in faults_helpers.py)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from faults_helpers import ensure_warm_cache


@pytest.fixture
def small_tmpfs(tmp_path):
    """A tiny tmpfs (disk-full tests); skipped where mounting is not allowed."""
    mounts = []

    def make(size: str = "64k") -> Path:
        d = tmp_path / f"tmpfs-{len(mounts)}"
        d.mkdir()
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(d)],
                           capture_output=True, text=True)
        if r.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here ({r.stderr.strip()}): disk-full test needs root")
        mounts.append(d)
        return d

    yield make
    for d in mounts:
        subprocess.run(["umount", "-l", str(d)], capture_output=True)


@pytest.fixture(scope="session")
def warm_numba():
    ensure_warm_cache()
