"""The x-uniform fast path (solver.x_uniform_fast_path): an x-periodic state that is the
same in every column is stepped on one column of width W and copied. It must give the run
of the nx columns, and it must not be taken when the state or the forcing has x-structure."""

import numpy as np
import pytest

from granflow.config import load_config
from granflow.scenarios.runner import prepare, run

# x-face counters: the one-column step has no x-faces, whose inertia floor in vacuum the nx
# columns count (a no-op there: u stays 0); every other variable must agree.
_X_FACE_ONLY = {"inertia_floor_count"}
# diagnostics whose values are area fractions of single cells: their round-off is that of
# nu (relative to nu's range), not relative to their own maximum (limiter_nu_max is at most
# ~0.004 here, and a 1e-14 difference of a cell's nu is 2e-12 of that)
_NU_VALUED = {"limiter_nu_max", "muscl_nu_max", "nu_max"}


@pytest.mark.parametrize("scheme", ["euler", "extrap2"])
@pytest.mark.parametrize("bc", ["new", "old"])
def test_uniform_columns_give_the_nx_column_run(bc, scheme):
    # explicit numerics (those the fast path was verified with): at the issue-11 defaults
    # (dt_max 4e-4 s, superbee, upwind wall face) the round-off difference of the two paths is
    # amplified by the dynamics (measured, old wall, euler, nz = 81, 3 cycles: 984 vs 974 steps,
    # max |d nu| 0.02, landing 0.5104 vs 0.5098), so the comparison would test the dynamics'
    # sensitivity, not the fast path
    keys = [f"bc={bc}", "vibration.cycles=3", "vibration.periodic_tolerance=1", "grid.nz=81",
            f"solver.time_scheme={scheme}", "solver.dt_max=2e-4", "solver.density_limiter=van_leer",
            "solver.wall_face_density=mean"]
    fast, cost_f = run(load_config("vibrated", keys))
    slow, cost_s = run(load_config("vibrated", keys + ["solver.x_uniform_fast_path=false"]))
    assert cost_f["steps"] == cost_s["steps"]
    for name, var in slow.data_vars.items():
        if name in _X_FACE_ONLY or var.dtype.kind != "f":
            continue
        a, b = fast[name].values, var.values
        ref = slow["nu"].values if name in _NU_VALUED else b
        scale = max(float(np.nanmax(np.abs(ref))), 1e-300)
        # round-off: the skipped x terms are exact zeros, fastmath may reorder the rest
        assert np.nanmax(np.abs(a - b)) <= 1e-12 * scale, name
    # the counters of cells are per cell of the nx columns: limiter activations are equal
    assert float(fast["limiter_count"].sum()) == float(slow["limiter_count"].sum())


def test_fast_path_taken_only_for_uniform_states():
    solver, setup = prepare(load_config("vibrated", ["grid.nz=41"]))
    st = setup.initial.copy()
    assert solver.x_uniform(st, 0.0, None)
    assert not solver.x_uniform(st, 0.1, None)          # an x body force
    assert not solver.x_uniform(st, 0.0, (0.1, -1.0))   # ... at the half step
    t = st.T.copy()
    st.T[2, 5] *= 1.0 + 1e-15                           # one cell of one column differs
    assert not solver.x_uniform(st, 0.0, None)
    st.T[:] = t
    st.u[3, 7] = 1e-300                                 # any x-motion
    assert not solver.x_uniform(st, 0.0, None)
