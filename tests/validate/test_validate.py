"""``granflow validate``: the matrix assembly, the per-point comparison, the calibration check,
and (slow) the --quick matrix end to end with reuse."""

import json
import math
import shutil

import numpy as np
import pytest
import xarray as xr

from granflow.config import load_config
from granflow.particles.calibrate import (DEFAULT_OVERLAY, calibration_fields, calibration_key, check_overlay,
                                          read_overlay)
from granflow.validate.matrix import Plan, assemble, compare_point, continuum_spec, counts, dem_spec

D = 3.175
F = 10.0


def _vib(takeoff, landing, leaves=True, tension=False, nb=40, cycles=None):
    """A phase-binned vibrated field (the particles' format): a_b = 2 g on the plate, 0 in flight
    (or -0.3 g: tension, if ``tension``); the plate region empties in flight if ``leaves``.
    ``cycles``: per-cycle (take-off, landing) pairs stored as the pipeline's per-cycle variables."""
    phase = (np.arange(nb) + 0.5) / nb
    z = np.arange(0.0, 40.0, D / 20)
    flying = (phase > takeoff) & (phase < landing)
    a = np.where(flying, -0.3 if tension else 0.0, 2.0)
    nu = np.where(z[None, :] < 5 * D, 0.8, 0.0) * np.ones((nb, 1))
    if leaves:
        nu[flying] = np.where((z[None, :] > D) & (z[None, :] < 6 * D), 0.8, 0.0)
    ds = xr.Dataset({"a_b": (("time",), a), "nu": (("time", "z"), nu), "T": (("time", "z"), 2.0 + 0 * nu),
                     "w": (("time", "z"), 0 * nu)},
                    coords={"time": phase / F, "phase": ("time", phase), "z": z},
                    attrs=dict(scenario="vibrated", source="particles", frequency=F, diameter_mm=D,
                               frame="boundary"))
    if cycles is not None:
        tk, la = np.array(cycles, float).T
        for k, v in (("takeoff_phase", tk), ("landing_phase", la), ("flight_fraction", la - tk)):
            ds[k] = ("cycle", v, {"source": "wall force"})
    return ds


CYCLES = [(0.20, 0.60), (0.22, 0.62), (0.24, 0.58), (0.26, 0.60)]  # take-off mean 0.23, SD 0.02582


def test_compare_point_judges_each_model_with_compares_verdicts():
    cfg = load_config("vibrated")
    cfgs = {"experiment": cfg, "new": cfg, "old": cfg}
    parts = _vib(0.23, 0.60, cycles=CYCLES)
    # models in the particle format with one cycle of events (the continuum's last cycle is
    # summarized by the same summarize(); that route runs in the --quick end-to-end test)
    good = {"new": _vib(0.25, 0.61, cycles=[(0.25, 0.61)]), "old": _vib(0.2, 0.6, leaves=False, tension=True)}
    r = compare_point(parts, good, 85, cfgs)
    assert r["experiment"]["takeoff_phase"] == pytest.approx(0.23)
    assert r["experiment"]["takeoff_phase_sd"] == pytest.approx(0.0258199, rel=1e-5)
    assert r["experiment"]["stderr"]["takeoff_phase"] == pytest.approx(0.0258199 / 2, rel=1e-5)
    assert r["verdicts"]["vibrated_new"]["status"] == "confirmed"
    # the old claim's plate and tension checks pass; its contact-state check cannot in the
    # particle format (a_b below the threshold counts as a release there; a continuum run has
    # the wall's contact state instead)
    old = r["verdicts"]["vibrated_old"]["checks"]
    assert old[0]["passed"] is True and "never releases" in old[0]["text"]
    assert old[-1]["passed"] is True and "tension" in old[-1]["text"]
    assert set(r["verdicts"]) == {"vibrated_new", "vibrated_old"}
    assert r["new_events_within_tolerance"] is True and r["particles_leave_plate"] is True
    # a new condition on time whose plate region stays filled: timing within tolerance, claim not confirmed
    stays = compare_point(parts, dict(good, new=_vib(0.25, 0.61, leaves=False, cycles=[(0.25, 0.61)])), 85, cfgs)
    assert stays["new_events_within_tolerance"] is True
    assert stays["verdicts"]["vibrated_new"]["status"] == "not confirmed"
    sticky = compare_point(_vib(0.23, 0.60, leaves=False, cycles=CYCLES), good, 85, cfgs)
    assert sticky["particles_leave_plate"] is False
    # the old model's nu is the particles' outside the flight: a positive, finite distance
    assert r["field_l1"]["new_vs_experiment"]["nu"] < r["field_l1"]["old_vs_experiment"]["nu"]
    # a new condition that takes off 0.1 cycle late fails its claim (tolerance 0.05 > 2 SE = 0.026)
    late = dict(good, new=_vib(0.33, 0.61, cycles=[(0.33, 0.61)]))
    r_late = compare_point(parts, late, 85, cfgs)
    assert r_late["verdicts"]["vibrated_new"]["status"] == "not confirmed"
    assert r_late["new_events_within_tolerance"] is False
    # identical fields: zero distance
    same = dict(good, new=_vib(0.23, 0.60, cycles=[(0.23, 0.60)]))
    assert compare_point(parts, same, 85, cfgs)["field_l1"]["new_vs_experiment"]["nu"] == 0.0


def _point(tk, code_new, code_old, l1=0.2):
    status = {1: "confirmed", 0: "not confirmed", -1: "undetermined"}
    e = {"takeoff_phase": tk, "takeoff_phase_sd": 0.03, "takeoff_phase_se": 0.003, "takeoff_phase_n": 128,
         "takeoff_phase_pooled": tk + 0.02, "landing_phase": 0.6, "min_a_b": 0.0, "nu_plate_ratio": 0.01}
    m = {"takeoff_phase": tk - 0.05, "landing_phase": 0.65, "released": 1.0}
    return {"experiment": e, "new": m, "old": {"released": 0.0, "tension_start": 0.17},
            "field_l1": {"new_vs_experiment": {"nu": l1, "w": 0.1, "T": 0.5},
                         "old_vs_experiment": {"nu": 2 * l1, "w": 0.2, "T": 0.6}},
            "verdicts": {"vibrated_new": {"status": status[code_new]}, "vibrated_old": {"status": status[code_old]}},
            "new_events_within_tolerance": code_new != 0, "particles_leave_plate": tk < 0.3}


def test_assemble_puts_each_point_at_its_gamma_and_n_and_counts_verdicts():
    gammas, ns = (2.0, 3.0), (51, 85, 117)
    pts = {(2.0, 51): _point(0.20, 1, 1, 0.1), (2.0, 85): _point(0.21, 0, 1), (3.0, 51): _point(0.30, -1, 0),
           (3.0, 117): _point(0.33, 1, 1, 0.4)}  # (3.0, 85) and (2.0, 117) missing
    ds = assemble(pts, gammas, ns, {"title": "t"})
    assert ds["particles_takeoff_phase"].dims == ("vibration.gamma", "cell.n_balls")
    tk = ds["particles_takeoff_phase"].values
    assert tk[0, 0] == 0.20 and tk[0, 1] == 0.21 and tk[1, 0] == 0.30 and tk[1, 2] == 0.33
    assert math.isnan(tk[1, 1]) and math.isnan(tk[0, 2])
    assert ds["particles_takeoff_phase_pooled"].values[1, 2] == pytest.approx(0.35)
    assert ds["new_takeoff_phase"].values[1, 0] == pytest.approx(0.25)
    assert ds["old_released"].values[0, 0] == 0.0 and ds["old_tension_start"].values[0, 0] == 0.17
    assert ds["l1_nu_new"].values[1, 2] == 0.4 and ds["l1_nu_old"].values[1, 2] == 0.8
    assert ds["l1_T_old"].values[0, 0] == 0.6
    assert list(ds["verdict_new"].values[:, 0]) == [1, -1]
    assert counts(ds) == {"new": {"confirmed": 2, "not confirmed": 1, "undetermined": 1, "missing": 2},
                          "old": {"confirmed": 3, "not confirmed": 1, "undetermined": 0, "missing": 2},
                          "new_events_within_tolerance": {"yes": 3, "no": 1, "undefined": 2},
                          "particles_leave_plate": {"yes": 2, "no": 2, "undefined": 2}}
    assert ds["new_events_within_tolerance"].values[0, 1] == 0 and ds["particles_leave_plate"].values[1, 2] == 0
    assert ds.attrs["kind"] == "validate"


def test_matrix_is_two_sweeps_dem_and_calibrated_continuum():
    p = Plan.make("/tmp/unused", overlay=DEFAULT_OVERLAY)
    d = dem_spec(p)
    c = continuum_spec(p, {"material.e0": 0.81, "wall.e_w": 0.9})
    assert d.engine == "dem" and d.repeats == 8 and d.shape == (4, 3)
    assert c.engine == "continuum" and c.shape == (4, 3, 2)
    cfg = c.points[-1].cfg
    assert (cfg.material.e0, cfg.wall.e_w, cfg.vibration.gamma, cfg.cell.n_balls, cfg.bc) == (0.81, 0.9, 4.0, 117, "old")
    assert d.points[0].cfg.dem.cycles == 12  # the DEM defaults: 8 analysed cycles after 4 transient
    q = Plan.make("/tmp/unused", quick=True)
    assert dem_spec(q).shape == (2, 2) and dem_spec(q).repeats == 2 and dem_spec(q).points[0].cfg.dem.cycles == 2


def test_overlay_check_matches_its_dem_config_only(tmp_path):
    cfg = load_config("vibrated")
    # the checked-in overlay was measured on the default DEM
    ov = check_overlay(DEFAULT_OVERLAY, cfg)
    assert ov.available, ov.message
    assert set(ov.overrides) == {"material.e0", "material.e_exponent", "material.T0", "wall.e_w"}
    assert ov.overrides == read_overlay(DEFAULT_OVERLAY)
    # the drive, N, the seed and the run length do not enter the key; the contact physics does
    assert calibration_key(load_config("vibrated", ["vibration.gamma=4", "cell.n_balls=51", "dem.seed=7",
                                                    "dem.cycles=2"])) == calibration_key(cfg)
    other = load_config("vibrated", ["dem.friction=0"])
    assert calibration_key(other) != calibration_key(cfg)
    bad = check_overlay(DEFAULT_OVERLAY, other)
    assert not bad.available and bad.overrides == {}
    assert "dem.friction = 0.0 (overlay: 0.15)" in bad.message and "granflow calibrate" in bad.message
    # an overlay without a record, or no file at all: unavailable, with the reason
    lone = tmp_path / "lone.toml"
    shutil.copy(DEFAULT_OVERLAY, lone)
    assert not check_overlay(lone, cfg).available
    assert "unreadable" in check_overlay(tmp_path / "none.toml", cfg).message
    rec = json.loads(DEFAULT_OVERLAY.with_suffix(".json").read_text())
    assert rec["dem_key_fields"] == calibration_fields(cfg)


@pytest.mark.slow
@pytest.mark.dem
def test_validate_quick_end_to_end_and_reuse(tmp_path):
    from typer.testing import CliRunner

    from granflow.cli import app

    out = tmp_path / "v"
    r = CliRunner().invoke(app, ["validate", "--quick", "--out", str(out), "--workers", "2"])
    assert r.exit_code == 0, r.output
    ds = xr.load_dataset(out / "validate.nc", engine="h5netcdf")
    assert ds.sizes == {"vibration.gamma": 2, "cell.n_balls": 2}
    assert np.isfinite(ds["verdict_new"].values).all() and np.isfinite(ds["l1_nu_new"].values).all()
    s = json.loads((out / "summary.json").read_text())
    assert len(s["points"]) == 4 and (out / "report.html").stat().st_size > 10000
    r = CliRunner().invoke(app, ["validate", "--quick", "--out", str(out), "--workers", "2"])
    assert r.exit_code == 0, r.output
    s2 = json.loads((out / "summary.json").read_text())
    st = {x["stage"]: x for x in s2["metadata"]["stages"]}
    assert st["DEM sweep"]["skipped"] == 4 and st["continuum sweep"]["skipped"] == 8
    assert s2["counts"] == s["counts"]
