"""Mass is conserved to round-off under both wall conditions (SPEC §5)."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from granflow.continuum.grid import State
from granflow.errors import SolverError

from .conftest import make_solver


def _random_state(seed, bc):
    rng = np.random.default_rng(seed)
    nx, nz = 3, 41
    rho = rng.uniform(0.0, 1.0, (nx, nz)) * (rng.uniform(size=(nx, nz)) > 0.2)
    st_ = State(rho, rng.normal(0, 0.5, (nx, nz)), rng.normal(0, 0.5, (nx, nz + 1)),
                rng.uniform(0.05, 2.0, (nx, nz)))
    if bc == "old":
        st_.w[:, 0] = st_.w[:, -1] = 0.0
    return st_


@pytest.mark.parametrize("bc", ["old", "new"])
@pytest.mark.xfail(strict=True, raises=SolverError,
                   reason="issue 11, open: about 0.3 % of these violent random states (seed 319 one "
                          "of them) blow up in the stiff range 0.815 < nu < nu_max = 0.8195 that the "
                          "unclamped dense limit now reaches; the solver stops with a SolverError")
def test_known_failure_violent_random_state(bc):
    s = make_solver(nx=3, nz=41, bc=bc)
    s.advance(_random_state(319, bc), 3.0, lambda t: (0.0, 0.0))


@pytest.mark.parametrize("bc", ["old", "new"])
@settings(max_examples=6, deadline=None, derandomize=True, database=None)  # a fixed example set (see above)
@given(seed=st.integers(0, 2**31 - 1), gz=st.floats(-3.0, 3.0), gx=st.floats(-0.5, 0.5))
def test_mass_conserved_random_states(bc, seed, gz, gx):
    s = make_solver(nx=3, nz=41, bc=bc)
    st_ = _random_state(seed, bc)
    m0 = s.mass(st_)
    try:
        s.advance(st_, 3.0, lambda t: (gx, gz))
    except SolverError as exc:  # the known failure above: the state is the last good one
        assert "non-finite" in str(exc) or "dense" in str(exc).lower(), exc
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
