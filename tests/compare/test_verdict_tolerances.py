"""Each verdict tolerance (docs/reproduce.md 'Verdict'), probed just inside and just
outside, in both directions where the check is two-sided (issue 13). The default
Thresholds are used, so a changed default fails here."""

import pytest

from granflow.compare.verdict import verdicts

from test_reproduce_units import _good_summary

MS = 1e-3


def _status_with(changes):
    s = _good_summary()
    for (src, scen, key), value in changes:
        if key.startswith("stderr."):
            s[src][scen]["stderr"][key.split(".")[1]] = value
        else:
            s[src][scen][key] = value
    return {v["claim"]: v["status"] for v in verdicts(s)}


# experiment: t50 42.0 ms, t90 54.0 ms (s.e. 0.1 ms: 2 s.e. < 5 ms), take-off 0.25, landing
# 0.60 (s.e. 0.01: 2 s.e. < 0.05)
CASES = [
    # free fall, new follows: |new - particles| <= 5 ms
    ("freefall_new", [(("new", "freefall", "t50"), 0.0420 + 4.9 * MS)], True),
    ("freefall_new", [(("new", "freefall", "t50"), 0.0420 + 5.1 * MS)], False),
    ("freefall_new", [(("new", "freefall", "t50"), 0.0420 - 4.9 * MS)], True),
    ("freefall_new", [(("new", "freefall", "t50"), 0.0420 - 5.1 * MS)], False),
    ("freefall_new", [(("new", "freefall", "t90"), 0.0540 + 4.9 * MS)], True),
    ("freefall_new", [(("new", "freefall", "t90"), 0.0540 - 5.1 * MS)], False),
    # ... and a particle s.e. of 3 ms widens it to 6 ms
    ("freefall_new", [(("new", "freefall", "t90"), 0.0540 + 5.9 * MS),
                      (("experiment", "freefall", "stderr.t90"), 3 * MS)], True),
    ("freefall_new", [(("new", "freefall", "t90"), 0.0540 + 6.1 * MS),
                      (("experiment", "freefall", "stderr.t90"), 3 * MS)], False),
    # ... and no tension below -0.05 g
    ("freefall_new", [(("new", "freefall", "min_a_b"), -0.049)], True),
    ("freefall_new", [(("new", "freefall", "min_a_b"), -0.051)], False),
    # free fall, old lags by more than 5 ms and pulls below -0.05 g
    ("freefall_old", [(("old", "freefall", "t90"), 0.0540 + 5.1 * MS)], True),
    ("freefall_old", [(("old", "freefall", "t90"), 0.0540 + 4.9 * MS)], False),
    ("freefall_old", [(("old", "freefall", "min_a_b"), -0.051)], True),
    ("freefall_old", [(("old", "freefall", "min_a_b"), -0.049)], False),
    # vibrated, new: phases within 0.05 cycle
    ("vibrated_new", [(("new", "vibrated", "takeoff_phase"), 0.25 + 0.049)], True),
    ("vibrated_new", [(("new", "vibrated", "takeoff_phase"), 0.25 + 0.051)], False),
    ("vibrated_new", [(("new", "vibrated", "takeoff_phase"), 0.25 - 0.049)], True),
    ("vibrated_new", [(("new", "vibrated", "takeoff_phase"), 0.25 - 0.051)], False),
    ("vibrated_new", [(("new", "vibrated", "landing_phase"), 0.60 + 0.049)], True),
    ("vibrated_new", [(("new", "vibrated", "landing_phase"), 0.60 - 0.051)], False),
    # ... or 2 particle s.e. (0.03 -> 0.06)
    ("vibrated_new", [(("new", "vibrated", "landing_phase"), 0.60 + 0.059),
                      (("experiment", "vibrated", "stderr.landing_phase"), 0.03)], True),
    ("vibrated_new", [(("new", "vibrated", "landing_phase"), 0.60 + 0.061),
                      (("experiment", "vibrated", "stderr.landing_phase"), 0.03)], False),
    # ... and the plate region empties below 0.1 of its maximum
    ("vibrated_new", [(("new", "vibrated", "nu_plate_ratio"), 0.099)], True),
    ("vibrated_new", [(("new", "vibrated", "nu_plate_ratio"), 0.101)], False),
    # vibrated, old: never empties (ratio >= 0.1) and pulls below -0.05 g
    ("vibrated_old", [(("old", "vibrated", "nu_plate_ratio"), 0.101)], True),
    ("vibrated_old", [(("old", "vibrated", "nu_plate_ratio"), 0.099)], False),
    ("vibrated_old", [(("old", "vibrated", "min_a_b"), -0.051)], True),
    ("vibrated_old", [(("old", "vibrated", "min_a_b"), -0.049)], False),
]


@pytest.mark.parametrize("claim, changes, confirmed", CASES)
def test_tolerance_edge(claim, changes, confirmed):
    st = _status_with(changes)
    assert st[claim] == ("confirmed" if confirmed else "not confirmed")
    assert all(v == "confirmed" for k, v in st.items() if k != claim)
