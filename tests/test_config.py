"""Configuration: defaults, dotted overrides, one-line validation errors."""
import pytest

from granflow.config import ConfigError, load_config


def test_paper_defaults():
    c = load_config("vibrated")
    assert (c.cell.n_balls, c.grid.nx, c.grid.nz) == (85, 5, 161)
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
