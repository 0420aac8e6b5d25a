"""`granflow study` end to end: the continuum-only quick run in the fast set, the full
--quick run (with LAMMPS) in the slow set."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

GRANFLOW = Path(sys.executable).with_name("granflow")


def _run(args, tmp_path):
    return subprocess.run([str(GRANFLOW), *args], cwd=tmp_path, capture_output=True, text=True, timeout=2400)


def invoke(*args):
    """``granflow ARGS`` in-process: (exit code, stdout, stderr)."""
    from typer.testing import CliRunner

    from granflow.cli import app

    r = CliRunner().invoke(app, [str(a) for a in args])
    assert r.exception is None or isinstance(r.exception, SystemExit), repr(r.exception)
    return r.exit_code, r.stdout, r.stderr


def _check_outputs(out: Path, study: str, sources: list[str]):
    s = json.loads((out / "summary.json").read_text())
    assert s["study"] == study and s["quick"] is True
    assert sorted({p["source"] for p in s["points"]}) == sorted(sources)
    assert len(s["points"]) == 2 * len(sources)
    for p in s["points"]:
        assert p["waveform"] == "sine" and p["wall_seconds"] > 0
        assert p["S"] > 0 and p["gamma"] > 0
    html = (out / "report.html").read_text()
    assert "data:image/gif;base64," in html and html.count("data:image/png;base64,") >= 3
    assert "<script" not in html
    for f in ("snapshots.png", "T_maps.png", "spacetime_h.png", "scan.png", "animation.gif"):
        assert (out / f).stat().st_size > 1000
    # the T(x, z, phase) maps are in the report, right after the nu(x, z) snapshots
    assert s["figures"]["T_maps"] == "T_maps.png"
    assert html.index("alt='snapshots'") < html.index("alt='T_maps'") < html.index("alt='spacetime_h'")
    return s


def test_quick_continuum_only_waves_end_to_end(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    # grid.nx = 12 in a 24 D cell: cells coarser than the 1 D bins are kept as they are
    code, _, err = invoke("study", "waves", "--quick", "--sources", "new,old", "--out", "w",
                          "--set", "grid.nx=12")
    assert code == 0, err[-2000:]
    s = _check_outputs(tmp_path / "w", "waves", ["new", "old"])
    assert set(s["onsets"]["15 Hz"]) == {"new", "old"}
    # the S reported for Gamma 2 at 15 Hz, D = 3.175 mm: (2 g / omega)^2 / (g D)
    import math
    omega = 2 * math.pi * 15
    p = next(p for p in s["points"] if p["gamma"] == 2.0)
    assert p["S"] == pytest.approx((2 * 9.81 / omega) ** 2 / (9.81 * 3.175e-3), rel=1e-9)


def test_bad_study_and_sources_are_one_line_errors(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for args, word in ((["study", "ripples", "--quick"], "ripples"),
                       (["study", "waves", "--quick", "--sources", "lab"], "--sources"),
                       (["study", "waves", "--quick", "--values", "x"], "--values"),
                       (["study", "waves", "--quick", "--cycles", "4", "--transient", "3"], "--transient")):
        code, _, err = invoke(*args)
        assert code == 2, err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("granflow: error: ") and word in lines[0]
    assert not list(tmp_path.iterdir())  # nothing written


@pytest.mark.slow
@pytest.mark.dem
@pytest.mark.parametrize("study", ["waves", "leidenfrost"])
def test_quick_study_with_particles_end_to_end(tmp_path, study):
    res = _run(["study", study, "--quick", "--out", "s"], tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    _check_outputs(tmp_path / "s", study, ["particles", "new", "old"])
