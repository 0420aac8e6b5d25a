"""A continuum run driven by a measured plate trajectory (the drive: tests/test_drive.py)."""
import numpy as np
import pytest

from granflow.drive import half_sine, write_trajectory_csv
from granflow.units import amplitude_mm


def test_run_driven_by_measured_csv_matches_synthesised(tmp_path, runs):
    """A user CSV of the same half-sine (1 um noise) drives the continuum like the synthesis."""
    from granflow.analysis import summarize
    from granflow.config import load_config
    from granflow.errors import GranflowError
    from granflow.scenarios.runner import run

    t = np.arange(0, 4.1, 1 / 840.0)  # 41 cycles: the run goes on until periodic (17-25)
    z = half_sine(t, amplitude_mm(3.0, 10.0), 10.0) + np.random.default_rng(1).normal(0, 1e-3, t.size)
    p = tmp_path / "plate.csv"
    write_trajectory_csv(p, t, z)
    ds, _ = run(load_config("vibrated", [f"vibration.trajectory_csv={p}"]))
    meas, synth = summarize(ds), summarize(runs["vibrated", "new"])
    assert abs(meas["takeoff_phase"] - synth["takeoff_phase"]) < 0.02
    assert abs(meas["landing_phase"] - synth["landing_phase"]) < 0.02
    assert np.allclose(ds.z_plate.values, half_sine(ds.time.values, amplitude_mm(3.0, 10.0), 10.0),
                       atol=0.05)
    # both periodic within the 40 cycles. Not the same period or stopping cycle: the default
    # new-wall state is periodic within 1 % only just (lag-1 change wandering 2-4.6 %, lag-2
    # 0.3-1 %: docs/continuum.md), and 1 um of noise tips it (measured: period 1 after 17
    # cycles against period 2 after 25)
    for a in (ds.attrs, runs["vibrated", "new"].attrs):
        assert a["period_cycles"] >= 1 and a["cycles_used"] <= 40
    with pytest.raises(GranflowError, match="allowed: up to 40 cycles"):
        run(load_config("vibrated", [f"vibration.trajectory_csv={p}", "vibration.cycles=42",
                                     "vibration.max_cycles=42"]))
