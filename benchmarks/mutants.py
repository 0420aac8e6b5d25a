"""Mutation score (mutmut 3) of the modules that decide results, module group by group.

    .venv/bin/python benchmarks/mutants.py                 # every group
    .venv/bin/python benchmarks/mutants.py verdict drive   # some groups
    .venv/bin/python benchmarks/mutants.py --max-children 1 fields
    .venv/bin/python benchmarks/mutants.py --survivors drive   # retest last run's survivors

Each group mutates its modules and runs only the fast tests listed for it (mutmut then runs,
per mutant, the subset of those that execute the mutated function). A group runs in its own
scratch directory ``.mutmut/<group>/`` (symlinks to src, tests, examples and a pyproject.toml
whose ``[tool.mutmut]`` names the group's files and tests), so the groups keep separate
results and a rerun only retests what changed. Prints per group: mutants, killed, survived,
score = killed / (killed + survived) (timeouts count as killed, as in mutmut), and the
surviving mutants' names (``cd .mutmut/<group> && mutmut show NAME`` shows the diff).

The sweep driver's group (sweep/run.py) runs only the pure bookkeeping tests
(tests/sweep/test_run_units.py): the end-to-end tests start dask clusters (minutes per
mutant here, and in mutmut's forked workers an interrupted test leaves scheduler processes
behind that mutmut waits for; with them the group would need ``process_isolation =
"spawn"``), so run_point, run_sweep and _client count as "no tests".
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MUTMUT = Path(sys.executable).with_name("mutmut")

GROUPS: dict[str, tuple[list[str], list[str], dict]] = {
    "signal": (["signal.py"],
               ["tests/test_signal.py", "tests/test_promises_signal_drive.py", "tests/test_drive.py",
                "tests/test_promises_events.py"], {}),
    "drive": (["drive.py"],
              ["tests/test_drive.py", "tests/test_promises_signal_drive.py", "tests/test_drive_values.py"], {}),
    "observables": (["observables.py", "analysis.py"],
                    ["tests/test_promises_events.py", "tests/compare/test_reproduce_units.py",
                     "tests/test_observables_promises.py", "tests/test_summary_promises.py",
                     "tests/test_observables_stats.py", "tests/test_observables_values.py",
                     "tests/scenarios/test_period_summary.py"], {}),
    "verdict": (["compare/verdict.py"],
                ["tests/compare/test_reproduce_units.py", "tests/compare/test_verdict_tolerances.py",
                 "tests/compare/test_verdict_texts.py"], {}),
    "fields": (["fields/voronoi.py", "fields/average.py", "fields/kinematics.py"],
               ["tests/fields/test_voronoi.py", "tests/fields/test_pipeline.py",
                "tests/fields/test_promises_fields.py", "tests/test_promises_signal_drive.py",
                "tests/fields/test_fast_paths.py", "tests/fields/test_average_units.py",
                "tests/fields/test_fields_values.py"], {}),
    "contact": (["particles/contact.py"],
                ["tests/particles/test_units.py", "tests/particles/test_contact_promises.py",
                 "tests/particles/test_contact_estimates.py"], {}),
    "hashing": (["hashing.py", "sweep/spec.py"],
                ["tests/test_hashing.py", "tests/sweep/test_spec.py", "tests/sweep/test_dem.py",
                 "tests/sweep/test_spec_values.py"], {}),
    # the pure bookkeeping tests only: tests/sweep/test_run.py runs continuum points on a dask
    # cluster (minutes per mutant on 2 shared cores); run_point, run_sweep and _client are
    # left to it and show as "no tests" here
    "sweep_run": (["sweep/run.py"], ["tests/sweep/test_run_units.py"], {}),
}

# Tests of a group's files left out of its runs: end-to-end ones that are redundant for killing
# (the unit tests listed kill what they kill) and cost seconds per mutant, or start processes
# (a process pool, a CLI subprocess that imports the installed tree, not the mutated one).
DESELECT: dict[str, list[str]] = {
    "fields": ["tests/fields/test_pipeline.py::test_cli_error_is_one_line_exit_2",
               "tests/fields/test_pipeline.py::test_repeats_combine_and_file_written",
               "tests/fields/test_promises_fields.py::test_tracking_with_a_wrong_calibration_fails_the_accuracy_check"],
}

# Case changes of string literals (message text) are not run: every literal still gets
# mutmut's 'XX...XX' mutant, which fails wherever the text matters (keys, names, formats).
DISABLED = ["string.upper", "string.lower"]


def _toml_list(xs) -> str:
    return "[" + ", ".join(f'"{x}"' for x in xs) + "]"


def _prepare(group: str) -> Path:
    files, tests, extra = GROUPS[group]
    d = ROOT / ".mutmut" / group
    d.mkdir(parents=True, exist_ok=True)
    for name in ("src", "tests", "examples"):
        link = d / name
        if not link.exists():
            link.symlink_to(ROOT / name)
    text = (ROOT / "pyproject.toml").read_text()
    text = re.sub(r"\n# Mutation testing.*?(?=\n\[(?!tool\.mutmut)|\Z)", "", text, flags=re.S)
    text = re.sub(r"\n\[tool\.mutmut\].*?(?=\n\[|\Z)", "", text, flags=re.S)
    tests = [t for t in tests if (ROOT / t).exists()]
    cfg = ["", "[tool.mutmut]", 'source_paths = ["src/"]', 'also_copy = ["examples/"]',
           f"only_mutate = {_toml_list('src/granflow/' + f for f in files)}",
           f"pytest_add_cli_args_test_selection = {_toml_list(tests)}",
           "pytest_add_cli_args = " + _toml_list(["-m", "not slow", "-p", "no:cacheprovider", "-q", "-x"]
                                                  + [f"--deselect={t}" for t in DESELECT.get(group, [])]),
           f"disable_mutation_types = {_toml_list(DISABLED)}"]
    cfg += [f'{k} = "{v}"' for k, v in extra.items()]
    (d / "pyproject.toml").write_text(text + "\n".join(cfg) + "\n")
    tomllib.loads((d / "pyproject.toml").read_text())  # must stay valid TOML
    return d


def _results(d: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run([str(MUTMUT), "results", "--all", "true"], cwd=d, env=env,
                       capture_output=True, text=True)
    out = {}
    for line in r.stdout.splitlines():
        if ":" in line:
            name, status = line.rsplit(":", 1)
            out[name.strip()] = status.strip()
    return out


def run_group(group: str, max_children: int, survivors: bool = False) -> dict:
    d = _prepare(group)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # mutants/src must win
    t0 = time.perf_counter()
    names = []
    saved = d / "results.json"  # the group's last complete statuses (mutmut forgets the
    prev = json.loads(saved.read_text()) if saved.exists() else _results(d)  # unnamed ones)
    if survivors:  # only the mutants that survived the group's last run (after new tests)
        names = [n for n, s in prev.items() if s == "survived"]
        if not names:
            print(f"{group:12s} no survivors recorded: run the whole group first")
            return {"group": group, "killed": 0, "survived": 0, "other": {}}
    log = d / "run.log"
    with open(log, "w") as fh:
        subprocess.run([str(MUTMUT), "run", "--max-children", str(max_children), *names], cwd=d,
                       env=env, stdout=fh, stderr=subprocess.STDOUT)
    res = _results(d)
    if survivors:  # the mutants not rerun keep their last status
        res = {n: (st if n in names else prev.get(n, st)) for n, st in res.items()}
    saved.write_text(json.dumps(res, indent=0, sort_keys=True))
    counts: dict[str, int] = {}
    for s in res.values():
        counts[s] = counts.get(s, 0) + 1
    killed = counts.get("killed", 0) + counts.get("timeout", 0)
    survived = counts.get("survived", 0)
    done = killed + survived
    score = killed / done if done else float("nan")
    other = {k: v for k, v in counts.items() if k not in ("killed", "timeout", "survived")}
    print(f"{group:12s} {len(res):5d} mutants  killed {killed:5d}  survived {survived:4d}  "
          f"score {100 * score:5.1f} %  other {other}  [{time.perf_counter() - t0:.0f} s]")
    for name, s in sorted(res.items()):
        if s == "survived":
            print(f"    survived: {name}")
    return {"group": group, "killed": killed, "survived": survived, "other": other}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("groups", nargs="*", help=f"groups (default all): {', '.join(GROUPS)}")
    ap.add_argument("--max-children", type=int, default=2)
    ap.add_argument("--survivors", action="store_true",
                    help="rerun only the mutants that survived the group's last run (the others "
                         "keep their result: new tests only kill more)")
    a = ap.parse_args()
    unknown = set(a.groups) - set(GROUPS)
    if unknown:
        ap.error(f"unknown group(s): {', '.join(sorted(unknown))}")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; mutmut {MUTMUT}")
    rows = [run_group(g, a.max_children, a.survivors) for g in (a.groups or GROUPS)]
    k = sum(r["killed"] for r in rows)
    s = sum(r["survived"] for r in rows)
    if k + s:
        print(f"total: killed {k}, survived {s}, score {100 * k / (k + s):.1f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
