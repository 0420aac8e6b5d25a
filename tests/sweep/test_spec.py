"""Sweep files: validation (one-line errors naming the key) and the points they give."""

from __future__ import annotations

from pathlib import Path

import pytest

from granflow.errors import GranflowError
from granflow.sweep import load_sweep, parse_sweep
from granflow.sweep.spec import config_hash, point_name

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "flight-time-vs-gamma.toml"


def test_example_sweep():
    s = load_sweep(EXAMPLE)
    assert s.dims == ["vibration.gamma", "bc"] and s.shape == (4, 2)
    assert [p.values for p in s.points[:2]] == [{"vibration.gamma": 2.0, "bc": "old"},
                                                {"vibration.gamma": 2.0, "bc": "new"}]
    for p in s.points:
        assert p.cfg.vibration.gamma == p.values["vibration.gamma"]
        assert p.cfg.bc == p.values["bc"]
        assert p.cfg.vibration.cycles == 8
    assert s.points[0].name == "vibration.gamma=2.0,bc=old"
    assert len({p.config_hash for p in s.points}) == 8


def test_set_as_nested_table_and_top_level_bc():
    a = parse_sweep({"base": "vibrated", "bc": "old", "set": {"vibration": {"cycles": 3}},
                     "grid": {"cell.n_balls": [51, 85]}})
    assert [p.cfg.cell.n_balls for p in a.points] == [51, 85]
    assert all(p.cfg.bc == "old" and p.cfg.vibration.cycles == 3 for p in a.points)


def test_base_config_path_relative_to_the_sweep_file(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "mine.toml").write_text('base = "vibrated"\n[vibration]\nfrequency = 12.0\n')
    (tmp_path / "sub" / "s.toml").write_text('base = "mine.toml"\n[grid]\n"vibration.gamma" = [2.0]\n')
    s = load_sweep(tmp_path / "sub" / "s.toml")
    assert s.points[0].cfg.vibration.frequency == 12.0


def test_hash_changes_with_config_not_with_naming():
    a = parse_sweep({"base": "vibrated", "grid": {"vibration.gamma": [2.0]}}).points[0]
    b = parse_sweep({"base": "vibrated", "set": {"vibration.cycles": 9},
                     "grid": {"vibration.gamma": [2.0]}}).points[0]
    c = parse_sweep({"base": "vibrated", "set": {"vibration": {"gamma": 2.0}},
                     "grid": {"cell.n_balls": [85]}}).points[0]
    assert a.config_hash != b.config_hash
    assert a.config_hash == c.config_hash == config_hash(a.cfg)


def test_point_names_are_safe_file_names():
    h = "ab" * 32
    assert point_name({"vibration.trajectory_csv": "../x/y.csv"}, h) == "vibration.trajectory_csv=.._x_y.csv"
    assert point_name({"k": "x" * 300}, h) == "point-" + h[:16]


@pytest.mark.parametrize("data, needle", [
    ({"grid": {"vibration.gamma": [2.0]}}, "needs 'base'"),
    ({"base": "nope", "grid": {"vibration.gamma": [2.0]}}, "base = 'nope'"),
    ({"base": "vibrated"}, "[grid]"),
    ({"base": "vibrated", "grid": {}}, "[grid]"),
    ({"base": "vibrated", "grid": {"vibration.gamma": []}}, "grid.vibration.gamma"),
    ({"base": "vibrated", "grid": {"vibration.gamma": 2.0}}, "non-empty list"),
    ({"base": "vibrated", "grid": {"vibration.gamma": [2.0, 2.0]}}, "repeat"),
    ({"base": "vibrated", "grid": {"vibration.gamma": [2.0, "x"]}}, "mixes"),
    ({"base": "vibrated", "grid": {"vibration.gamma": [float("nan")]}}, "finite"),
    ({"base": "vibrated", "grid": {"vibration": {"gamma": [2.0]}}}, "quotes"),
    ({"base": "vibrated", "grid": {"vibration.gamma": [-1.0]}}, "allowed: > 0"),
    ({"base": "vibrated", "grid": {"vibration.gamma": [2.0, 200.0]}}, "vibration.gamma=200.0"),
    ({"base": "vibrated", "grid": {"vibration.gama": [2.0]}}, "unknown config key 'vibration.gama'"),
    ({"base": "vibrated", "grid": {"bc": ["old", "mid"]}}, "bc"),
    ({"base": "vibrated", "set": {"bc": "old"}, "grid": {"bc": ["old"]}}, "both fixed"),
    ({"base": "vibrated", "bc": "old", "set": {"bc": "new"}, "grid": {"cell.n_balls": [5]}}, "top level"),
    ({"base": "vibrated", "engine": "lammps", "grid": {"bc": ["old"]}}, "engine"),
    ({"base": "vibrated", "nmae": 1, "grid": {"bc": ["old"]}}, "unknown sweep key 'nmae'"),
    ({"base": "vibrated", "grid": {"vibration.gamma": [2, 2.0]}}, "same configuration"),
    ({"base": "vibrated", "grid": {"vibration.gamma": [2.0], "cell.n_balls": list(range(1, 20001))}},
     "at most"),
])
def test_bad_sweeps_are_one_line_errors(data, needle):
    with pytest.raises(GranflowError) as e:
        parse_sweep(data)
    msg = str(e.value)
    assert "\n" not in msg
    assert needle in msg


def test_same_config_twice_is_an_error():
    """2 and 2.0 are distinct grid values but the same configuration (an int is accepted
    for a float; a float is not accepted for an integer: strict types)."""
    with pytest.raises(GranflowError, match="same configuration|repeat"):
        parse_sweep({"base": "vibrated", "grid": {"vibration.gamma": [2, 2.0]}})
    with pytest.raises(GranflowError, match="whole number"):
        parse_sweep({"base": "vibrated", "grid": {"cell.n_balls": [85, 85.0]}})


def test_missing_and_invalid_files(tmp_path):
    with pytest.raises(GranflowError, match="not found"):
        load_sweep(tmp_path / "none.toml")
    (tmp_path / "bad.toml").write_text("base = \n")
    with pytest.raises(GranflowError, match="sweep file .* not valid TOML"):
        load_sweep(tmp_path / "bad.toml")
    with pytest.raises(GranflowError, match="folder"):
        load_sweep(tmp_path)
