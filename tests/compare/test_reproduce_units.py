"""Summary, statistics and verdict logic of ``granflow reproduce`` on synthetic numbers and datasets."""

import base64
import copy
import json
import math
import re

import numpy as np
import pytest
import xarray as xr

from granflow.compare.reproduce import _clean, particle_summary, source_summary
from granflow.compare.report import build_html
from granflow.compare.verdict import Thresholds, agreement, closer, mean_sem_n, plate_emptying, verdicts

D = 3.175
F = 10.0


def _good_summary():
    """Numbers for which every claim of the paper holds."""
    return {
        "experiment": {
            "freefall": {"t50": 0.0420, "t90": 0.0540, "min_a_b": 0.0, "stderr": {"t50": 1e-4, "t90": 1e-4}},
            "vibrated": {"takeoff_phase": 0.25, "landing_phase": 0.60, "flight_fraction": 0.35,
                         "min_a_b": 0.0, "nu_plate_ratio": 0.02,
                         "stderr": {"takeoff_phase": 0.01, "landing_phase": 0.01}},
        },
        "new": {"freefall": {"t50": 0.0410, "t90": 0.0545, "min_a_b": 0.0},
                "vibrated": {"takeoff_phase": 0.27, "landing_phase": 0.62, "flight_fraction": 0.35,
                             "min_a_b": 0.0, "nu_plate_ratio": 0.0}},
        "old": {"freefall": {"t50": 0.0415, "t90": 0.0700, "min_a_b": -0.13},
                "vibrated": {"takeoff_phase": 0.16, "landing_phase": 0.50, "flight_fraction": 0.34,
                             "min_a_b": -0.2, "nu_plate_ratio": 0.15}},
    }


def _status(summary, th=Thresholds()):
    return {v["claim"]: v["status"] for v in verdicts(summary, th)}


def test_all_claims_confirmed_when_numbers_support_them():
    st = _status(_good_summary())
    assert st == {"freefall_new": "confirmed", "freefall_old": "confirmed",
                  "vibrated_new": "confirmed", "vibrated_old": "confirmed"}


@pytest.mark.parametrize("path, value, claim", [
    (("new", "freefall", "t90"), 0.0700, "freefall_new"),        # new lags like old
    (("new", "freefall", "min_a_b"), -0.2, "freefall_new"),      # new pulls
    (("old", "freefall", "t90"), 0.0545, "freefall_old"),        # old does not lag
    (("old", "freefall", "min_a_b"), 0.0, "freefall_old"),       # old does not pull
    (("new", "vibrated", "takeoff_phase"), 0.16, "vibrated_new"),
    (("new", "vibrated", "landing_phase"), 0.75, "vibrated_new"),
    (("new", "vibrated", "nu_plate_ratio"), 0.5, "vibrated_new"),  # never leaves the plate
    (("old", "vibrated", "nu_plate_ratio"), 0.01, "vibrated_old"),  # old releases
    (("old", "vibrated", "min_a_b"), 0.0, "vibrated_old"),
])
def test_each_criterion_can_fail_its_claim(path, value, claim):
    s = _good_summary()
    src, scen, key = path
    s[src][scen][key] = value
    st = _status(s)
    assert st[claim] == "not confirmed"
    assert all(v == "confirmed" for k, v in st.items() if k != claim)


def test_missing_number_is_undetermined_not_confirmed():
    s = _good_summary()
    s["new"]["vibrated"]["takeoff_phase"] = float("nan")
    assert _status(s)["vibrated_new"] == "undetermined"


def test_old_never_reaching_t90_counts_as_lag():
    s = _good_summary()
    s["old"]["freefall"]["t90"] = float("nan")
    assert _status(s)["freefall_old"] == "confirmed"
    s["experiment"]["freefall"]["t90"] = float("nan")
    assert _status(s)["freefall_old"] == "undetermined"


def test_phase_tolerance_widens_with_the_particle_standard_error():
    s = _good_summary()
    s["new"]["vibrated"]["takeoff_phase"] = 0.25 + 0.08  # outside 0.05
    assert _status(s)["vibrated_new"] == "not confirmed"
    s["experiment"]["vibrated"]["stderr"]["takeoff_phase"] = 0.045  # 2 s.e. = 0.09
    assert _status(s)["vibrated_new"] == "confirmed"
    assert _status(s, Thresholds(n_stderr=1.0))["vibrated_new"] == "not confirmed"


def test_verdict_texts_quote_the_numbers():
    v = {x["claim"]: x for x in verdicts(_good_summary())}
    texts = " ".join(c["text"] for c in v["freefall_old"]["checks"])
    assert "70.0 ms" in texts and "54.0 ms" in texts and "-0.130" in texts


def test_agreement_and_closer():
    s = _good_summary()
    ag = agreement(s)
    assert ag["new_minus_experiment"]["freefall"]["t90"] == pytest.approx(0.0005)
    assert ag["old_minus_experiment"]["vibrated"]["takeoff_phase"] == pytest.approx(-0.09)
    c = closer(s)
    assert c["freefall"]["t90"] == "new" and c["vibrated"]["landing_phase"] == "new"
    s["old"]["vibrated"]["landing_phase"] = 0.6
    assert closer(s)["vibrated"]["landing_phase"] == "old"


def test_mean_sem_n():
    m, se, n = mean_sem_n([1.0, 2.0, 3.0, float("nan"), None])
    assert (m, n) == (2.0, 3)
    assert se == pytest.approx(1.0 / math.sqrt(3))
    assert math.isnan(mean_sem_n([4.0])[1]) and mean_sem_n([])[2] == 0


def test_clean_makes_strict_json():
    obj = {"a": float("nan"), "b": [np.float64(1.5), np.inf], "c": np.int64(3)}
    text = json.dumps(_clean(obj), allow_nan=False)
    assert json.loads(text) == {"a": None, "b": [1.5, None], "c": 3}


# --------------------------------------------------------------------------- synthetic datasets


def _vib_particles(takeoff, landing, leaves=True, nb=40):
    """A phase-binned particle field: a_b = 2 g on the plate, 0 in flight; the layer
    empties the plate region in flight if ``leaves``."""
    phase = (np.arange(nb) + 0.5) / nb
    z = np.arange(0.0, 40.0, D / 20)
    flying = (phase > takeoff) & (phase < landing)
    a = np.where(flying, 0.0, 2.0)
    nu = np.where(z[None, :] < 5 * D, 0.8, 0.0) * np.ones((nb, 1))
    if leaves:
        nu[flying] = np.where((z[None, :] > D) & (z[None, :] < 6 * D), 0.8, 0.0)
    return xr.Dataset(
        {"a_b": (("time",), a), "nu": (("time", "z"), nu)},
        coords={"time": phase / F, "phase": ("time", phase), "z": z},
        attrs=dict(scenario="vibrated", source="particles", frequency=F, diameter_mm=D, frame="boundary"))


def test_plate_emptying_tells_release_from_sticking():
    r_leave = plate_emptying(_vib_particles(0.2, 0.6, leaves=True))["nu_plate_ratio"]
    r_stick = plate_emptying(_vib_particles(0.2, 0.6, leaves=False))["nu_plate_ratio"]
    assert r_leave < 0.1 <= r_stick


def test_vibrated_summary_and_standard_error_over_repeats():
    tk = [0.18, 0.22, 0.26, 0.30]
    singles = [_vib_particles(t, 0.6) for t in tk]
    pooled = _vib_particles(0.24, 0.6)
    s = particle_summary(pooled, singles, "vibrated", 85, 1.0)
    per = s["per_repeat"]["takeoff_phase_pooled"]
    # each repeat's take-off follows its synthetic a_b step (5 ms top-hat = 2 bins of smoothing)
    assert np.all(np.diff(per) > 0)
    assert np.allclose(per, tk, atol=0.05)  # 2 phase bins
    assert s["stderr"]["takeoff_phase_pooled"] == pytest.approx(np.std(per, ddof=1) / 2)
    assert s["takeoff_phase_pooled"] == pytest.approx(0.24, abs=0.05)
    assert s["landing_phase_pooled"] == pytest.approx(0.6, abs=0.05)
    assert s["n_repeats"] == 4 and s["nu_plate_ratio"] < 0.1
    # no per-cycle events in these datasets: the per-cycle reduction is undefined, not the pooled one
    assert math.isnan(s["takeoff_phase"]) and s["per_cycle"]["takeoff_phase"]["n"] == 0


def test_per_cycle_reduction_is_mean_sd_se_n_over_cycles_and_pooled_beside():
    """Per-cycle events (mean, SD, SE, n over all cycles) are the central values; the pooled
    phase-binned curve's events are reported beside them."""
    pooled = _vib_particles(0.24, 0.6)
    tk = np.array([0.20, 0.22, 0.24, 0.30, np.nan])
    la = np.array([0.62, 0.58, 0.60, 0.64, 0.61])
    pooled = pooled.assign(takeoff_phase=("cycle", tk, {"source": "wall force"}),
                           landing_phase=("cycle", la, {"source": "wall force"}),
                           flight_fraction=("cycle", la - tk, {"source": "wall force"}))
    s = particle_summary(pooled, [pooled], "vibrated", 85, 1.0)
    # by hand: take-off 0.20, 0.22, 0.24, 0.30 -> mean 0.24, SD sqrt(0.0056/3) = 0.043205
    assert s["takeoff_phase"] == pytest.approx(0.24)
    assert s["per_cycle"]["takeoff_phase"]["sd"] == pytest.approx(0.0432049, rel=1e-5)
    assert s["stderr"]["takeoff_phase"] == pytest.approx(0.0432049 / 2, rel=1e-5)
    assert s["per_cycle"]["takeoff_phase"]["n"] == 4 and s["per_cycle"]["landing_phase"]["n"] == 5
    assert s["landing_phase"] == pytest.approx(0.61)
    assert s["takeoff_phase_pooled"] == pytest.approx(0.24, abs=0.05)


def _ff(t0, tau, n=85, with_tension=False):
    t = np.arange(-0.01, 0.15, 1 / 840)
    flux = np.where((t >= t0) & (t < t0 + tau), n / tau, 0.0)
    a = np.where(t >= 0, -0.1 if with_tension else 0.0, -1.0)
    return xr.Dataset({"flux": (("time",), flux), "a_b": (("time",), a)}, coords={"time": t},
                      attrs=dict(scenario="freefall", source="continuum", N=n))


def test_freefall_passage_times_of_a_flux_pulse():
    s = source_summary(_ff(0.03, 0.02), "freefall", 85)
    assert s["t50"] == pytest.approx(0.04, abs=2e-3)
    assert s["t90"] == pytest.approx(0.048, abs=2e-3)
    assert s["min_a_b"] == 0.0
    assert source_summary(_ff(0.03, 0.02, with_tension=True), "freefall", 85)["min_a_b"] == pytest.approx(-0.1)


def test_report_embeds_every_figure_and_the_verdicts(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs = {}
    for name in ("spacetime", "flux"):
        fig, ax = plt.subplots(figsize=(2, 2))
        ax.plot([0, 1], [0, 1])
        p = tmp_path / f"{name}.png"
        fig.savefig(p)
        plt.close(fig)
        figs[name] = p
    s = copy.deepcopy(_good_summary())
    s["old"]["vibrated"]["nu_plate_ratio"] = 0.01
    s["verdicts"] = verdicts(s)
    s["experiment"]["freefall"]["stderr"]["t50"] = None
    text = build_html(_clean(s), figs)
    srcs = re.findall(r"<img[^>]*src='([^']*)'", text)
    assert len(srcs) == 2
    for src, p in zip(srcs, figs.values()):
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1]) == p.read_bytes()
    assert "NOT CONFIRMED" in text and text.count(">CONFIRMED<") == 3
    assert "http://" not in text and "https://" not in text  # self-contained
