"""analysis.summarize reports every cycle of a period-k continuum run, cycle by cycle.

The reference is a synthetic record built by hand: a_b = +1 g in contact and -1 g in flight,
with take-off and landing phases chosen per cycle, sampled at 840 Hz; each event is then
known to within one frame (1/84 cycle at 10 Hz)."""
import math

import numpy as np
import pytest
import xarray as xr

from granflow.analysis import summarize

F, RATE, CYCLES = 10.0, 840.0, 12
FRAME = F / RATE  # one frame in cycles


def _record(flights, period_cycles):
    """a_b(t) with ``flights``: a list of (take-off, landing) in absolute cycles."""
    t = np.arange(int(CYCLES * RATE / F) + 1) / RATE
    ph = t * F
    air = np.zeros(t.size, bool)
    for off, on in flights:
        air |= (ph >= off) & (ph < on)
    a = np.where(air, -1.0, 1.0)
    ds = xr.Dataset({"a_b": ("time", a), "contact_bottom": ("time", np.where(air, 0.0, 1.0))},
                    coords={"time": t},
                    attrs={"scenario": "vibrated", "source": "continuum", "frequency": F})
    if period_cycles is not None:
        ds.attrs["period_cycles"] = period_cycles
    return ds


def test_period_two_each_cycle_reported_in_order():
    # even cycles: take-off 0.20, landing 0.55; odd cycles: 0.30, 0.85
    fl = [(c + (0.20 if c % 2 == 0 else 0.30), c + (0.55 if c % 2 == 0 else 0.85)) for c in range(CYCLES)]
    s = summarize(_record(fl, 2), smoothing=0.0)
    assert s["period_cycles"] == 2
    p = s["period"]
    assert [r["cycle"] for r in p] == [10, 11] and [r["of_period"] for r in p] == [1, 2]
    assert p[0]["takeoff_phase"] == pytest.approx(0.20, abs=FRAME)
    assert p[0]["landing_phase"] == pytest.approx(0.55, abs=FRAME)
    assert p[1]["takeoff_phase"] == pytest.approx(0.30, abs=FRAME)
    assert p[1]["landing_phase"] == pytest.approx(0.85, abs=FRAME)
    assert p[1]["flight_fraction"] == pytest.approx(0.55, abs=2 * FRAME)
    # the headline values are those of the last cycle, not an average of the two
    assert s["takeoff_phase"] == pytest.approx(0.30, abs=FRAME)


def test_flight_longer_than_a_cycle_leaves_the_other_cycle_empty():
    # take-off at 0.1 of every even cycle, landing 1.5 cycles later (in the odd cycle)
    fl = [(c + 0.1, c + 1.5) for c in range(0, CYCLES, 2)]
    s = summarize(_record(fl, 2), smoothing=0.0)
    p = s["period"]
    assert p[0]["cycle"] == 10 and p[0]["takeoff_phase"] == pytest.approx(0.1, abs=FRAME)
    assert p[0]["landing_phase"] == pytest.approx(1.5, abs=FRAME)
    assert math.isnan(p[1]["takeoff_phase"]) and math.isnan(p[1]["landing_phase"])


def test_period_three():
    offs = (0.10, 0.20, 0.30)
    fl = [(c + offs[c % 3], c + offs[c % 3] + 0.4) for c in range(CYCLES)]
    s = summarize(_record(fl, 3), smoothing=0.0)
    p = s["period"]
    assert [r["cycle"] for r in p] == [9, 10, 11]
    # cycles 9, 10, 11 are 0, 1, 2 mod 3
    for r, off in zip(p, offs):
        assert r["takeoff_phase"] == pytest.approx(off, abs=FRAME)
        assert r["landing_phase"] == pytest.approx(off + 0.4, abs=FRAME)


def test_no_period_attribute_no_period_rows():
    fl = [(c + 0.2, c + 0.6) for c in range(CYCLES)]
    s = summarize(_record(fl, None), smoothing=0.0)
    assert "period" not in s and math.isnan(s["period_cycles"])
