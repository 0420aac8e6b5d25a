"""Suite-wide test support.

- Under CI (GRANFLOW_CI=1, set by .ci/run) a skipped test is a failure: the fast set needs
  LAMMPS, Chromium and a mountable tmpfs; where one is missing a test skips on a developer's
  machine, but CI must not pass without having run it (docs/testing.md).
- Shared checks of granflow's output files: the IOOS compliance-checker (CF suite, offline)
  and a strict JSON parser, used by the output tests of runs, fields, sweeps and reproduce."""

from __future__ import annotations

import json
import os
import socket
import warnings
from pathlib import Path

import pytest

#: the CF suite's version: the one granflow declares (granflow.atomic.CF_CONVENTIONS)
CF_SUITE = "cf:1.10"

#: what the checker reports and granflow argues away (docs/decisions.md, "CF outputs"):
#: ``time`` is elapsed time in s from an event of the experiment (the gravity flip, the
#: drive's start), not an instant of a calendar; CF §4.4 wants "<unit> since <date>", and a
#: made-up date would make xarray decode the axis into datetimes for every reader.
ARGUED_AWAY = (
    ("§4.4 Time Coordinate", "time does not have correct time units"),
    ("§5.1 Independent Latitude, Longitude, Vertical, and Time Axes",
     "Coordinate variable 'time' should have standard_name='time'"),
)


def _offline_connect(*args, **kwargs):
    raise OSError("network disabled during the compliance check")


def compliance_messages(path: str | Path, monkeypatch) -> list[tuple[int, str, str]]:
    """(priority, section, message) of every failed check of the CF suite on ``path``,
    run with sockets disabled; a checker that tried to fetch a standard-name table (it
    does when ``standard_name_vocabulary`` names a version it has not packaged) fails."""
    from compliance_checker.runner import CheckSuite  # the test extra has it: missing is an error

    monkeypatch.setattr(socket.socket, "connect", _offline_connect)
    cs = CheckSuite()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cs.load_all_available_checkers()  # (its IOOS SOS checkers warn that they are deprecated)
        ds = cs.load_dataset(str(path))
        groups, errors = cs.run_all(ds, [CF_SUITE], skip_checks=[])[CF_SUITE]
        ds.close()
    fetch = [str(w.message) for w in caught if "standard name table" in str(w.message).lower()]
    assert not fetch, fetch
    assert not errors, f"the checker itself failed on {path}: {errors}"
    out: list[tuple[int, str, str]] = []

    def walk(r):
        for c in r.children or ():
            walk(c)
        v = r.value
        ok = v if isinstance(v, bool) else v[0] == v[1]
        if not ok:
            out.extend((r.weight, r.name, m) for m in r.msgs)

    for g in groups:
        walk(g)
    return sorted(set(out))


def unexplained(messages, also=()) -> list[tuple[int, str, str]]:
    """The messages that are not argued away (ARGUED_AWAY plus ``also``)."""
    allowed = ARGUED_AWAY + tuple(also)
    return [m for m in messages if not any(m[1] == sec and m[2].startswith(txt) for sec, txt in allowed)]


@pytest.fixture
def cf_check(monkeypatch):
    """``cf_check(path, also=())`` -> the compliance-checker's unexplained messages."""
    return lambda path, also=(): unexplained(compliance_messages(path, monkeypatch), also)


@pytest.fixture
def cf_messages(monkeypatch):
    """``cf_messages(path)`` -> every failed check of the CF suite (``compliance_messages``)."""
    return lambda path: compliance_messages(path, monkeypatch)


def _no_constant(c):
    raise ValueError(f"non-standard JSON constant {c}")


def strict_json(path: str | Path):
    """Parse a JSON file rejecting NaN, Infinity and -Infinity (RFC 8259 has none)."""
    return json.loads(Path(path).read_text(encoding="utf-8"), parse_constant=_no_constant)


@pytest.fixture(name="strict_json")
def strict_json_fixture():
    return strict_json


STRICT = os.environ.get("GRANFLOW_CI") == "1"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    if STRICT and rep.skipped and not hasattr(rep, "wasxfail"):
        reason = rep.longrepr[2] if isinstance(rep.longrepr, tuple) else str(rep.longrepr)
        rep.outcome = "failed"
        rep.longrepr = f"skipped under GRANFLOW_CI=1, which makes a skip a failure: {reason}"
