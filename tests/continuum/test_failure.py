"""A step that fails is retried smaller; a run that cannot continue names time, place, cause."""
import numpy as np
import pytest

from granflow.errors import SolverError

from .conftest import layer, make_solver


def test_unrecoverable_step_names_time_place_cause():
    s = make_solver(nz=41, bc="new")
    st = layer(s)
    st.t = 1.25
    st.T[0, 7] = np.nan  # a corrupted cell
    with pytest.raises(SolverError) as e:
        s.step(st, lambda t: (0.0, -1.0))
    msg = str(e.value)
    assert "t = 1.25" in msg and "column 0" in msg and "cell 7" in msg and "non-finite" in msg
    assert s.retries >= 5  # halved repeatedly down to dt_min before giving up
    assert np.isnan(st.T[0, 7]) and st.t == 1.25  # the state was not advanced


def test_runner_saves_last_good_state_on_failure(tmp_path, monkeypatch):
    from granflow.config import load_config
    from granflow.scenarios import runner

    cfg = load_config("freefall", ["freefall.fall_time=0.02", "freefall.pack_time=0.01",
                                   "freefall.ramp_time=0.01"])
    solver, setup = runner.prepare(cfg)
    setup.initial.T[:, 3] = -1.0  # negative temperature: the run cannot start
    ckpt = tmp_path / "run.ckpt.npz"
    with pytest.raises(SolverError) as e:
        runner.run(cfg, checkpoint=ckpt, prepared=(solver, setup))
    assert "last good state saved" in str(e.value)
    assert ckpt.exists()
