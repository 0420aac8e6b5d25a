"""The runner's observer protocol (scenarios.observers)."""
import inspect

import numpy as np
import pytest

from granflow.config import load_config
from granflow.scenarios import observers, runner
from granflow.scenarios.observers import BaseObserver
from granflow.scenarios.runner import prepare, run


class Log(BaseObserver):
    def __init__(self):
        self.events = []
        self.steps = 0

    def start(self, run):
        self.events.append(("start", run.frame))

    def step(self, state, dt, report):
        self.steps += 1

    def handle(self, state, frame):
        self.events.append(("frame", frame))

    def finish(self, state, error):
        self.events.append(("finish", error))


def test_observers_see_start_every_frame_every_step_and_finish():
    log = Log()
    progress = []
    ds, cost = run(load_config("vibrated", ["vibration.cycles=1", "grid.nz=41"]),
                   progress=lambda done, total: progress.append((done, total)), observers=[log])
    n = ds.sizes["time"]
    assert log.events == [("start", 0)] + [("frame", j) for j in range(n)] + [("finish", None)]
    assert log.steps == cost["steps"]
    assert len(progress) == n - 1 and progress[-1][1] > 0
    assert progress[-1][0] == pytest.approx(progress[-1][1])


def test_controller_state_round_trip():
    solver, setup = prepare(load_config("vibrated", ["grid.nz=41"]))
    sv = solver.controller_state()
    assert np.isnan(sv[4])  # no stability limit before the first step
    solver.restore_controller_state(np.array([1e-3, 2.0, 7, 1, 0.5]))
    assert (solver.dt_last, solver.amax, solver.steps, solver.retries) == (1e-3, 2.0, 7, 1)
    assert solver.controller_state()[4] == 0.5


def test_runner_reads_no_private_solver_attribute():
    for mod in (runner, observers):
        src = inspect.getsource(mod)
        assert "solver._" not in src and "._dt_stable" not in src
