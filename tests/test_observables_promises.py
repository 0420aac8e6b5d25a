"""observables by hand (issue 13): the inelastic ball against an independent ballistic
root, the bouncing-ball flight on the half-sine, last_cycle and passage_times."""
import math

import numpy as np
import pytest
import xarray as xr

from granflow.observables import bouncing_ball_flight, inelastic_ball, last_cycle, passage_times

G = 9.81


def _half_sine_flight(gamma, f=10.0, n=200_000):
    """Take-off and landing phase of a completely inelastic ball on z = A max(0, sin wt),
    from the plate's own formulas on a fine grid (independent of granflow)."""
    w = 2 * math.pi * f
    A = gamma * G / w**2
    ph_off = math.asin(1 / gamma) / (2 * math.pi)  # plate decelerates faster than g
    t0 = ph_off / f
    z0, v0 = A * math.sin(w * t0), A * w * math.cos(w * t0)
    t = t0 + np.arange(1, n) * (2.0 / f) / n
    ball = z0 + v0 * (t - t0) - 0.5 * G * (t - t0) ** 2
    plate = A * np.maximum(0.0, np.sin(w * t))
    k = int(np.nonzero(ball <= plate)[0][0])
    return ph_off, t[k] * f


def test_inelastic_ball_on_a_sine_plate():
    f, gamma = 10.0, 3.0
    w = 2 * math.pi * f
    A = gamma * G / w**2
    t = np.arange(0, 0.3, 1e-5)
    zp, vp, ap = A * np.sin(w * t), A * w * np.cos(w * t), -A * w**2 * np.sin(w * t)
    z, events = inelastic_ball(t, zp, vp, ap, G)
    t_off, t_on = events[0]
    assert t_off * f == pytest.approx(math.asin(1 / 3) / (2 * math.pi), abs=2e-4)  # 0.0541
    # the landing: ballistic flight from the take-off state meets the plate again
    i = int(round(t_off / 1e-5))
    tau = t - t[i]
    ball = zp[i] + vp[i] * tau - 0.5 * G * tau**2
    k = i + 1 + int(np.nonzero(ball[i + 1:] <= zp[i + 1:])[0][0])
    assert t_on == pytest.approx(t[k], abs=2e-5)
    assert np.all(z[:i] == zp[:i]) and np.all(z[k:] >= zp[k:] - 1e-12)
    assert np.allclose(z[i + 1:k], ball[i + 1:k])


@pytest.mark.parametrize("gamma", [1.5, 3.0])
def test_bouncing_ball_flight_on_the_half_sine(gamma):
    off, on = _half_sine_flight(gamma)
    r = bouncing_ball_flight(gamma)
    assert r["takeoff_phase"] == pytest.approx(off, abs=1e-3)
    assert r["landing_phase"] == pytest.approx(on, abs=1e-3)
    assert r["flight_fraction"] == pytest.approx(on - off, abs=1e-3)


def test_bouncing_ball_never_leaves_below_gamma_one():
    r = bouncing_ball_flight(0.9)
    assert r["flight_fraction"] == 0.0 and math.isnan(r["takeoff_phase"])


def test_last_cycle():
    t = np.round(np.arange(0, 0.3501, 0.01), 10)
    ds = xr.Dataset({"a_b": ("time", t * 0)}, coords={"time": t}, attrs={"frequency": 10.0})
    one = last_cycle(ds)
    assert one.time.values[0] == pytest.approx(0.2) and one.time.values[-1] == pytest.approx(0.3)
    assert one.sizes["time"] == 11
    ds.attrs["source"] = "particles"
    assert last_cycle(ds).sizes["time"] == t.size
    del ds.attrs["frequency"], ds.attrs["source"]
    assert last_cycle(ds).sizes["time"] == t.size


def test_passage_times_by_hand():
    t = np.linspace(-0.01, 0.05, 61)  # 1 ms steps
    flux = np.where(t >= 0.0, 100.0 / 0.04, 0.0) * (t <= 0.04)  # 100 balls over 40 ms
    flux[t < 0] = 5000.0  # before t_start: ignored
    pt = passage_times(t, flux, 100.0, (0.0, 0.5, 0.9, 1.5), t_start=0.0)
    # trapezoid: the step at 40 ms is shared with the next sample (half a ms of ramp)
    assert pt[0.0] == pytest.approx(0.0, abs=1e-12)
    assert pt[0.5] == pytest.approx(0.02, abs=1e-9)
    assert pt[0.9] == pytest.approx(0.036, abs=1e-9)
    assert math.isnan(pt[1.5])
    # between samples: 50.5 balls at 2.5 per ms -> 20.2 ms (interpolated, not the sample before)
    assert passage_times(t, flux, 100.0, (0.505,), t_start=0.0)[0.505] == pytest.approx(0.0202, abs=1e-9)
    assert all(math.isnan(v) for v in passage_times(t[:1], flux[:1], 100.0).values())
