"""The verdict texts quote the numbers and the comparison that decided them (issue 13):
every check's text, for a summary where all claims hold and one where every check fails
or lacks a number. The texts are the report's; a changed word or operator shows here."""

from test_reproduce_units import _good_summary

from granflow.compare.verdict import verdicts

GOOD = {
    ("freefall_new", "Free fall: the new condition follows the particles", "confirmed"): [
        ("t50: new 41.0 ms vs particles 42.0 ms, |difference| 1.0 ms <= tolerance 5.0 ms", True),
        ("t90: new 54.5 ms vs particles 54.0 ms, |difference| 0.5 ms <= tolerance 5.0 ms", True),
        ("no tension: min a_b new 0.000 g (particles 0.000 g) >= -0.05 g", True)],
    ("freefall_old", "Free fall: the old condition holds the layer to the lid (lags, pulls)", "confirmed"): [
        ("t90 lag: old 70.0 ms - particles 54.0 ms = 16.0 ms > 5.0 ms", True),
        ("tension: min a_b old -0.130 g < -0.05 g (particles 0.000 g)", True)],
    ("vibrated_new", "Vibrated: the new condition leaves the plate like the particles", "confirmed"): [
        ("take-off phase: new 0.270 vs particles' per-cycle mean 0.250 (± 0.010 s.e.; pooled n/a), |difference| 0.020 <= tolerance 0.050", True),
        ("landing phase: new 0.620 vs particles' per-cycle mean 0.600 (± 0.010 s.e.; pooled n/a), |difference| 0.020 <= tolerance 0.050", True),
        ("the layer leaves the plate: min/max of nu within 1 D of the plate new 0.000 < 0.1 (particles 0.020)", True)],
    ("vibrated_old", "Vibrated: the old condition sticks to the plate (no release, tension)", "confirmed"): [
        ("never releases: min/max of nu within 1 D of the plate old 0.150 >= 0.1", True),
        ("tension: min a_b old -0.200 g < -0.05 g (particles 0.000 g)", True)],
}

BAD = {
    "freefall_new": ("undetermined", [
        ("t50: new 50.0 ms vs particles 42.0 ms, |difference| 8.0 ms > tolerance 5.0 ms", False),
        ("t90: new n/a vs particles 54.0 ms, |difference| n/a not compared with tolerance 5.0 ms", None),
        ("no tension: min a_b new -0.200 g (particles 0.000 g) < -0.05 g", False)]),
    "freefall_old": ("not confirmed", [
        ("t90 lag: old 56.0 ms - particles 54.0 ms = 2.0 ms <= 5.0 ms", False),
        ("tension: min a_b old 0.000 g >= -0.05 g (particles 0.000 g)", False)]),
    "vibrated_new": ("undetermined", [
        ("take-off phase: new 0.400 vs particles' per-cycle mean 0.250 (± 0.010 s.e.; pooled n/a), |difference| 0.150 > tolerance 0.050", False),
        ("landing phase: new n/a vs particles' per-cycle mean 0.600 (± n/a s.e.; pooled n/a), |difference| n/a not compared with tolerance 0.050", None),
        ("the layer leaves the plate: min/max of nu within 1 D of the plate new 0.500 >= 0.1 (particles 0.020)", False)]),
    "vibrated_old": ("not confirmed", [
        ("never releases: min/max of nu within 1 D of the plate old 0.010 < 0.1", False),
        ("tension: min a_b old 0.000 g >= -0.05 g (particles 0.000 g)", False)]),
}


def _as_table(vs):
    return {(v["claim"], v["title"], v["status"]): [(c["text"], c["passed"]) for c in v["checks"]] for v in vs}


def test_texts_when_every_claim_holds():
    assert _as_table(verdicts(_good_summary())) == GOOD


def test_texts_when_every_check_fails_or_lacks_a_number():
    s = _good_summary()
    s["new"]["freefall"].update(t50=0.0500, t90=float("nan"), min_a_b=-0.2)
    s["old"]["freefall"].update(t90=0.0560, min_a_b=0.0)
    s["new"]["vibrated"].update(takeoff_phase=0.40, landing_phase=float("nan"), nu_plate_ratio=0.5)
    del s["experiment"]["vibrated"]["stderr"]["landing_phase"]
    s["old"]["vibrated"].update(nu_plate_ratio=0.01, min_a_b=0.0)
    got = {v["claim"]: (v["status"], [(c["text"], c["passed"]) for c in v["checks"]]) for v in verdicts(s)}
    assert got == BAD


# ------------------------------------------------------------ helpers of the verdict, by hand

import math  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402

from granflow.compare.verdict import agreement, closer, mean_sem_n, plate_emptying  # noqa: E402


def _plate_ds(D=2.5):
    nu = np.array([[0.2, 0.4, 9, 9, 9], [0.6, 0.6, 9, 9, 9], [np.nan, 0.8, 9, 9, 9]])
    attrs = {} if D is None else {"diameter_mm": D}
    return xr.Dataset({"nu": (("time", "z"), nu)}, coords={"time": [0.0, 1.0, 2.0], "z": [1.0, 2.0, 3.0, 4.0, 5.0]},
                      attrs=attrs)


def test_plate_emptying_by_hand():
    # within 1 D = 2.5 mm: z = 1, 2 -> profile [0.3, 0.6, 0.8]
    assert plate_emptying(_plate_ds()) == pytest.approx(
        {"nu_plate_min": 0.3, "nu_plate_max": 0.8, "nu_plate_ratio": 0.375})
    # 0.1 D selects no row: the lowest row alone -> [0.2, 0.6, nan]
    assert plate_emptying(_plate_ds(), 0.1) == pytest.approx(
        {"nu_plate_min": 0.2, "nu_plate_max": 0.6, "nu_plate_ratio": 1 / 3})
    # no diameter attribute: 3.175 mm -> z = 1, 2, 3 -> [3.2, 3.4, 4.9]
    r = plate_emptying(_plate_ds(None))
    assert r["nu_plate_min"] == pytest.approx(3.2) and r["nu_plate_max"] == pytest.approx(4.9)
    empty = _plate_ds()
    empty["nu"] = empty.nu * 0.0
    assert math.isnan(plate_emptying(empty)["nu_plate_ratio"])


def test_mean_sem_n_by_hand():
    m, se, n = mean_sem_n([1, 2, None, "x", float("nan"), 4])
    assert (m, n) == (pytest.approx(7 / 3), 3)
    assert se == pytest.approx(math.sqrt(7 / 3) / math.sqrt(3))  # sd^2 = (16/9 + 1/9 + 25/9) / 2
    m, se, n = mean_sem_n([5.0])
    assert (m, n) == (5.0, 1) and math.isnan(se)
    m, se, n = mean_sem_n([])
    assert n == 0 and math.isnan(m) and math.isnan(se)


def test_agreement_by_hand():
    ag = agreement(_good_summary())
    exp = {"new_minus_experiment": {
               "freefall": {"t50": -0.001, "t90": 0.0005, "min_a_b": 0.0},
               "vibrated": {"takeoff_phase": 0.02, "landing_phase": 0.02, "flight_fraction": 0.0, "min_a_b": 0.0}},
           "old_minus_experiment": {
               "freefall": {"t50": -0.0005, "t90": 0.016, "min_a_b": -0.13},
               "vibrated": {"takeoff_phase": -0.09, "landing_phase": -0.10, "flight_fraction": -0.01,
                            "min_a_b": -0.2}}}
    assert ag.keys() == exp.keys()
    for k in exp:
        for scen in exp[k]:
            assert {q: ag[k][scen][q] for q in exp[k][scen]} == pytest.approx(exp[k][scen], abs=1e-12), (k, scen)
        # the pooled events are differenced beside the per-cycle ones (NaN: none in this summary)
        assert all(math.isnan(ag[k]["vibrated"][q + "_pooled"])
                   for q in ("takeoff_phase", "landing_phase", "flight_fraction"))


def test_closer_by_hand():
    s = _good_summary()
    assert closer(s) == {"freefall": {"t50": "old", "t90": "new"},
                         "vibrated": {"takeoff_phase": "new", "landing_phase": "new"}}
    s["new"]["vibrated"]["takeoff_phase"], s["old"]["vibrated"]["takeoff_phase"] = 0.5, 0.0  # 0.25 both
    s["new"]["vibrated"]["landing_phase"] = float("nan")  # only old has a number
    s["old"]["freefall"]["t90"] = None  # only new has a number
    s["new"]["freefall"]["t50"] = s["old"]["freefall"]["t50"] = float("nan")  # neither
    assert closer(s) == {"freefall": {"t50": "n/a", "t90": "new"},
                         "vibrated": {"takeoff_phase": "tie", "landing_phase": "old"}}


# ------------------------------------------------------------ edges: exact ties, missing parts


def _st(s):
    return {v["claim"]: v["status"] for v in verdicts(s)}


def test_exact_ties_at_each_threshold():
    s = _good_summary()
    s["experiment"]["freefall"].update(t50=0.0, t90=0.0, stderr={})
    s["new"]["freefall"].update(t50=0.005, t90=-0.005, min_a_b=-0.05)  # |d| == 5 ms, a_b == -0.05
    s["old"]["freefall"].update(t90=0.005, min_a_b=-0.05)  # lag == 5 ms is not a lag; -0.05 not tension
    s["experiment"]["vibrated"].update(takeoff_phase=0.0, landing_phase=0.0, stderr={})
    s["new"]["vibrated"].update(takeoff_phase=0.05, landing_phase=-0.05, nu_plate_ratio=0.1)
    s["old"]["vibrated"].update(nu_plate_ratio=0.1, min_a_b=-0.05)
    v = {x["claim"]: [c["passed"] for c in x["checks"]] for x in verdicts(s)}
    assert v["freefall_new"] == [True, True, True]
    assert v["freefall_old"] == [False, False]
    # |difference| == 0.05 exactly: inside
    assert v["vibrated_new"] == [True, True, False]  # ratio 0.1 is not below 0.1
    assert v["vibrated_old"] == [True, False]  # ratio 0.1 never released; -0.05 not tension


def test_missing_numbers_are_undetermined_everywhere():
    for src, scen, key, claim in [("experiment", "freefall", "t50", "freefall_new"),
                                  ("new", "freefall", "min_a_b", "freefall_new"),
                                  ("old", "freefall", "min_a_b", "freefall_old"),
                                  ("experiment", "vibrated", "landing_phase", "vibrated_new"),
                                  ("new", "vibrated", "nu_plate_ratio", "vibrated_new"),
                                  ("old", "vibrated", "nu_plate_ratio", "vibrated_old"),
                                  ("old", "vibrated", "min_a_b", "vibrated_old")]:
        s = _good_summary()
        s[src][scen][key] = float("nan")
        st = _st(s)
        assert st[claim] == "undetermined", (src, scen, key)
        assert all(x == "confirmed" for c, x in st.items() if c != claim)
    # the old run's t90 missing with the particles' present counts as a lag, not missing
    s = _good_summary()
    s["experiment"]["freefall"]["t90"] = float("nan")
    assert _st(s)["freefall_old"] == "undetermined"


def test_missing_sections_do_not_break_the_verdict():
    assert set(_st({}).values()) == {"undetermined"}
    s = _good_summary()
    del s["experiment"]["vibrated"]["stderr"]  # no standard errors: the plain tolerances
    assert _st(s)["vibrated_new"] == "confirmed"
    del s["old"]
    st = _st(s)
    assert st["freefall_old"] == st["vibrated_old"] == "undetermined" and st["freefall_new"] == "confirmed"
    ag = agreement({"new": {"freefall": {"t50": 1.0}}})
    assert math.isnan(ag["new_minus_experiment"]["freefall"]["t50"])
    assert math.isnan(ag["old_minus_experiment"]["vibrated"]["min_a_b"])


def test_two_values_have_a_standard_error_and_the_plate_layer_edge_counts():
    m, se, n = mean_sem_n([1.0, 3.0])
    assert (m, se, n) == (2.0, pytest.approx(1.0), 2)  # sd sqrt(2), / sqrt(2)
    ds = xr.Dataset({"nu": (("time", "z"), [[0.2, 0.4, 9.0], [0.6, 0.8, 9.0]])},
                    coords={"time": [0.0, 1.0], "z": [1.0, 2.5, 4.0]}, attrs={"diameter_mm": 2.5})
    assert plate_emptying(ds)["nu_plate_min"] == pytest.approx(0.3)  # z = 2.5 is within 1 D


def test_a_check_without_its_number_shows_no_comparison():
    # every number missing: each check is undecided (None) and its text says it was not
    # compared, instead of the operator of a failed check (">" and the like)
    vs = verdicts({})
    checks = [c for v in vs for c in v["checks"]]
    assert len(checks) == 10 and all(c["passed"] is None for c in checks)
    for c in checks:
        assert "not compared with" in c["text"], c["text"]
        assert not any(f" {op} " in c["text"] for op in ("<", "<=", ">", ">=")), c["text"]
