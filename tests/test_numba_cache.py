"""A read-only install without a writable home still runs (numba cache fallback)."""

from __future__ import annotations

import os
import subprocess
import sys

import granflow


def test_falls_back_to_a_writable_temporary_cache(monkeypatch, tmp_path, capsys):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    real = granflow._writable
    # the package's __pycache__ and the home cache are not writable; temp is
    monkeypatch.setattr(granflow, "_writable", lambda d: d.startswith(str(tmp_path)) and real(d))
    granflow._numba_cache_dir()
    folder = os.environ["NUMBA_CACHE_DIR"]
    assert folder.startswith(str(tmp_path)) and os.path.isdir(folder)
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and folder in err
    import numba

    assert numba.config.CACHE_DIR == folder


def test_no_note_when_the_install_is_writable(monkeypatch, capsys):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    granflow._numba_cache_dir()
    assert "NUMBA_CACHE_DIR" not in os.environ
    assert capsys.readouterr().err == ""


def test_kernels_load_from_the_fallback_cache(tmp_path):
    """A cache folder given to numba this way really serves the cache=True kernels."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    code = ("from granflow.continuum import closures as C; "
            "print(C.radial_distribution(0.5, 0.69, 0.82, C.g_at_freezing(0.69)))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         timeout=2400, check=True)
    assert abs(float(out.stdout) - (1 - 7 * 0.5 / 16) / 0.25) < 1e-12
    assert any(p.suffix == ".nbi" for p in (tmp_path / "cache").rglob("*"))
