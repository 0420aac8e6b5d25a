"""report.html renders in headless Chromium with its embedded images (skipped without chromium)."""

import base64
import io
import re
import shutil
import subprocess

import numpy as np
import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = [pytest.mark.browser,
              pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed")]


def _chromium(tmp_path, *args):
    prof = tmp_path / "chrome-profile"
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={prof}", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def _rgb(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def check_renders(report, tmp_path):
    """The DOM has every <img> as a decodable data: URI PNG; the page is not blank; the
    images are drawn (a copy with broken images differs from it in many pixels)."""
    from PIL import Image

    r = _chromium(tmp_path, "--dump-dom", report.resolve().as_uri())
    assert r.returncode == 0, r.stderr[-2000:]
    dom = r.stdout
    assert "Verdict per claim" in dom
    srcs = re.findall(r'<img[^>]*src="([^"]*)"', dom)
    assert srcs, "no <img> in the rendered DOM"
    for s in srcs:
        assert s.startswith("data:image/png;base64,"), s[:60]
        im = Image.open(io.BytesIO(base64.b64decode(s.split(",", 1)[1])))
        im.verify()
        assert im.size[0] > 100 and im.size[1] > 100
    shot = tmp_path / "shot.png"
    r = _chromium(tmp_path, f"--screenshot={shot}", "--window-size=1280,6000", "--hide-scrollbars",
                  report.resolve().as_uri())
    assert r.returncode == 0 and shot.exists(), r.stderr[-2000:]
    full = _rgb(shot.read_bytes())
    assert (full.max(axis=2) < 250).sum() > 20000, "blank page"
    broken = tmp_path / "broken.html"
    broken.write_text(re.sub(r"data:image/png;base64,[A-Za-z0-9+/=]+", "data:image/png;base64,AAAA",
                             report.read_text()))
    shot2 = tmp_path / "shot2.png"
    _chromium(tmp_path, f"--screenshot={shot2}", "--window-size=1280,6000", "--hide-scrollbars",
              broken.resolve().as_uri())
    control = _rgb(shot2.read_bytes())
    assert control.shape == full.shape
    changed = int((np.abs(full - control).max(axis=2) > 30).sum())
    assert changed > 20000 * len(srcs), changed
    return len(srcs)


def test_synthetic_report_renders(tmp_path):
    """Fast: the real figure and report code on synthetic runs."""
    import xarray as xr

    from granflow.compare import figures as F
    from granflow.compare.report import write_report
    from granflow.compare.reproduce import _clean
    from granflow.compare.verdict import verdicts
    from granflow.config import load_config
    from granflow.drive import drive_from_config

    t = np.arange(-0.01, 0.15, 1 / 840)
    ff = {}
    for s, t0 in (("experiment", 0.03), ("new", 0.031), ("old", 0.035)):
        flux = np.where((t >= t0) & (t < t0 + 0.03), 85 / 0.03, 0.0)
        ff[s] = xr.Dataset({"flux": (("time",), flux)}, coords={"time": t}, attrs=dict(scenario="freefall"))
    summary = {"experiment": {"freefall": {"t50": 0.045, "t90": 0.057}}}
    figs = {"flux": F.flux_figure(ff, summary, tmp_path / "fig")[0]}
    cfg = load_config("vibrated")
    drive = drive_from_config(cfg)
    tt = np.arange(0, 0.6, 1 / 840)
    p, n = F.plate_figure([(tt, drive.true_position(tt))], 10.0, drive, 3.175, tmp_path / "fig")
    assert n == 6
    figs["plate"] = p[0]
    summary["verdicts"] = verdicts(summary)
    report = write_report(tmp_path / "report.html", _clean(summary), figs)
    assert check_renders(report, tmp_path) == 2


def test_reproduce_report_renders(quick_run, tmp_path):
    out, _ = quick_run
    assert check_renders(out / "report.html", tmp_path) == 5
