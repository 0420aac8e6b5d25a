"""The validate report renders in headless Chromium with its embedded figures (a synthetic 2 x 3
matrix through the real assembly, figure and report code; skipped without chromium)."""

import base64
import io
import re
import shutil
import subprocess

import numpy as np
import pytest

from granflow.validate.matrix import assemble, counts

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = [pytest.mark.browser, pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed")]


def _chromium(tmp_path, *args):
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'chrome-profile'}", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def _point(g, n):
    tk, la = 0.1 + 0.05 * g, 0.5 + 0.0005 * n
    check = [{"text": "take-off phase: ...", "passed": g < 3}]
    return {"gamma": g, "n_balls": n,
            "experiment": {"takeoff_phase": tk, "takeoff_phase_sd": 0.03, "takeoff_phase_pooled": tk + 0.02,
                           "landing_phase": la, "landing_phase_sd": 0.05, "landing_phase_pooled": la - 0.02,
                           "takeoff_phase_n": 128},
            "new": {"takeoff_phase": tk - 0.04, "landing_phase": la + 0.05},
            "old": {"tension_start": 0.17, "tension_end": 0.45},
            "field_l1": {"new_vs_experiment": {"nu": 0.2, "T": 0.5}, "old_vs_experiment": {"nu": 0.25, "T": 0.6}},
            "verdicts": {"vibrated_new": {"claim": "vibrated_new", "title": "new leaves",
                                          "status": "confirmed" if g < 3 else "not confirmed", "checks": check},
                         "vibrated_old": {"claim": "vibrated_old", "title": "old sticks", "status": "confirmed",
                                          "checks": check}},
            "new_events_within_tolerance": g < 3, "particles_leave_plate": True}


def test_validate_report_renders_with_its_figures(tmp_path):
    from PIL import Image

    from granflow.validate.report import figures, write_report

    G, N = (2.0, 3.0), (51, 85, 117)
    pts = {(g, n): _point(g, n) for g in G for n in N}
    ds = assemble(pts, G, N)
    figs = figures(ds, tmp_path / "figures")
    summary = {"counts": counts(ds), "points": list(pts.values()),
               "metadata": {"quick": False, "repeats": 8, "calibrated": {"material.e0": 0.82},
                            "thresholds": {"phase_tol": 0.05}, "stages": [{"stage": "DEM sweep", "seconds": 1.0}]}}
    report = write_report(tmp_path / "report.html", summary, figs)
    text = report.read_text()
    assert "http://" not in text and "https://" not in text  # self-contained
    assert "confirmed at 3 of 6 points" in text  # new: the three Gamma = 2 points
    r = _chromium(tmp_path, "--dump-dom", report.resolve().as_uri())
    assert r.returncode == 0, r.stderr[-2000:]
    srcs = re.findall(r'<img[^>]*src="([^"]*)"', r.stdout)
    assert len(srcs) == 2
    for s in srcs:
        assert s.startswith("data:image/png;base64,")
        im = Image.open(io.BytesIO(base64.b64decode(s.split(",", 1)[1])))
        im.verify()
        assert im.size[0] > 300 and im.size[1] > 300
    shots = []
    for name, html_path in (("ok", report), ("broken", tmp_path / "broken.html")):
        if name == "broken":
            html_path.write_text(re.sub(r"data:image/png;base64,[A-Za-z0-9+/=]+", "data:image/png;base64,AAAA", text))
        shot = tmp_path / f"{name}.png"
        r = _chromium(tmp_path, f"--screenshot={shot}", "--window-size=1280,4000", "--hide-scrollbars",
                      html_path.resolve().as_uri())
        assert r.returncode == 0 and shot.exists(), r.stderr[-2000:]
        shots.append(np.asarray(Image.open(shot).convert("RGB")).astype(int))
    assert (shots[0].max(axis=2) < 250).sum() > 20000, "blank page"
    # the figures are drawn: the page with broken images differs in many pixels
    assert (np.abs(shots[0] - shots[1]).sum(axis=2) > 30).sum() > 20000
