"""granflow calibrate: the DEM's dissipation from homogeneous cooling and wall impacts.

Reference numbers are the configured DEM values (e, e_w, the viscoelastic exponent 1/10)
or worked out by hand below; none is recomputed with the package's helpers.
"""

import math
import subprocess
import sys

import pytest

from granflow.config import load_config
from granflow.particles.calibrate import (Calibration, Plan, calibrate, enskog_g,
                                          haff_slope_to_e, overlay_text, power_law_fit,
                                          shear_instability_length, wall_impact, write_overlay)
from granflow.particles.contact import ContactModel, viscoelastic_restitution_scaled

FRICTIONLESS = ["dem.friction=0", "dem.wall_friction=0"]


def _cfg(*sets):
    return load_config("vibrated", list(sets))


# ------------------------------------------------------------------ no LAMMPS
def test_haff_fit_uses_the_continuum_gamma():
    # Torquato g(0.1) = (1 - 0.7/16) / 0.9^2 = 1.180556 (by hand)
    assert enskog_g(0.1, _cfg()) == pytest.approx(1.1805556, rel=1e-6)
    # d(1/sqrt T)/dt = 2 nu g (1 - e^2) / (sqrt(pi) sigma): nu = 0.1, e = 0.7, sigma = 1
    # gives 2 * 0.1 * 1.1805556 * 0.51 / 1.7724539 = 0.0679378 (by hand)
    assert haff_slope_to_e(0.0679378, 0.1, 1.1805556, 1.0) == pytest.approx(0.7, abs=1e-5)
    # a slope for e = 0: 2 * 0.1 * 1.1805556 / 1.7724539 = 0.1332114
    assert haff_slope_to_e(0.1332114, 0.1, 1.1805556, 1.0) == pytest.approx(0.0, abs=2e-3)


def test_shear_instability_length():
    # nu = 0.05, e = 0.7: g = 1.083795, G = 0.0541898, k_c^2 = 16 G (1-e^2) / (pi [1/G + 2 +
    # (1 + 8/pi) G]) -> L_c = 2 pi / k_c = 76.10 sigma (by hand)
    assert shear_instability_length(0.05, 0.7, 1.083795, 1.0) == pytest.approx(76.10, rel=1e-3)
    assert math.isinf(shear_instability_length(0.05, 1.0, 1.083795, 1.0))  # elastic: stable


def test_power_law_fit_recovers_exponent():
    T = [0.1, 0.3, 1.0, 3.0]
    e = [1 - 0.2 * t**0.1 for t in T]  # e0 = 0.8 at T0 = 1, x = 0.1
    e0, _, x, _ = power_law_fit(T, e, 1.0)
    assert e0 == pytest.approx(0.8, abs=1e-9) and x == pytest.approx(0.1, abs=1e-9)


def test_viscoelastic_scaled_impact():
    # elastic limit; first order in beta: 1 - e = beta * 2 int_0^xm sqrt(x) sqrt(1 - 0.8 x^2.5) dx
    # (the damping's work along the elastic Hertz trajectory, x_m = 1.25^0.4), by quadrature
    from scipy.integrate import quad

    xm = 1.25**0.4
    c1 = 2 * quad(lambda x: math.sqrt(x) * math.sqrt(max(1 - 0.8 * x**2.5, 0.0)), 0, xm)[0]
    assert viscoelastic_restitution_scaled(0.0) == 1.0
    assert (1 - viscoelastic_restitution_scaled(1e-3)) / 1e-3 == pytest.approx(c1, rel=0.01)


def _fake_calibration():
    return Calibration(e0=0.8123, e0_se=0.004, e_exponent=0.05, e_exponent_se=0.01,
                       e_exponent_raw=0.05, T0=1.0, e_w=0.8876, e_w_se=0.001, wall_speed=0.25,
                       per_fraction={0.1: (0.81, 0.004, 8)}, windows=[], wall=[(0.1, 0.8876, 0.8877)],
                       runs=[], source={"restitution": 0.9}, wall_seconds=1.0, notes=["a note"])


def test_overlay_round_trip(tmp_path):
    path = write_overlay(_fake_calibration(), tmp_path / "cal.toml", base="vibrated")
    cfg = load_config(path)
    assert cfg.material.e0 == 0.8123 and cfg.material.e_exponent == 0.05
    assert cfg.material.T0 == 1.0 and cfg.wall.e_w == 0.8876
    assert cfg.scenario == "vibrated" and cfg.vibration.gamma == load_config("vibrated").vibration.gamma
    # and it composes with --set and a run override
    cfg = load_config(path, ["vibration.gamma=2.5"], bc="old")
    assert cfg.vibration.gamma == 2.5 and cfg.bc == "old" and cfg.wall.e_w == 0.8876
    text = overlay_text(_fake_calibration(), "freefall")
    assert "+- 0.0040" in text and "# note: a note" in text and 'base = "freefall"' in text


def test_cli_bad_input_is_one_line(tmp_path):
    r = subprocess.run([sys.executable, "-m", "granflow.cli", "calibrate", "vibrated", "--set",
                        "dem.collision_law=plastic", "--out", str(tmp_path / "c.toml")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "dem.collision_law" in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


# ------------------------------------------------------------------ LAMMPS, fast
@pytest.mark.dem
@pytest.mark.parametrize("e_w", [0.6, 0.9])
def test_wall_impact_recovers_configured_e_w(e_w):
    cfg = _cfg(f"dem.wall_restitution={e_w}", *FRICTIONLESS)
    for v in (0.1, 1.0):
        assert wall_impact(cfg, v) == pytest.approx(e_w, abs=0.01)


@pytest.mark.dem
def test_viscoelastic_law_single_impacts():
    # e = dem.restitution at dem.viscoelastic_speed, and 1 - e ~ v^(1/5) around it
    cfg = _cfg("dem.collision_law=viscoelastic", "dem.wall_restitution=0.95",
               "dem.viscoelastic_speed=0.5", *FRICTIONLESS)
    e = {v: wall_impact(cfg, v) for v in (0.05, 0.5, 5.0)}
    assert e[0.5] == pytest.approx(0.95, abs=0.003)
    slope = math.log((1 - e[5.0]) / (1 - e[0.05])) / math.log(100.0)
    assert slope == pytest.approx(0.2, abs=0.02)
    assert "damping viscoelastic" in ContactModel.from_config(cfg).ball_wall


@pytest.mark.dem
def test_cooling_control_quick():
    """Frictionless e = 0.7 at nu = 0.1: a short version of the control (tolerance 0.03)."""
    plan = Plan(volume_fractions=(0.1,), atoms_per_run=500, T_end=0.8, min_batches=1, max_batches=1,
                wall_speeds=(0.5,))
    cal = calibrate(_cfg("dem.restitution=0.7", "dem.wall_restitution=0.7", *FRICTIONLESS), plan,
                    workers=1, progress=False)
    assert cal.per_fraction[0.1][0] == pytest.approx(0.7, abs=0.03)
    assert cal.e_w == pytest.approx(0.7, abs=0.01)
    assert all(r["box_over_Lc"] < 1 for r in cal.runs)


# ------------------------------------------------------------------ LAMMPS, slow
@pytest.mark.dem
@pytest.mark.slow
def test_cooling_control_e07():
    """The control: frictionless constant e = 0.7 comes back as 0.70 +- 0.01."""
    cal = calibrate(_cfg("dem.restitution=0.7", "dem.wall_restitution=0.7", *FRICTIONLESS),
                    Plan(volume_fractions=(0.1,), target_se=0.004, max_batches=4), workers=1,
                    progress=False)
    print("\ncontrol e = 0.7:", cal.per_fraction, cal.e0, cal.e0_se, cal.e_exponent_raw,
          cal.e_exponent_se, cal.e_w, cal.notes, f"{cal.wall_seconds:.0f} s")
    assert cal.e0 == pytest.approx(0.70, abs=0.01)
    # nu = 0.1 only (cost); at nu = 0.2 the particles cool a few per cent slower than Enskog
    # (velocity correlations), e_eff ~ 0.715 there (docs/calibrate.md)
    e, se, n = cal.per_fraction[0.1]
    assert se < 0.006  # the tolerance 0.01 is then ~2 SE
    assert abs(cal.e_exponent_raw) < 0.03  # constant restitution: no T dependence
    assert cal.e_w == pytest.approx(0.70, abs=0.01)


@pytest.mark.dem
@pytest.mark.slow
def test_friction_lowers_e_eff():
    base = ["dem.restitution=0.7", "dem.wall_restitution=0.7"]
    plan = Plan(volume_fractions=(0.1,), T_end=0.8, target_se=0.01, max_batches=2)
    smooth = calibrate(_cfg(*base, *FRICTIONLESS), plan, progress=False)
    rough = calibrate(_cfg(*base, "dem.friction=0.5", "dem.wall_friction=0"), plan, progress=False)
    e_s, se_s, _ = smooth.per_fraction[0.1]
    e_r, se_r, _ = rough.per_fraction[0.1]
    print("\nfriction 0 / 0.5:", smooth.per_fraction, rough.per_fraction)
    assert e_r < e_s - 3 * math.hypot(se_s, se_r)


@pytest.mark.dem
@pytest.mark.slow
def test_viscoelastic_exponent_recovered():
    """1 - e ~ v^(1/5) in the DEM gives e(T) = 1 - (1 - e0)(T/T0)^x with x = 0.1 +- 0.03."""
    # e = 0.8 at 0.25 m/s: the law's local exponent there is 0.087 (0.1 as 1 - e -> 0)
    cfg = _cfg("dem.collision_law=viscoelastic", "dem.restitution=0.8", "dem.wall_restitution=0.8",
               "dem.viscoelastic_speed=0.25", *FRICTIONLESS)
    plan = Plan(volume_fractions=(0.1,), target_se=0.004, max_batches=6)
    cal = calibrate(cfg, plan, workers=1, progress=False)
    print("\nviscoelastic:", cal.per_fraction, cal.e0, cal.e_exponent_raw, cal.e_exponent_se,
          [(w.T_mid, round(w.e, 4)) for w in cal.windows][:6], f"{cal.wall_seconds:.0f} s")
    assert cal.e_exponent_raw == pytest.approx(0.1, abs=0.03)
