"""Helpers for the fault tests (imported as ``faults_helpers``): real ``granflow`` processes (no mocks)."""

from __future__ import annotations

import datetime as dt
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

GRANFLOW = [sys.executable, "-m", "granflow.cli"]


def granflow(*args, cwd=None, timeout=120, check=False) -> subprocess.CompletedProcess:
    """Run ``granflow ARGS`` in a subprocess, capture output."""
    p = subprocess.run(GRANFLOW + [str(a) for a in args], cwd=cwd, capture_output=True, text=True,
                       timeout=timeout)
    if check and p.returncode != 0:
        raise AssertionError(f"granflow {' '.join(map(str, args))} failed ({p.returncode}):\n{p.stderr}")
    return p


def granflow_popen(*args, cwd=None) -> subprocess.Popen:
    return subprocess.Popen(GRANFLOW + [str(a) for a in args], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def assert_one_line_error(p: subprocess.CompletedProcess, *needles: str) -> str:
    """Exit code 2, no traceback, stderr's last non-progress line is one 'granflow: error:'."""
    err = p.stderr.strip()
    assert p.returncode == 2, f"exit code {p.returncode}, stderr:\n{err}"
    assert "Traceback" not in err, err
    lines = [ln for ln in err.splitlines() if ln.startswith("granflow: error:")]
    assert len(lines) == 1, err
    assert err.endswith(lines[0]), err  # the error is the last thing printed, on one line
    for n in needles:
        assert n.lower() in lines[0].lower(), lines[0]
    return lines[0]


def wait_for(cond, timeout: float, what: str, proc: subprocess.Popen | None = None, poll=0.02):
    t0 = time.monotonic()
    while not cond():
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"process ended ({proc.returncode}) before {what}: {proc.stderr.read()}")
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(poll)



def ensure_warm_cache():
    """Compile the numba kernels once (cache=True) so later timing-sensitive steps do not
    include compilation."""
    from granflow.config import load_config
    from granflow.scenarios.runner import run

    run(load_config("vibrated", ["vibration.cycles=1"]))


def toml_str(s: str) -> str:
    return json.dumps(s)  # JSON string escapes are valid TOML basic strings (mostly)


def toml_value_text(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return toml_str(v)
    if isinstance(v, (dt.date, dt.datetime, dt.time)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(toml_value_text(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_str(k)} = {toml_value_text(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))
