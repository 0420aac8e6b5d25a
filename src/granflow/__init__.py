"""granflow: granular-fluid physics with cavitation wall conditions."""

import os as _os
import sys as _sys

__version__ = "0.1.0"


def _writable(folder: str) -> bool:
    """True if a file can be created in ``folder`` (created if missing)."""
    import tempfile

    try:
        _os.makedirs(folder, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def _numba_cache_dir() -> None:
    """Give numba a writable cache, so that ``cache=True`` kernels never fail to load.

    numba caches next to the source (``__pycache__``) or in the user's cache folder. On a
    read-only install run by a user without a writable home (a shared install, a cluster
    node, ``nobody``) neither is writable and numba raises "no locator available" at import.
    Then the cache goes to a per-user temporary folder instead, and one line says so.
    """
    if _os.environ.get("NUMBA_CACHE_DIR"):
        return
    here = _os.path.dirname(__file__)
    if _writable(_os.path.join(here, "continuum", "__pycache__")):
        return
    home_cache = _os.environ.get("XDG_CACHE_HOME") or _os.path.join(_os.path.expanduser("~"), ".cache")
    if _writable(_os.path.join(home_cache, "numba")):
        return
    import tempfile

    uid = _os.getuid() if hasattr(_os, "getuid") else "user"
    folder = _os.path.join(tempfile.gettempdir(), f"granflow-numba-cache-{uid}")
    if not _writable(folder):
        try:
            folder = tempfile.mkdtemp(prefix="granflow-numba-cache-")
        except OSError:
            print("granflow: note: no writable folder for numba's cache; kernels compile "
                  "on every run", file=_sys.stderr)
            return
    _os.environ["NUMBA_CACHE_DIR"] = folder
    if "numba" in _sys.modules:  # numba read its config already
        _sys.modules["numba"].config.CACHE_DIR = folder
    print(f"granflow: note: the install and home are read-only; caching compiled kernels in "
          f"{folder}", file=_sys.stderr)


_numba_cache_dir()
