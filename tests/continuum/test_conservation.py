"""Mass is conserved to round-off under both wall conditions (SPEC §5)."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from granflow.continuum.grid import State

from .conftest import make_solver


@pytest.mark.parametrize("bc", ["old", "new"])
@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), gz=st.floats(-3.0, 3.0), gx=st.floats(-0.5, 0.5))
def test_mass_conserved_random_states(bc, seed, gz, gx):
    rng = np.random.default_rng(seed)
    s = make_solver(nx=3, nz=41, bc=bc)
    nx, nz = 3, 41
    rho = rng.uniform(0.0, 1.0, (nx, nz)) * (rng.uniform(size=(nx, nz)) > 0.2)
    st_ = State(rho, rng.normal(0, 0.5, (nx, nz)), rng.normal(0, 0.5, (nx, nz + 1)),
                rng.uniform(0.05, 2.0, (nx, nz)))
    if bc == "old":
        st_.w[:, 0] = st_.w[:, -1] = 0.0
    m0 = s.mass(st_)
    s.advance(st_, 3.0, lambda t: (gx, gz))
    assert abs(s.mass(st_) / m0 - 1.0) <= 1e-12
    assert st_.rho.min() >= 0.0 and st_.T.min() > 0.0


@pytest.mark.parametrize("bc", ["old", "new"])
def test_mass_conserved_long_vibrated_run(bc):
    """Ten drive cycles of the default vibrated case: relative mass drift <= 1e-12."""
    from granflow.config import load_config
    from granflow.scenarios.runner import run

    ds, _ = run(load_config("vibrated", [f"bc={bc}", "vibration.cycles=10", "vibration.periodic_tolerance=1"]))
    drift = np.abs(ds.mass.values - 1.0).max()
    assert drift <= 1e-12
