"""reproduce's calibrated rows: verdicts of the calibrated continuum beside the paper's-e0 ones,
and what happens when the overlay does not fit the DEM config."""

import copy

from granflow.compare.report import build_html
from granflow.compare.reproduce import _clean, calibrated_section
from granflow.compare.verdict import Thresholds, verdicts
from granflow.particles.calibrate import Overlay

from test_reproduce_units import _good_summary  # noqa: E402 - the same synthetic numbers


def _with_paper_verdicts():
    s = copy.deepcopy(_good_summary())
    s["new"]["vibrated"]["takeoff_phase"] = 0.16  # paper's e0: the new condition takes off early
    s["verdicts"] = verdicts(s)
    return s


OK = Overlay("steel.toml", True, {"material.e0": 0.82, "wall.e_w": 0.9}, "ok", "abc", "abc")


def test_calibrated_verdicts_are_computed_on_the_calibrated_rows_and_keep_the_paper_ones(monkeypatch):
    s = _with_paper_verdicts()
    paper = copy.deepcopy(s["verdicts"])
    cal = {"new": copy.deepcopy(_good_summary()["new"]), "old": copy.deepcopy(_good_summary()["old"])}
    # field distances need datasets (tested in test_reproduce_units): stubbed out here
    import granflow.compare.reproduce as R

    seen = []
    monkeypatch.setattr(R, "field_comparison", lambda runs, scen: seen.append((scen, sorted(runs))) or {})
    runs = {sc: {"experiment": None, "new calibrated": None, "old calibrated": None} for sc in R.SCENARIOS}
    sec = calibrated_section(s, runs, cal, OK, Thresholds())
    assert seen == [(sc, ["experiment", "new", "old"]) for sc in R.SCENARIOS]
    st = {v["claim"]: v["status"] for v in sec["verdicts"]}
    assert st["vibrated_new"] == "confirmed"  # the calibrated rows take off at 0.27 (particles 0.25)
    assert {v["claim"]: v["status"] for v in s["verdicts"]}["vibrated_new"] == "not confirmed"
    assert s["verdicts"] == paper  # the paper's-e0 verdicts are untouched
    assert sec["agreement"]["new_minus_experiment"]["vibrated"]["takeoff_phase"] == \
        _good_summary()["new"]["vibrated"]["takeoff_phase"] - 0.25
    assert sec["available"] and sec["overrides"] == OK.overrides
    s["calibrated"] = sec
    text = build_html(_clean(s), {})
    assert "calibrated (material.e0 = 0.82, wall.e_w = 0.9)" in text
    assert "continuum, new BC, calibrated" in text


def test_an_overlay_of_another_dem_leaves_the_calibrated_rows_unavailable():
    s = _with_paper_verdicts()
    bad = Overlay("steel.toml", False, {}, "calibration overlay 'steel.toml' was measured on another DEM config",
                  "k1", "k2")
    sec = calibrated_section(s, {}, {"new": {}, "old": {}}, bad, Thresholds())
    assert not sec["available"] and "new" not in sec and "old" not in sec
    assert [v["claim"] for v in sec["verdicts"]] == [v["claim"] for v in s["verdicts"]]
    assert {v["status"] for v in sec["verdicts"]} == {"unavailable"}
    assert "another DEM config" in sec["verdicts"][0]["checks"][0]["text"]
    s["calibrated"] = sec
    text = build_html(_clean(s), {})
    assert "Calibrated rows unavailable" in text and "another DEM config" in text
