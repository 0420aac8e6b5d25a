"""``granflow reproduce --set analysis.*`` reaches the summary numbers that the verdicts use.

The stages (continuum runs, DEM, fields) and the figures are replaced by synthetic datasets
and stubs; the configs, the summary and the verdicts are the real ones.
"""

import numpy as np
import pytest
import xarray as xr

import granflow.compare.figures as figures
import granflow.compare.particles as particles
import granflow.compare.report as report
import granflow.compare.reproduce as rp
from granflow.analysis import summarize

F = 10.0  # Hz
D = 3.175  # mm
OVERRIDE = {"takeoff": 0.5, "landing": 0.8, "smoothing": 0.0}


def _a_b(phase):
    """a_b [g] over the cycle: 3 g on the plate, down to -1 g; crosses 0.05 g and 0.5 g at
    different phases, so the take-off / landing thresholds move the events."""
    return 1.0 - 2.0 * np.sin(2 * np.pi * phase)


def _vib(source: str):
    z = np.arange(0.0, 30.0, D / 4)
    if source == "particles":
        phase = (np.arange(200) + 0.5) / 200
        t = phase / F
        coords = {"time": t, "phase": ("time", phase), "z": z}
    else:
        t = np.arange(0.0, 3.0 / F + 1e-12, 1e-4)
        phase = t * F
        coords = {"time": t, "z": z}
    nu = np.full((t.size, z.size), 0.5)
    return xr.Dataset({"a_b": (("time",), _a_b(phase)), "nu": (("time", "z"), nu)}, coords=coords,
                      attrs=dict(scenario="vibrated", source=source, frequency=F, diameter_mm=D,
                                 frame="boundary", N=85))


def _ff(source: str):
    t = np.arange(-0.01, 0.15, 1 / 840)
    flux = np.where((t >= 0.03) & (t < 0.05), 85 / 0.02, 0.0)
    a = np.where(t >= 0, 0.0, -1.0)
    return xr.Dataset({"flux": (("time",), flux), "a_b": (("time",), a)}, coords={"time": t},
                      attrs=dict(scenario="freefall", source=source, N=85))


@pytest.fixture
def stubbed(monkeypatch):
    """reproduce() on synthetic datasets: no solver, no DEM, no figures."""
    data = {("vibrated", "continuum"): _vib("continuum"), ("vibrated", "particles"): _vib("particles"),
            ("freefall", "continuum"): _ff("continuum"), ("freefall", "particles"): _ff("particles")}
    monkeypatch.setattr(rp, "run_continuum", lambda plan, scen, bc, stages, calibrated=None:
                        (data[scen, "continuum"], plan.continuum_config(scen, bc, calibrated)))
    monkeypatch.setattr(rp, "run_dem", lambda plan, scen, stages: (plan.dem_config(scen), []))
    monkeypatch.setattr(rp, "run_fields", lambda plan, scen, cfg, paths, stages:
                        (data[scen, "particles"], [data[scen, "particles"]] * 3))
    monkeypatch.setattr(rp, "bouncing_ball", lambda cfg: {"vibrated": {}})

    def fig(name):
        return lambda *a, **k: [a[-1] / f"{name}.png"]

    for name in ("spacetime", "flux", "ab", "velocity"):
        monkeypatch.setattr(figures, f"{name}_figure", fig(name))
    monkeypatch.setattr(figures, "plate_figure", lambda *a, **k: ([a[4] / "plate.png"], 0))
    monkeypatch.setattr(particles, "plate_traces", lambda paths: [])
    monkeypatch.setattr(report, "write_report", lambda path, summary, figs: path)
    return data


def _run(tmp_path, extra):
    return rp.reproduce(tmp_path / "out", repeats=1, workers=1, progress=False, extra=extra)


def _texts(summary, claim):
    v = next(v for v in summary["verdicts"] if v["claim"] == claim)
    return " ".join(c["text"] for c in v["checks"])


def test_default_analysis_gives_the_default_numbers(stubbed, tmp_path):
    s = _run(tmp_path, None)
    for src, kind in (("new", "continuum"), ("old", "continuum"), ("experiment", "particles")):
        want = summarize(stubbed["vibrated", kind])
        # the synthetic particle field has no per-cycle events: its pooled events are compared
        for k in ("takeoff_phase", "landing_phase", "flight_fraction"):
            k = k + "_pooled" if kind == "particles" else k
            assert s[src]["vibrated"][k] == pytest.approx(want[k], rel=0, abs=0)
    assert s["experiment"]["vibrated"]["per_repeat"]["takeoff_phase_pooled"] == \
        [pytest.approx(summarize(stubbed["vibrated", "particles"])["takeoff_phase_pooled"], rel=0, abs=0)] * 3


def test_analysis_override_changes_the_verdict_inputs(stubbed, tmp_path):
    default = _run(tmp_path / "default", None)
    s = _run(tmp_path / "override", [f"analysis.takeoff_threshold={OVERRIDE['takeoff']}",
                                     f"analysis.landing_threshold={OVERRIDE['landing']}",
                                     f"analysis.smoothing={OVERRIDE['smoothing']}"])
    for src, kind in (("new", "continuum"), ("old", "continuum"), ("experiment", "particles")):
        want = summarize(stubbed["vibrated", kind], **OVERRIDE)
        for k in ("takeoff_phase", "landing_phase"):
            k = k + "_pooled" if kind == "particles" else k
            assert s[src]["vibrated"][k] == pytest.approx(want[k], rel=0, abs=0)
            assert abs(s[src]["vibrated"][k] - default[src]["vibrated"][k]) > 0.02
    per = s["experiment"]["vibrated"]["per_repeat"]["takeoff_phase_pooled"]
    assert per == [pytest.approx(summarize(stubbed["vibrated", "particles"], **OVERRIDE)["takeoff_phase_pooled"],
                                 rel=0, abs=0)] * 3
    # the verdict quotes the numbers it was computed from
    new = s["new"]["vibrated"]["takeoff_phase"]
    assert f"take-off phase: new {new:.3f}" in _texts(s, "vibrated_new")
    assert f"take-off phase: new {new:.3f}" not in _texts(default, "vibrated_new")
