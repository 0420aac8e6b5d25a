"""Every safety net is counted and recorded; the default runs use none that moves matter."""
import numpy as np
import pytest

from granflow.config import load_config
from granflow.continuum.solver import NET_GROUPS, NET_NAMES
from granflow.errors import SolverError
from granflow.scenarios.runner import run

MOVING = [n for n, g in zip(NET_NAMES, NET_GROUPS) if g == "net"]


def _check_clean(ds, nu_c=0.82, fringe_nu=0.01):
    for name in NET_NAMES:  # every net is in the dataset, per frame and as a total
        assert ds[f"{name}_count"].attrs["units"] == "1"
        assert ds.attrs[f"{name}_total"] == int(ds[f"{name}_count"].sum())
    for name in MOVING:  # nothing that moves mass, energy or momentum acted
        assert ds.attrs[f"{name}_total"] == 0, name
    # the positivity limiter acts, but only in the dilute fringe
    assert ds.attrs["limiter_nu_max"] < fringe_nu
    if fringe_nu <= 0.01:
        assert ds.attrs["limiter_dense_total"] == 0
    assert float(ds.nu_max.max()) == ds.attrs["nu_max"] < nu_c
    assert "net_warnings" not in ds.attrs


@pytest.mark.parametrize("key", [("freefall", "new"), ("freefall", "old"),
                                 ("vibrated", "new"), ("vibrated", "old")])
def test_default_runs_use_no_net_that_moves_matter(runs, key):
    ds = runs[key]
    _check_clean(ds)
    # at the defaults (dt_max 2e-4 s) the positivity limiter may not act at all (measured: 0 in
    # the new-wall runs); its counter is shown live by test_limiter_counter_is_live
    assert ds.attrs["empty_cell_total"] > 0  # vacuum above the layer is counted


@pytest.mark.parametrize("n_balls", [51, pytest.param(117, marks=pytest.mark.slow)])
@pytest.mark.parametrize("bc", ["new", "old"])
def test_paper_range_runs_clean(n_balls, bc):
    """N = 51 and 117 (the paper's range), vibrated, 10 cycles: nu < nu_c, no moving net."""
    ds, _ = run(load_config("vibrated", [f"bc={bc}", f"cell.n_balls={n_balls}"]))
    # measured at the issue-11 defaults (upwind wall-face density): the limiter acts only in
    # cells with nu <= 7.9e-9 at N = 51, 85, 102, 117, both walls (docs/continuum.md); with the
    # former mean wall face it reached nu = 0.013 at N = 117
    _check_clean(ds)
    if n_balls == 117:  # the dense limit is exercised: p_jam carries the kick above 0.815
        assert 0.815 < ds.attrs["nu_max"] < 0.82


def _packed_freefall(extra):
    return load_config("freefall", ["freefall.pack_time=0.03", "freefall.ramp_time=0.01",
                                    "freefall.fall_time=0.01", "solver.nu_max=0.80", *extra])


def test_net_past_warn_budget_warns_on_stderr_and_in_attrs(capsys):
    """With the cap below the packed density (0.806) the cap must act; past the warn budget
    the run warns on stderr and writes the attribute."""
    ds, _ = run(_packed_freefall(["solver.net_budget_warn=0", "solver.net_budget_fail=1"]))
    assert ds.attrs["cap_total"] > 0
    assert np.pi / 4 * 0 <= ds.attrs["nu_max"] <= 0.80 * (1 + 1e-12)
    assert "cap" in ds.attrs["net_warnings"]
    assert "safety net 'cap'" in capsys.readouterr().err


def test_net_past_fail_budget_is_a_solver_error():
    with pytest.raises(SolverError, match="safety net 'cap'.*net_budget_fail"):
        run(_packed_freefall(["solver.net_budget_warn=0", "solver.net_budget_fail=1e-9"]))


def test_budget_fractions_are_per_euler_substep():
    """extrap2 sums its counters over 3 Euler sub-steps: the budget divides by them too.
    10 cells, 200 steps of 3 sub-steps, 6 activations of net 0 per step: 6 * 200 / (200 * 3
    * 10) = 0.2 (with substeps = 1 it would be 0.6)."""
    from types import SimpleNamespace

    from granflow.scenarios.observers import Budgets, NetBudget

    b = NetBudget(Budgets(), n_cells=10, substeps=3)
    nets = np.zeros(len(NET_NAMES))
    nets[0] = 6.0
    for _ in range(200):
        b.step(None, 0.0, SimpleNamespace(nets=nets))
    assert b.fractions()[0] == pytest.approx(0.2, rel=1e-15)
    assert NetBudget(Budgets(), n_cells=10).substeps == 1


def test_estimate_counts_substeps():
    """The work estimate of extrap2 is 3 Euler sub-steps per step, of euler 1."""
    from granflow.scenarios.estimate import estimate_run

    e2 = estimate_run(load_config("vibrated", ["solver.time_scheme=extrap2"]))
    e1 = estimate_run(load_config("vibrated", ["solver.time_scheme=euler"]))
    assert (e2.substeps, e1.substeps) == (3, 1)
    assert e2.steps == e1.steps  # same step limits
    assert e2.cell_steps == 3 * e1.cell_steps == 3.0 * e1.steps * 5 * 321


def test_default_run_records_substeps_per_step(runs):
    assert runs[("vibrated", "new")].attrs["substeps_per_step"] == 3


def test_limiter_counter_is_live():
    """The former numerics (nz 161, euler, van Leer, two-cell wall face) make the positivity
    limiter act in the vibrated new-wall run (5 660 activations over the default run,
    docs/continuum.md): its counter must see them."""
    from granflow.config import load_config
    from granflow.scenarios.runner import run
    ds, _ = run(load_config("vibrated", ["grid.nz=161", "solver.time_scheme=euler",
                                         "solver.density_limiter=van_leer",
                                         "solver.wall_face_density=mean", "vibration.cycles=3",
                                         "vibration.periodic_tolerance=1"]))
    assert ds.attrs["limiter_total"] > 0
    assert 0.0 < ds.attrs["limiter_nu_max"] < 0.05


class _Report:
    def __init__(self, cells: float):
        self.nets = np.zeros(len(NET_NAMES))
        self.nets[NET_NAMES.index("order_fallback")] = cells


def _budget_warnings(n_fallback, steps=100, substeps=3, cells_per_step=50.0):
    from granflow.scenarios.observers import Budgets, NetBudget

    # 50 cells; order_fallback_warn = 0.1 of the cell-steps (500 of 5000)
    b = NetBudget(Budgets(), n_cells=50, substeps=substeps)
    for j in range(steps):
        b.step(None, 1e-3, _Report(cells_per_step if j < n_fallback else 0.0))
    b.finish(None, None)
    return [w for w in b.warnings if "second order in time" in w]


def test_second_order_fallback_past_its_budget_warns():
    # every cell of 11 of 100 extrap2 steps kept its first-order result: 550 of 5000
    # cell-steps, past 0.1 (a count per cell and step: the 3 sub-steps do not multiply it)
    (w,) = _budget_warnings(11)
    assert "550 of 5000 cell-steps" in w and "solver.order_fallback_warn = 0.1" in w
    assert _budget_warnings(10) == []           # at the budget: no warning
    assert _budget_warnings(50, substeps=1) == []  # euler has no second order to lose
    # local fallbacks: 6 of 50 cells in every step (0.12) warn, 5 of 50 (0.1) do not
    assert len(_budget_warnings(100, cells_per_step=6.0)) == 1
    assert _budget_warnings(100, cells_per_step=5.0) == []
