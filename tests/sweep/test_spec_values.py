"""Sweep files by hand: the point hash (what a point file must match), names, the grid's
dims and shape, and the exact one-line errors of each rule (SPEC §10)."""

from __future__ import annotations

import hashlib
import json

import pytest

from granflow.config import ConfigError, load_config
from granflow.errors import GranflowError
from granflow.hashing import config_hash as raw_hash
from granflow.hashing import file_sha256
from granflow.sweep import load_sweep, parse_sweep
from granflow.sweep.spec import POINT_SCHEMA, SweepError, config_hash, point_name


def _err(data) -> str:
    with pytest.raises(SweepError) as e:
        parse_sweep(data)
    assert "\n" not in str(e.value)
    return str(e.value)


def test_point_hash_is_the_sha256_of_the_compact_sorted_json():
    cfg = load_config("vibrated")
    body = {"engine": "continuum", "schema": POINT_SCHEMA, "config": cfg.model_dump(mode="json")}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"))
    assert config_hash(cfg) == hashlib.sha256(text.encode()).hexdigest()
    assert POINT_SCHEMA == 1  # bumping it recomputes every stored point: deliberate only
    dem = dict(body, engine="dem", repeats=3)
    text = json.dumps(dem, sort_keys=True, separators=(",", ":"))
    assert config_hash(cfg, "dem", 3) == hashlib.sha256(text.encode()).hexdigest()
    # repeats only count for the particles
    assert config_hash(cfg, "continuum", 3) == config_hash(cfg)


def test_raw_hash_lengths_and_separators():
    h = raw_hash({"b": 1, "a": [1, 2]})
    assert len(h) == 64 and h == hashlib.sha256(b'{"a": [1, 2], "b": 1}').hexdigest()
    assert raw_hash({"b": 1, "a": [1, 2]}, compact=True) == \
        hashlib.sha256(b'{"a":[1,2],"b":1}').hexdigest()
    assert raw_hash({"a": 1}, length=7) == hashlib.sha256(b'{"a": 1}').hexdigest()[:7]


def test_file_hash_reads_in_chunks(tmp_path):
    p = tmp_path / "f.bin"
    data = bytes(range(256)) * 41  # 10496 bytes: not a multiple of the chunk
    p.write_bytes(data)
    want = hashlib.sha256(data).hexdigest()
    assert file_sha256(p, chunk=1000) == want and file_sha256(p, chunk=1) == want
    assert file_sha256(p) == want
    (tmp_path / "empty").write_bytes(b"")
    assert file_sha256(tmp_path / "empty") == hashlib.sha256(b"").hexdigest()


def test_grid_order_dims_shape_names_and_fixed_values():
    s = parse_sweep({"base": "vibrated", "scenario": "vibrated", "set": {"vibration.cycles": 3},
                     "grid": {"bc": ["old", "new"], "vibration.gamma": [2.0, 2.5, 3.0]}})
    assert s.dims == ["bc", "vibration.gamma"] and s.shape == (2, 3)
    assert s.fixed == {"vibration.cycles": 3, "scenario": "vibrated"}
    assert s.engine == "continuum" and s.repeats == 1 and s.base == "vibrated"
    assert [p.index for p in s.points] == [(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2)]
    p = s.points[4]
    assert p.values == {"bc": "new", "vibration.gamma": 2.5}
    assert p.name == "bc=new,vibration.gamma=2.5" and p.file_name == "bc=new,vibration.gamma=2.5.nc"
    assert p.cfg.bc == "new" and p.cfg.vibration.gamma == 2.5 and p.cfg.vibration.cycles == 3
    assert p.config_hash == config_hash(p.cfg)
    base = s.base_config()
    assert base.vibration.cycles == 3 and base.vibration.gamma == load_config("vibrated").vibration.gamma
    # integer values keep their text
    n = parse_sweep({"base": "vibrated", "grid": {"cell.n_balls": [51]}}).points[0]
    assert n.name == "cell.n_balls=51"


def test_point_names_fall_back_to_the_hash():
    h = "0123456789abcdef" * 4
    assert point_name({"a": 1.5, "b": "x y"}, h) == "a=1.5,b=x_y"
    assert point_name({"k": "x" * 146}, h) == "k=" + "x" * 146  # 148 characters: kept
    assert point_name({"k": "x" * 148}, h) == "k=" + "x" * 148  # 150: kept
    assert point_name({"k": "x" * 149}, h) == "point-0123456789abcdef"  # 151: too long
    assert point_name({}, h) == "point-0123456789abcdef"
    assert point_name({"k": "x"}, h) == "k=x"
    assert point_name({"k": ".x"}, h) == "k=.x"  # only a leading '.' or '-' of the whole name


def test_clashing_sanitised_names_get_their_hashes():
    # "a b.csv" and "a?b.csv" both sanitise to "a_b.csv": the second point is named by hash
    spec = parse_sweep({"base": "vibrated",
                        "grid": {"vibration.trajectory_csv": ["a b.csv", "a?b.csv"]}})
    first, second = spec.points
    assert first.name == "vibration.trajectory_csv=a_b.csv"
    assert second.name == "point-" + second.config_hash[:16]


def test_each_rule_has_its_exact_error():
    g = {"vibration.gamma": [2.0]}
    assert _err([]) == "a sweep file must be a TOML table"
    assert _err({"base": 3, "grid": g}).startswith("invalid value base = 3: a preset (")
    assert _err({"base": "", "grid": g}).startswith("invalid value base = '': a preset (")
    assert _err({"base": "vibrated", "repeats": 2, "grid": g}) == \
        "'repeats' applies only to engine = \"dem\""
    for bad in (True, 0, 1001, 2.0):
        assert _err({"base": "vibrated", "engine": "dem", "repeats": bad, "grid": g}) == \
            f"invalid value repeats = {bad!r}: allowed: integers >= 1 and <= 1000"
    assert _err({"base": "vibrated", "set": [1], "grid": g}) == \
        "invalid value set = [1]: must be a table of dotted keys"
    assert _err({"base": "vibrated", "set": {"vibration.1x": 2}, "grid": g}) == \
        "invalid key set.'1x': use dotted config keys like 'vibration.gamma'"
    assert _err({"base": "vibrated", "grid": {"vibration..gamma": [2.0]}}) == \
        "invalid key grid.'vibration..gamma': use dotted config keys like 'vibration.gamma'"
    assert _err({"base": "vibrated", "grid": {"vibration.gamma": [True]}}) == \
        "invalid value grid.vibration.gamma = True: allowed: numbers or strings"
    assert _err({"base": "vibrated", "grid": {"vibration.gamma": [[2.0]]}}) == \
        "invalid value grid.vibration.gamma = [2.0]: allowed: numbers or strings"
    assert _err({"base": "vibrated", "grid": {"vibration.gamma": [float("inf")]}}) == \
        "invalid value grid.vibration.gamma = inf: must be finite"
    for s in ("", "x" * 201, "a\tb"):
        assert _err({"base": "vibrated", "grid": {"bc": [s]}}) == \
            f"invalid value grid.bc = {s!r}: strings must be 1-200 printable characters"
    assert _err({"base": "vibrated", "bc": "old", "grid": {"bc": ["new"]}}) == \
        "key 'bc' is both fixed ([set]/top level) and swept ([grid])"
    assert _err({"base": "vibrated", "scenario": "vibrated", "set": {"scenario": "vibrated"},
                 "grid": g}) == "key 'scenario' is given both at the top level and in [set]"
    assert _err({"base": "vibrated", "grid": {"engine": ["dem"]}}) == "'engine' cannot be swept"
    assert _err({"base": "vibrated", "grid": {"vibration.gamma": [2.0, 3.0],
                                              "cell.n_balls": list(range(1, 5002))}}) == \
        "sweep has 10002 points: allowed: at most 10000"
    with pytest.raises(ConfigError, match=r"^invalid value vibration.gamma = -1.0: allowed"):
        parse_sweep({"base": "vibrated", "set": {"vibration.gamma": -1.0}, "grid": {"bc": ["old"]}})
    # a string of 200 printable characters is fine (as a value; the config then rejects it)
    msg = _err({"base": "vibrated", "grid": {"bc": ["x" * 200]}})
    assert msg.startswith("sweep point (bc=" + "x" * 200 + "): ")


def test_sweep_file_errors_name_the_sweep_file(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text("base = \n")
    with pytest.raises(GranflowError) as e:
        load_sweep(p)
    assert str(e.value).startswith(f"sweep file '{p}'")
    with pytest.raises(GranflowError) as e:
        load_sweep(tmp_path)
    assert str(e.value) == f"sweep file '{tmp_path}' is a folder"
    # an absolute base path is taken as it is, a missing one is named
    cfgp = tmp_path / "mine.toml"
    cfgp.write_text('base = "vibrated"\n')
    assert parse_sweep({"base": str(cfgp), "grid": {"bc": ["old"]}}).base == str(cfgp)
    msg = _err({"base": "gone.toml", "grid": {"bc": ["old"]}})
    assert msg.endswith("and no config file 'gone.toml'")


def test_more_exact_errors_and_what_the_spec_keeps(tmp_path, monkeypatch):
    g = {"vibration.gamma": [2.0]}
    assert _err({"grid": g}) == "sweep needs 'base' (a preset: freefall, vibrated, waves, leidenfrost, or a config path)"
    assert _err({"base": 3, "grid": g}) == \
        "invalid value base = 3: a preset (freefall, vibrated, waves, leidenfrost) or a config path"
    assert _err({"base": "gone.toml", "grid": g}) == \
        "invalid value base = 'gone.toml': not a preset (freefall, vibrated, waves, leidenfrost) and no config file 'gone.toml'"
    assert _err({"base": "vibrated", "grid": {}}) == \
        "sweep needs a non-empty [grid] table: one list of values per dotted key"
    for k in ("base", "repeats"):
        assert _err({"base": "vibrated", "grid": {k: ["x"]}}) == f"'{k}' cannot be swept"
    # a point's own error names all its swept values
    assert _err({"base": "vibrated", "grid": {"vibration.gamma": [200.0], "bc": ["old"]}}).startswith(
        "sweep point (vibration.gamma=200.0, bc=old): invalid value vibration.gamma = 200.0")
    # a swept key that is both a value and a table: the point's one-line SweepError
    assert _err({"base": "vibrated", "grid": {"vibration.gamma": [2.0], "vibration.gamma.x": [1]}}) \
        == "sweep point (vibration.gamma=2.0, vibration.gamma.x=1): key 'vibration.gamma.x' " \
           "conflicts with key 'gamma'"
    # the point limit is inclusive
    monkeypatch.setattr("granflow.sweep.spec.MAX_POINTS", 4)
    assert len(parse_sweep({"base": "vibrated", "grid": {"vibration.gamma": [1.0, 2.0, 3.0, 4.0]}}).points) == 4
    assert _err({"base": "vibrated", "grid": {"vibration.gamma": [1.0, 2.0, 3.0, 4.0, 5.0]}}) == \
        "sweep has 5 points: allowed: at most 4"
    # the spec keeps its file, engine and repeats; a long name falls back to the point's hash
    p = tmp_path / "s.toml"
    p.write_text('base = "vibrated"\nengine = "dem"\nrepeats = 3\n[grid]\n"vibration.gamma" = [2.0]\n')
    s = load_sweep(p)
    assert s.path == p and s.engine == "dem" and s.repeats == 3
    assert s.points[0].config_hash == config_hash(s.points[0].cfg, "dem", 3)
    cfg = load_config("vibrated")
    assert config_hash(cfg, "dem") == config_hash(cfg, "dem", 1) != config_hash(cfg, "dem", 2)
    long = parse_sweep({"base": "vibrated", "grid": {"vibration.trajectory_csv": ["x" * 160]}}).points[0]
    assert long.name == "point-" + long.config_hash[:16]


def test_engine_and_duplicate_point_messages():
    assert _err({"base": "vibrated", "engine": "lammps", "grid": {"bc": ["old"]}}) == \
        "invalid value engine = 'lammps': allowed: continuum, dem"
    assert _err({"base": "vibrated", "grid": {"vibration.gamma": [2, 2.0]}}) == \
        "two sweep points resolve to the same configuration (a swept key has no effect?)"


def test_set_and_top_level_errors_name_their_place():
    g = {"vibration.gamma": [2.0]}
    assert _err({"base": "vibrated", "nmae": 1, "grid": g}) == \
        "unknown sweep key 'nmae' (allowed: base, engine, repeats, set, grid, bc, scenario)"
    assert _err({"base": "vibrated", "set": {"vibration.cycles": True}, "grid": g}) == \
        "invalid value set.vibration.cycles = True: allowed: numbers or strings"
    assert _err({"base": "vibrated", "bc": "", "grid": g}) == \
        "invalid value <top>.bc = '': strings must be 1-200 printable characters"
    with pytest.raises(SweepError):  # an empty table in [set]: the sweep's own error
        parse_sweep({"base": "vibrated", "set": {"vibration": {}}, "grid": g})
    s = parse_sweep({"base": "vibrated", "engine": "dem", "repeats": 1000, "grid": g})
    assert s.repeats == 1000  # the limit is inclusive
    h = "0123456789abcdef" * 4
    assert point_name({".k": 1}, h) == "point-0123456789abcdef"  # no hidden files
    assert point_name({"-k": 1}, h) == "point-0123456789abcdef"  # no option-like names
