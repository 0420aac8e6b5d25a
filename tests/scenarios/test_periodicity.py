"""Vibrated runs are extended until periodic; a genuine period-2 state is reported as such."""
import math
from types import SimpleNamespace

import numpy as np
import pytest

from granflow.errors import SolverError
from granflow.scenarios.observers import Periodicity, RunContext, cycle_change

PER = 20  # frames per cycle


def _drive(profile, cycles, min_cycles=3, tol=0.01):
    """Feed a Periodicity observer frame by frame with nu(frame) = profile(cycle, phase);
    returns (observer, frames handled)."""
    n_frames = cycles * PER + 1
    nu = np.zeros((n_frames, 4))
    rec = SimpleNamespace(nu=nu, n=0)
    setup = SimpleNamespace(period=1.0, output_dt=1.0 / PER, t_start=0.0, min_cycles=min_cycles,
                            periodic_tolerance=tol)
    ctx = RunContext(None, setup, np.arange(n_frames) / PER, None, 1.0)
    obs = Periodicity(rec)
    ctx.frame = 1
    obs.start(ctx)
    for j in range(n_frames):
        c, ph = divmod(j, PER)
        nu[j] = profile(c, ph / PER) * np.array([1.0, 0.8, 0.5, 0.1])
        rec.n = j + 1
        if j > 0:
            obs.handle(None, j)
            if ctx.stop:
                return obs, j
    return obs, n_frames - 1


def base(ph):
    return 0.4 + 0.3 * math.sin(2 * math.pi * ph)


def test_cycle_change_by_hand():
    # two cycles of a constant profile that jumps by 0.1 between cycles; range 0.1 -> 1.0
    nu = np.concatenate([np.full((PER, 1), 0.2), np.full((PER, 1), 0.3)])
    assert cycle_change(nu, 2 * PER, PER, 1) == pytest.approx(1.0)
    nu[PER:] = 0.2 + 1e-3
    nu[3] = nu[PER + 3] = 0.1  # range 0.101, change 0.001 (0 at phase 3)
    assert cycle_change(nu, 2 * PER, PER, 1) == pytest.approx(0.001 / 0.101, rel=1e-9)
    # a fractional number of frames per cycle interpolates the lagged cycle linearly
    ramp = np.arange(45.0)[:, None]  # nu = frame: shifted by 20.5 frames -> change 20.5/44
    assert cycle_change(ramp, 45, 20.5, 1) == pytest.approx(20.5 / 44, rel=1e-12)


def test_converging_run_stops_at_first_periodic_cycle():
    obs, j = _drive(lambda c, ph: base(ph) + 0.1 * 0.5 ** c, cycles=40)
    # change between cycles c-1, c: 0.1 * 0.5^c * (range 0.6+) -> below 1 % from c = 4..5
    assert obs.result["period_cycles"] == 1
    assert obs.result["periodicity_change"] <= 0.01
    assert obs.result["cycles_used"] == j // PER < 10


def test_genuine_period_two_is_reported_as_period_two():
    obs, j = _drive(lambda c, ph: base(ph) + 0.05 * (-1) ** c, cycles=40)
    assert obs.result["period_cycles"] == 2
    assert obs.result["periodicity_change"] > 0.1 and obs.result["periodicity_change_2"] <= 0.01


def test_decaying_alternation_is_not_taken_for_period_two():
    """Alternation decaying by 0.7 per cycle: n vs n-2 is small early, but the state is
    converging to period 1, which is what must be reported."""
    obs, j = _drive(lambda c, ph: base(ph) + 0.05 * (-0.7) ** c, cycles=40)
    assert obs.result["period_cycles"] == 1


def test_never_periodic_is_a_clear_error():
    with pytest.raises(SolverError, match="not periodic after 12 cycles.*vibration.max_cycles"):
        _drive(lambda c, ph: base(ph) + 0.05 * math.sin(1.3 * c), cycles=12)


def test_default_vibrated_runs_are_periodic(runs):
    for bc in ("new", "old"):
        a = runs["vibrated", bc].attrs
        assert a["cycles_used"] >= 10 and a["period_cycles"] in (1, 2)
        key = "periodicity_change" if a["period_cycles"] == 1 else "periodicity_change_2"
        assert a[key] <= 0.01
        assert runs["vibrated", bc].sizes["cycle"] == a["cycles_used"]


def test_one_cycle_smoke_run_is_neither_extended_nor_checked():
    from granflow.config import load_config
    from granflow.scenarios.runner import run

    ds, _ = run(load_config("vibrated", ["vibration.cycles=1", "grid.nz=41"]))
    assert ds.attrs["cycles_used"] == 1 and ds.attrs["period_cycles"] == 0
    assert ds.sizes["cycle"] == 1
