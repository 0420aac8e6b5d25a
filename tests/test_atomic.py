"""granflow.atomic: the one temp-file-then-rename writer every output goes through."""
import pytest

from granflow.atomic import atomic_write, write_text


def test_failed_write_leaves_neither_target_nor_temp(tmp_path):
    target = tmp_path / "out.txt"

    def boom(tmp):
        tmp.write_text("partial")
        raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError):
        atomic_write(target, boom)
    assert list(tmp_path.iterdir()) == []


def test_failed_rewrite_keeps_the_old_file(tmp_path):
    target = write_text(tmp_path / "out.txt", "old")
    with pytest.raises(RuntimeError):
        atomic_write(target, lambda tmp: (tmp.write_text("new half"), (_ for _ in ()).throw(RuntimeError())))
    assert target.read_text() == "old" and len(list(tmp_path.iterdir())) == 1
    write_text(target, "new")
    assert target.read_text() == "new"


def test_write_json_is_strict(tmp_path):
    """NaN and inf become null (undefined); numpy values become plain numbers; the file parses
    with a parser that rejects the non-standard NaN/Infinity tokens."""
    import json
    import math

    import numpy as np

    from granflow.atomic import write_json

    obj = {"nan": math.nan, "inf": np.float64("inf"), "ninf": -math.inf, "i": np.int64(3),
           "arr": np.array([1.5, np.nan]), "t": (np.float32(0.25), True), 7: "seven"}
    p = write_json(tmp_path / "x.json", obj)

    def bad(c):
        raise ValueError(c)

    back = json.loads(p.read_text(), parse_constant=bad)
    assert back == {"nan": None, "inf": None, "ninf": None, "i": 3, "arr": [1.5, None],
                    "t": [0.25, True], "7": "seven"}
    with pytest.raises(TypeError, match="object"):
        write_json(tmp_path / "y.json", {"x": object()})
    assert not (tmp_path / "y.json").exists()


def test_tracks_sidecar_is_strict_json(tmp_path):
    import json
    import math

    import pandas as pd

    from granflow.tracks import TracksMeta, read_tracks, write_tracks

    meta = TracksMeta(extra={"solver_wall_seconds": math.nan, "path": tmp_path})
    tr = pd.DataFrame({"frame": [0], "particle": [0], "x": [1.0], "z": [2.0]})
    write_tracks(tmp_path / "t.parquet", tr, meta)

    def bad(c):
        raise ValueError(c)

    side = json.loads((tmp_path / "t.json").read_text(), parse_constant=bad)
    assert side["extra"]["solver_wall_seconds"] is None and side["extra"]["path"] == str(tmp_path)
    assert read_tracks(tmp_path / "t.parquet")[2].extra["solver_wall_seconds"] is None
