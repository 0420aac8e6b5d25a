"""The layering rule of docs/architecture.md, held by import-linter's contracts in pyproject.toml.

The contracts are checked on the installed source, and on a copy with one deliberately wrong
import, which must break them (so the check can fail).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import granflow

ROOT = Path(__file__).resolve().parents[1]
SRC = Path(granflow.__file__).resolve().parent
LINT = Path(sys.executable).with_name("lint-imports")


def lint(src_parent: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(src_parent))
    return subprocess.run([str(LINT), "--config", str(ROOT / "pyproject.toml"), "--no-cache"],
                          cwd=src_parent, env=env, capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def lint_available():
    if not LINT.exists():
        pytest.fail("lint-imports is missing: install the test extra (pip install -e '.[test]')")


def test_layers_contract_holds(lint_available):
    res = lint(SRC.parent)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-2000:]
    assert "BROKEN" not in res.stdout
    assert res.stdout.count("KEPT") == 3


@pytest.mark.parametrize("module, wrong_import, contract, reported", [
    # a lower layer learning about a higher one
    ("observables.py", "from granflow.compare import reproduce\n", "downward",
     "granflow.observables -> granflow.compare.reproduce"),
    ("continuum/closures.py", "import granflow.scenarios.runner\n", "downward",
     "granflow.continuum.closures -> granflow.scenarios.runner"),
    # compare (and sweep) below validate, which uses both
    ("compare/verdict.py", "from granflow.validate import matrix\n", "downward",
     "granflow.compare.verdict -> granflow.validate.matrix"),
    # the continuum reading the config
    ("continuum/kernels.py", "from granflow.config import RunConfig\n", "continuum",
     "granflow.continuum.kernels -> granflow.config"),
])
def test_a_wrong_import_breaks_the_contract(tmp_path, lint_available, module, wrong_import, contract,
                                            reported):
    copy = tmp_path / "granflow"
    shutil.copytree(SRC, copy, ignore=shutil.ignore_patterns("__pycache__"))
    target = copy / module
    target.write_text(wrong_import + target.read_text())
    res = lint(tmp_path)
    assert res.returncode != 0
    assert "BROKEN" in res.stdout
    broken = [line for line in res.stdout.splitlines() if line.endswith("BROKEN")]
    assert any(contract in line.lower() for line in broken), res.stdout[-2000:]
    assert reported in res.stdout
