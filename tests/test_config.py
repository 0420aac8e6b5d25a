"""Configuration: defaults, dotted overrides, one-line validation errors."""
import pytest

from granflow.config import ConfigError, load_config


def test_paper_defaults():
    c = load_config("vibrated")
    # the paper's 5 x 161 grid was refined to 321 cells in z (issue 11: the landing phase
    # within 0.003 cycle of nz = 641; docs/decisions.md)
    assert (c.cell.n_balls, c.grid.nx, c.grid.nz) == (85, 5, 321)
    assert (c.solver.time_scheme, c.solver.dt_max) == ("extrap2", 2e-4)
    assert (c.solver.density_limiter, c.solver.wall_face_density) == ("superbee", "upwind")
    assert (c.material.e0, c.material.T0, c.wall.e_w, c.wall.mu_w) == (0.7, 1.0, 0.5, 0.0)
    assert c.vibration.gamma == 3.0 and c.vibration.frequency == 10.0
    assert c.material.nu0 == pytest.approx(5.89e-3, rel=1e-3)
    assert c.cell.t0 == pytest.approx(17.99e-3, rel=1e-3)


def test_dotted_overrides_and_top_level():
    c = load_config("vibrated", ["vibration.gamma=2.5", "grid.nz=81"], bc="old")
    assert c.vibration.gamma == 2.5 and c.grid.nz == 81 and c.bc == "old"


def test_toml_file_with_base(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text('base = "freefall"\nbc = "old"\n[cell]\nn_balls = 51\n')
    c = load_config(str(p))
    assert c.scenario == "freefall" and c.bc == "old" and c.cell.n_balls == 51


@pytest.mark.parametrize("ov,needle", [
    (["vibration.gamma=-1"], "vibration.gamma = -1: allowed: > 0.0"),
    (["grid.nz=3"], "grid.nz = 3: allowed: >= 9"),
    (["material.e0=1.5"], "material.e0 = 1.5: allowed: > 0.0 and <= 1.0"),
    (["nosuch.key=1"], "unknown config key 'nosuch'"),
    (["bc=sideways"], "bc = 'sideways'"),
    (["vibration.gamma"], "must be key=value"),
])
def test_errors_name_key_value_range(ov, needle):
    with pytest.raises(ConfigError) as e:
        load_config("vibrated", ov)
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_missing_and_invalid_files(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        load_config(str(tmp_path / "nope.toml"))
    p = tmp_path / "bad.toml"
    p.write_text("this is = = not toml")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(str(p))


@pytest.mark.parametrize("ov,needles", [
    # the probes and the cross-field rules: each message names both keys
    (["solver.dt_min=0.1", "solver.dt_max=0.001"], ["solver.dt_min = 0.1", "solver.dt_max = 0.001"]),
    (["material.jam_nu=0.85"], ["material.jam_nu = 0.85", "material.nu_c = 0.82"]),
    (["material.nu_f=0.83"], ["material.nu_f = 0.83", "material.nu_c = 0.82"]),
    (["solver.nu_max=0.83"], ["solver.nu_max = 0.83", "material.nu_c = 0.82"]),
    (["vibration.frequency=1000"], ["vibration.sample_rate = 840", "vibration.frequency = 1000",
                                    ">= 20000 Hz"]),
    (["vibration.frequency=50", "vibration.sample_rate=5000"], ["vibration.output_rate = 840", "vibration.frequency = 50",
                                  ">= 1000 Hz"]),
    (["vibration.smoothing=0.002"], ["vibration.smoothing = 0.002", "vibration.sample_rate = 840"]),
    (["analysis.smoothing=0.002"], ["analysis.smoothing = 0.002", "vibration.output_rate = 840"]),
    (["vibration.frequency=50", "vibration.sample_rate=5000", "vibration.output_rate=5000"],
     ["dem.frame_rate = 840"]),
    # issue 11: a run cannot give up before its minimum; a warning budget above its failure
    (["vibration.cycles=12", "vibration.max_cycles=11"],
     ["vibration.max_cycles = 11", "vibration.cycles = 12", "allowed: 12 to 100000"]),
    (["solver.net_budget_warn=0.002"], ["solver.net_budget_warn = 0.002", "solver.net_budget_fail = 0.001",
                                        "allowed: 0 to 0.001"]),
    (["solver.fringe_budget_warn=0.5", "solver.fringe_budget_fail=0.3"],
     ["solver.fringe_budget_warn = 0.5", "solver.fringe_budget_fail = 0.3"]),
])
def test_cross_field_errors_name_both_keys(ov, needles):
    with pytest.raises(ConfigError) as e:
        load_config("vibrated", ov)
    msg = str(e.value)
    assert "\n" not in msg
    for n in needles:
        assert n in msg, msg


def test_cross_field_boundaries_accepted():
    """Exactly 20 samples per cycle and a top-hat exactly 2 samples wide are allowed; 0 is off."""
    c = load_config("vibrated", ["vibration.frequency=42", "vibration.smoothing=0",
                                 "analysis.smoothing=0.002380952380952381"])
    assert c.vibration.frequency == 42.0
    load_config("freefall", ["solver.dt_min=1e-4", "solver.dt_max=2e-4"])  # free fall: no drive
    load_config("freefall", ["freefall.output_rate=50"])  # 12 frames in 0.25 s: allowed
    with pytest.raises(ConfigError, match="freefall.output_rate = 4 Hz gives fewer than 2 frames"):
        load_config("freefall", ["freefall.output_rate=4"])  # 1 frame after the flip
    # equal is allowed: max_cycles = cycles (no extension), warn = fail budgets
    c = load_config("vibrated", ["vibration.cycles=40", "vibration.max_cycles=40",
                                 "solver.net_budget_warn=0.001", "solver.fringe_budget_warn=0.2"])
    assert c.vibration.max_cycles == c.vibration.cycles == 40


@pytest.mark.parametrize("ov,needle", [
    (["vibration.gamma=true"], "vibration.gamma = True: must be a number"),
    (["grid.nz=true"], "grid.nz = True: must be a whole number"),
    (["grid.nz=81.0"], "grid.nz = 81.0: must be a whole number"),
    (["vibration.gamma='3'"], "vibration.gamma = '3': must be a number"),
    (["vibration.gamma=nan"], "vibration.gamma = nan: must be a finite number"),
    (["vibration.gamma=-inf"], "vibration.gamma = -inf: must be a finite number"),
    (["bc=1"], "bc = 1"),
    (["vibration.trajectory_csv=3"], "vibration.trajectory_csv = 3: must be a string"),
    ([f"dem.seed={2**63}"], "<= 9223372036854775807"),
    ([f"vibration.noise_seed={10**40}"], "<= 9223372036854775807"),
    (["cell.n_balls=" + "9" * 200], "..."),  # a huge integer stays one short line
])
def test_strict_types(ov, needle):
    with pytest.raises(ConfigError) as e:
        load_config("vibrated", ov)
    assert needle in str(e.value) and len(str(e.value)) < 200, str(e.value)


def test_ints_accepted_for_floats_and_int64_seed():
    c = load_config("vibrated", ["vibration.gamma=3", f"dem.seed={2**63 - 1}"])
    assert isinstance(c.vibration.gamma, float) and c.vibration.gamma == 3.0
    assert c.dem.seed == 2**63 - 1
