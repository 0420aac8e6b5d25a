"""Suite-wide: under CI (GRANFLOW_CI=1, set by .ci/run) a skipped test is a failure.

The fast set needs LAMMPS, Chromium and a mountable tmpfs; where one is missing a test
skips on a developer's machine, but CI must not pass without having run it
(docs/testing.md)."""

from __future__ import annotations

import os

import pytest

STRICT = os.environ.get("GRANFLOW_CI") == "1"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    if STRICT and rep.skipped and not hasattr(rep, "wasxfail"):
        reason = rep.longrepr[2] if isinstance(rep.longrepr, tuple) else str(rep.longrepr)
        rep.outcome = "failed"
        rep.longrepr = f"skipped under GRANFLOW_CI=1, which makes a skip a failure: {reason}"
