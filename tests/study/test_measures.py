"""The study's measures on synthetic records of known answer (no solver, no LAMMPS)."""

import math

import numpy as np
import pytest

from granflow.study.measure import control_amplitude, leidenfrost, onset, waves
from granflow.study.sources import SourceRecord, perturb_layer


def _record(nu, flux=None, force=None, f=10.0, per=20):
    nt, nz, nx = nu.shape
    t = np.arange(nt) / (f * per)
    return SourceRecord("new", t, np.arange(nx) + 0.5, np.arange(nz) + 0.5, nu,
                        np.zeros_like(nu) if flux is None else flux,
                        np.zeros(nt) if force is None else force, 0.0, "periodic")


def _layer(h):  # nu(z, x) of a layer with surface h(x): half of bulk exactly at h
    z = np.arange(30) + 0.5
    return 0.8 / (1.0 + np.exp((z[:, None] - h[None, :]) / 0.4))


def test_an_f2_standing_wave_is_found_with_its_wavelength_and_doubling():
    f, per, ncyc, nx, lam, amp = 10.0, 20, 8, 96, 24.0, 1.5
    x = np.arange(nx) + 0.5
    frames, force = [], []
    for k in range(ncyc * per):
        n, s = divmod(k, per)
        # an f/2 standing wave: sign flips every cycle, envelope sin(pi s/per) within it
        h = 6.0 + amp * (-1) ** n * math.sin(math.pi * (s + 0.5) / per) * np.cos(2 * np.pi * x / lam)
        frames.append(_layer(h))
        # plate force: period 2 (alternating impacts of size 1 and 2)
        force.append((1.0 if n % 2 == 0 else 2.0) * (s == 3))
    rec = _record(np.asarray(frames), force=np.asarray(force, float), f=f, per=per)
    m = waves(rec, f, transient=0)
    assert m["subharmonic_amplitude"] == pytest.approx(amp / math.sqrt(2), rel=0.03)
    assert m["wavelength"] == pytest.approx(lam)
    assert m["waves"] and m["doubled"]
    assert m["control_amplitude"] < 1e-6
    assert m["best_phase"] == pytest.approx(0.5, abs=0.05)


def test_a_harmonic_pattern_is_not_an_f2_wave():
    f, per, ncyc, nx = 10.0, 20, 8, 64
    x = np.arange(nx) + 0.5
    frames = [_layer(6.0 + 2.0 * np.cos(2 * np.pi * x / 16.0)) for _ in range(ncyc * per)]
    force = np.tile(np.r_[np.ones(3), np.zeros(per - 3)], ncyc)
    m = waves(_record(np.asarray(frames), force=force, f=f, per=per), f, transient=2)
    assert m["subharmonic_amplitude"] < 1e-6
    assert not m["waves"] and not m["doubled"]
    assert m["period_doubling"] == pytest.approx(0.0, abs=1e-12)


def test_control_amplitude_sees_period_four_noise_not_f2():
    x = np.arange(32.0)
    n = np.arange(8)[:, None]
    f2 = (-1.0) ** n * np.sin(2 * np.pi * x / 8)
    assert control_amplitude(f2) == pytest.approx(0.0, abs=1e-12)
    p4 = np.where((n // 2) % 2 == 0, 1.0, -1.0) * np.sin(2 * np.pi * x / 8)
    assert control_amplitude(p4) == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert math.isnan(control_amplitude(f2[:3]))


def test_leidenfrost_inversion_and_two_rolls():
    nt, nz, nx = 40, 30, 40
    z = np.arange(nz) + 0.5
    x = np.arange(nx) + 0.5
    prof = 0.05 + 0.6 * np.exp(-((z - 15.5) / 3) ** 2)
    nu = np.broadcast_to(prof[None, :, None], (nt, nz, nx)).copy()
    # two rolls in a periodic cell: up at x < 20, down beyond, plus a uniform net flux
    q = 20.0 * np.sign(np.sin(2 * np.pi * x / nx)) + 7.0
    flux = np.broadcast_to(q[None, None, :], (nt, nz, nx)).copy()
    m = leidenfrost(_record(nu, flux=flux), 10.0, transient=0, diameter_mm=1.0, periodic=True)
    assert m["density_inversion"] == pytest.approx(prof.max() / prof[0], rel=1e-9)
    assert m["leidenfrost"] and m["convection"] and m["rolls"] == 2
    # strength: |q - mean q| = 20 mm/s over nu at the centre of mass times sqrt(g D) = 99.05 mm/s
    nu_here = prof[14:17].mean()
    assert m["convection_strength"] == pytest.approx(20.0 / (nu_here * math.sqrt(9810.0)), rel=1e-6)
    assert m["convection_persistence"] == pytest.approx(1.0, rel=1e-12)
    # a pattern that flips between the halves of the record is noise, not a roll pair
    flip = flux.copy()
    flip[nt // 2:] = -flip[nt // 2:] + 14.0
    mf = leidenfrost(_record(nu, flux=flip), 10.0, transient=0, diameter_mm=1.0, periodic=True)
    assert mf["convection_persistence"] == pytest.approx(-1.0, rel=1e-12) and not mf["convection"]
    # a net flux alone is no circulation
    m0 = leidenfrost(_record(nu, flux=np.full_like(nu, 7.0)), 10.0, 0, 1.0, periodic=True)
    assert not m0["convection"] and m0["rolls"] == 0


def test_onset_is_the_start_of_the_final_run_of_true():
    assert onset([2, 3, 4, 5], [False, True, False, True]) == 5
    assert onset([5, 2, 4, 3], [True, False, True, True]) == 3
    assert onset([2, 3], [False, False]) is None


def test_perturbation_keeps_the_mass():
    rho = np.full((50, 20), 0.7)
    m0 = rho.sum()
    perturb_layer(rho, 0.01, seed=3)
    assert rho.sum() == pytest.approx(m0, rel=1e-13)
    col = rho[:, 0] / 0.7 - 1
    assert col.std() == pytest.approx(0.01, rel=1e-9)


def test_a_failed_run_is_reported_and_the_study_goes_on(tmp_path, monkeypatch):
    import json

    from granflow.errors import GranflowError
    from granflow.study import run as study_run

    plan = study_run.plan_of("waves", quick=True, sources=("new",))
    calls = []

    def fake_run_point(plan, v, f, src, out=None):
        calls.append(v)
        if v == plan.values[0]:
            raise GranflowError("safety net 'cap' acted past its budget")
        x = np.arange(24) + 0.5
        nt = plan.cycles * plan.frames_per_cycle
        nu = np.broadcast_to(_layer(np.full(24, 6.0))[None], (nt, 30, 24)).copy()
        rec = SourceRecord("new", np.arange(nt) / (f * plan.frames_per_cycle), x, np.arange(30) + 0.5, nu,
                           np.zeros_like(nu), np.zeros(nt), 1.0, "periodic")
        return rec, study_run.config_for(plan, v, f, "new")

    monkeypatch.setattr(study_run, "run_point", fake_run_point)
    s = study_run.run_study(plan, tmp_path, say=lambda m: None)
    assert calls == list(plan.values)
    failed = [p for p in s["points"] if "failed" in p]
    assert len(failed) == 1 and "cap" in failed[0]["failed"]
    on = s["onsets"]["15 Hz"]["new"]
    assert on["failed"] == {str(plan.values[0]): failed[0]["failed"]}
    assert on["waves"] is None  # a flat layer has no f/2 waves
    js = json.loads((tmp_path / "summary.json").read_text())
    assert js["points"][0]["failed"].startswith("safety net")
    assert "failed: safety net" in (tmp_path / "report.html").read_text()


def test_saved_records_are_reused_only_for_the_same_config(tmp_path, monkeypatch):
    from granflow.study import run as study_run

    plan = study_run.plan_of("waves", quick=True, sources=("old",))
    runs = []

    def fake_continuum(cfg, seed=0):
        runs.append(cfg.vibration.gamma)
        nt = plan.cycles * plan.frames_per_cycle
        nu = np.broadcast_to(_layer(np.full(24, 5.0))[None], (nt, 30, 24)).copy()
        return SourceRecord("old", np.arange(nt) / (15.0 * plan.frames_per_cycle), np.arange(24) + 0.5,
                            np.arange(30) + 0.5, nu, np.zeros_like(nu), np.ones(nt), 2.5, "periodic")

    monkeypatch.setattr(study_run, "run_continuum", fake_continuum)
    s1 = study_run.run_study(plan, tmp_path, say=lambda m: None)
    assert runs == list(plan.values)
    s2 = study_run.run_study(plan, tmp_path, say=lambda m: None)
    assert runs == list(plan.values)  # nothing ran again
    assert [p["subharmonic_amplitude"] for p in s2["points"]] == pytest.approx(
        [p["subharmonic_amplitude"] for p in s1["points"]], abs=1e-6)
    assert s2["points"][0]["wall_seconds"] == 2.5  # the saved run's own cost
    # another config (a changed key) runs again
    plan3 = study_run.with_choices(plan, overrides=["material.e0=0.8"])
    study_run.run_study(plan3, tmp_path, say=lambda m: None)
    assert runs == list(plan.values) * 2


def test_a_lone_ball_above_the_bed_is_not_the_surface():
    from granflow.study.measure import heights

    nu = np.broadcast_to(_layer(np.full(40, 6.0))[None], (2, 30, 40)).copy()
    nu[:, 20, 17] = 0.8  # one ball's bin, 14 D above the bed
    h = heights(_record(nu))
    np.testing.assert_allclose(h[:, 17], 6.0, atol=0.3)
    np.testing.assert_allclose(h[:, 5], 6.0, atol=0.05)


def test_phase_maps_give_the_variance_about_the_phase_mean_as_T():
    from granflow.study.measure import T_NU_MIN, phase_maps

    f, per, n_cycles, nz, nx = 10.0, 20, 12, 6, 8
    nt = n_cycles * per
    t = np.arange(nt) / (f * per)
    nu = np.full((nt, nz, nx), 0.5)
    nu[:, -1] = 0.5 * T_NU_MIN  # the top row: too dilute for a temperature
    # w = +c in cycles 0, 1 (mod 4) and -c in cycles 2, 3: over a two-cycle fold, each phase
    # sees +c and -c equally often, so w's phase mean is 0 and its variance c^2; u = 0 with a
    # thermal second moment <u^2> = 2 gD (no w part): T = (2 gD + c^2) / 2 / gD
    c, D, g = 30.0, 3.0, 9.81
    gD = g * 1e3 * D
    cyc = (np.arange(nt) // per) % 4
    w = np.where(cyc < 2, c, -c)[:, None, None] * np.ones((1, nz, nx))
    ch = np.stack([nu, 0 * nu, nu * w, nu * 2.0 * gD, nu * w * w], axis=1)
    rec = SourceRecord("particles", t, np.arange(nx) + 0.5, np.arange(nz) + 0.5, nu, nu * w,
                       np.zeros(nt), 0.0, "walls", channels=ch)
    m = phase_maps(rec, f, 4, D, g)  # 8 cycles after the transient: 4 frames in each of 40 bins
    assert m["nu"].shape == (2 * per, nz, nx) and np.all(m["counts"] == 4)
    expected = (2.0 * gD + c * c) / 2.0 / gD
    assert np.allclose(m["T"][:, :-1], expected, rtol=1e-12)
    assert np.isnan(m["T"][:, -1]).all()
    assert np.allclose(m["nu"], np.where(np.arange(nz) == nz - 1, 0.5 * T_NU_MIN, 0.5)[None, :, None])
    # no velocity channels, or not one fold period after the transient: no maps
    assert phase_maps(SourceRecord("new", t, rec.x, rec.z, nu, nu, np.zeros(nt), 0.0, "periodic"), f, 4, D) is None
    assert phase_maps(rec, f, 11, D) is None


def test_x_variation_growth_per_cycle_of_a_growing_column_mass_pattern():
    from granflow.study.measure import x_variation

    f, per, nx, nz = 10.0, 20, 16, 10
    nt = 10 * per
    x = np.arange(nx) + 0.5
    cyc = np.arange(nt) // per
    # column mass 1 + 0.01 * 1.5^n * cos(2 pi x / 8) in cycle n, constant within a cycle:
    # rms over x of the relative variation = 0.01 * 1.5^n / sqrt(2)
    amp = 0.01 * 1.5 ** cyc
    col = 1.0 + amp[:, None] * np.cos(2 * np.pi * x / 8.0)[None, :]
    nu = np.repeat(col[:, None, :] / nz, nz, axis=1)
    xv = x_variation(_record(nu, f=f, per=per), f, transient=2)
    assert len(xv["x_variation"]) == 8
    assert xv["x_variation"][0] == pytest.approx(0.01 * 1.5**2 / math.sqrt(2), rel=1e-12)
    assert xv["growth_per_cycle"] == pytest.approx(1.5, rel=1e-9)
