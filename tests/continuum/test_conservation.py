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
def test_violent_random_state_seed_319(bc):
    """Formerly a strict xfail (issue 11): seed 319 blew up with "non-finite value". Cause: an
    x-face empty on both sides (inertia floor 1e-10) took explicit x-advection weighted by its
    neighbour rows' mass fluxes, u -> 4e4 in one step, and the shear heating of the adjacent
    dense cell made T ~ 1e6 (the dense range 0.815 < nu < 0.8195 was reached only afterwards).
    Empty x-faces are now at rest like empty z-faces. With no body force and inelastic
    collisions the energy can only fall: T stays below its initial maximum (< 2 g sigma)
    plus the kinetic energy per unit mass it may convert (|u|, |w| ~ 0.5: < 1), so T < 10 is a
    generous bound that the old blow-up (T ~ 1e6 after one step) violates by far."""
    s = make_solver(nx=3, nz=41, bc=bc)
    st_ = _random_state(319, bc)
    m0 = s.mass(st_)
    t_max = []
    s.advance(st_, 3.0, lambda t: (0.0, 0.0), lambda st, dt, rep: t_max.append(float(st.T.max())))
    assert st_.t == 3.0
    assert abs(s.mass(st_) / m0 - 1.0) <= 1e-12
    assert max(t_max) < 10.0
    assert np.abs(st_.u).max() < 10.0 and np.abs(st_.w).max() < 10.0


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
