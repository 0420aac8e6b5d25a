"""End to end: ``granflow reproduce --quick`` writes everything, and a rerun reuses it."""

import json
import time

import pytest

from granflow.compare.verdict import Thresholds, verdicts

KEYS = ("takeoff_phase", "landing_phase", "flight_fraction", "min_a_b", "t50", "t90")


def _stages(out):
    s = json.loads((out / "summary.json").read_text())
    return {r["stage"]: r["status"] for r in s["metadata"]["stages"]}, s


@pytest.mark.dem
def test_outputs_are_strict_json_and_cf(quick_run, strict_json, cf_check):
    """Every JSON reproduce writes (summary, tracks sidecars) parses strictly; its continuum
    and fields files pass the CF suite (but for what tests/conftest.py argues away)."""
    out, _ = quick_run
    jsons = sorted(out.rglob("*.json"))
    assert len(jsons) >= 5  # summary + 2 x 2 sidecars
    for p in jsons:
        strict_json(p)
    ncs = sorted((out / "continuum").glob("*.nc")) + sorted((out / "fields").glob("*.nc"))
    assert len(ncs) == 10  # 4 continuum runs with the paper's e0, 4 calibrated, 2 particle fields
    for p in ncs:
        assert cf_check(p) == [], p


@pytest.mark.dem
def test_quick_run_writes_everything_and_rerun_reuses(quick_run, run_reproduce):
    out, r = quick_run
    text = (out / "summary.json").read_text()
    s = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    for src in ("experiment", "new", "old"):
        for scen in ("freefall", "vibrated"):
            assert set(KEYS) <= set(s[src][scen]), (src, scen)
    assert {"takeoff_phase", "landing_phase", "flight_fraction"} <= set(s["bouncing_ball"]["vibrated"])
    for scen, k in (("freefall", "t90"), ("vibrated", "takeoff_phase")):
        assert k in s["experiment"][scen]["stderr"]
        assert s["experiment"][scen]["n_repeats"] == 2
    m = s["metadata"]
    assert m["quick"] is True and m["repeats"] == 2 and m["dem_seed"] == 12345
    assert m["versions"]["lammps_engine"].startswith("LAMMPS")
    # the verdicts are those of the numbers in the file
    again = verdicts(json.loads(text, parse_constant=float), Thresholds(**s["thresholds"]))
    assert [v["status"] for v in again] == [v["status"] for v in s["verdicts"]]
    for v in s["verdicts"]:
        assert v["status"] in r.stdout
    # the calibrated rows: the checked-in steel overlay fits the default DEM (--quick changes
    # only run lengths, which are not in its key); the same claims, judged on the same particles
    cal = s["calibrated"]
    assert cal["available"] is True, cal["message"]
    assert [v["claim"] for v in cal["verdicts"]] == [v["claim"] for v in s["verdicts"]]
    again = verdicts({"experiment": s["experiment"], "new": cal["new"], "old": cal["old"]},
                     Thresholds(**s["thresholds"]))
    assert [v["status"] for v in again] == [v["status"] for v in cal["verdicts"]]
    assert m["configs"]["continuum vibrated new calibrated"]["material"]["e0"] == cal["overrides"]["material.e0"]
    assert m["configs"]["continuum vibrated new"]["material"]["e0"] == 0.7
    for stem in ("spacetime", "flux", "a_b", "plate"):
        for ext in ("png", "pdf"):
            assert (out / "figures" / f"{stem}.{ext}").stat().st_size > 5000, (stem, ext)
    html = (out / "report.html").read_text()
    assert html.count("src='data:image/png;base64,") == 5
    for scen in ("freefall", "vibrated"):
        assert len(list((out / "dem" / scen).glob("repeat-????.parquet"))) == 2
        for bc in ("new", "old"):
            assert (out / "continuum" / f"{scen}-{bc}.nc").exists()
        assert (out / "fields" / f"{scen}.nc").exists()

    # rerun: a damaged continuum file is recomputed, everything else is reused
    (out / "continuum" / "vibrated-old.nc").write_bytes(b"not a netcdf file")
    t = time.perf_counter()
    r2 = run_reproduce(out, "--quick")
    assert r2.returncode == 0, r2.stderr[-3000:]
    st, s2 = _stages(out)
    assert st["continuum vibrated old"] == "ran"
    for k in ("continuum freefall new", "continuum freefall old", "continuum vibrated new",
              "continuum vibrated old calibrated", "continuum freefall new calibrated",
              "DEM freefall", "DEM vibrated", "fields freefall", "fields vibrated"):
        assert st[k] == "reused", k
    for src in ("experiment", "new", "old"):
        for scen in ("freefall", "vibrated"):
            for k in KEYS:
                a, b = s2[src][scen][k], s[src][scen][k]
                assert (a is None and b is None) or a == pytest.approx(b, rel=1e-9), (src, scen, k, a, b)
    assert time.perf_counter() - t < m["wall_seconds"]


def test_bad_options_are_one_line_errors(tmp_path, run_reproduce):
    r = run_reproduce(tmp_path / "x", "--repeats", "0")
    assert r.returncode == 2
    assert r.stderr.strip().startswith("granflow: error:") and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()
