"""The per-cycle reduction (SPEC §7): mean, SD and n over every analysed cycle of every
repeat, beside the pooled value from the phase-binned a_b (issue 13)."""

import math

import numpy as np
import pytest
from test_reproduce_units import _vib_particles

from granflow.compare.reproduce import particle_summary


def test_per_cycle_mean_sd_n_and_the_pooled_value_beside_it():
    pooled = _vib_particles(0.24, 0.6)
    # four cycles over two repeats; one never landed in the record (NaN landing, flight)
    tk = [0.20, 0.30, 0.25, 0.35]
    ld = [0.60, 0.70, np.nan, 0.65]
    pooled = pooled.assign(
        takeoff_phase=("cycle", tk), landing_phase=("cycle", ld),
        flight_fraction=("cycle", [l - t for t, l in zip(tk, ld)]))
    s = particle_summary(pooled, [pooled], "vibrated", 85, 1.0)
    pc = s["per_cycle"]
    sd = math.sqrt(0.0125 / 3)
    assert pc["takeoff_phase"] == pytest.approx({"mean": 0.275, "sd": sd, "se": sd / 2, "n": 4})
    # landing: 0.60, 0.70, 0.65 -> mean 0.65, deviations -0.05, 0.05, 0 -> var 0.005 / 2
    assert pc["landing_phase"] == pytest.approx({"mean": 0.65, "sd": 0.05, "se": 0.05 / math.sqrt(3), "n": 3})
    assert pc["flight_fraction"]["n"] == 3
    assert pc["flight_fraction"]["mean"] == pytest.approx((0.4 + 0.4 + 0.3) / 3)
    # the central value is the per-cycle mean (SPEC §7: the deterministic continuum is
    # compared with it); the pooled value, of the phase-binned a_b, stands beside it
    assert s["takeoff_phase"] == pytest.approx(0.275)
    assert s["takeoff_phase_pooled"] == pytest.approx(0.24, abs=0.05)
    assert s["takeoff_phase_pooled"] != s["takeoff_phase"]
