"""Loading LAMMPS from the PyPI wheels without LD_LIBRARY_PATH.

The PyPI ``lammps`` wheel links against ``libmpi.so.12``, which the ``mpich`` wheel ships
inside the virtual environment (``<venv>/lib``) where the dynamic loader does not look.
:func:`load_lammps` finds that library through the ``mpich`` distribution's file list,
loads it with ``RTLD_GLOBAL`` and only then imports :mod:`lammps`. Importing this module
is cheap; LAMMPS itself is imported on the first call.
"""

from __future__ import annotations

import ctypes
import functools
from pathlib import Path

from ..errors import GranflowError

ENGINE_NAME = "LAMMPS"
REQUIRED_PACKAGES = ("GRANULAR",)


class EngineError(GranflowError, RuntimeError):
    """LAMMPS is missing, cannot be loaded, or lacks a package we need."""


def mpi_library_path() -> Path | None:
    """Path of ``libmpi.so.12`` from the installed ``mpich`` wheel, or None."""
    from importlib import metadata

    try:
        dist = metadata.distribution("mpich")
    except metadata.PackageNotFoundError:
        return None
    for f in dist.files or ():
        if str(f).endswith("libmpi.so.12"):
            p = Path(dist.locate_file(f)).resolve()
            if p.exists():
                return p
    return None


@functools.cache
def load_lammps():
    """The ``lammps.lammps`` class, with the wheel's MPI library preloaded (once per process)."""
    lib = mpi_library_path()
    if lib is not None:
        ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
    try:
        from lammps import lammps
    except ImportError as exc:
        raise EngineError(
            f"LAMMPS is not installed ({exc}); install the extra: pip install 'granflow[dem]'"
        ) from None
    return lammps


def new_instance():
    """A fresh, silent LAMMPS instance (no log file, no screen output)."""
    lammps = load_lammps()
    try:
        lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    except OSError as exc:  # shared library problems surface here
        raise EngineError(f"LAMMPS cannot be loaded: {exc}") from None
    missing = [p for p in REQUIRED_PACKAGES if p not in lmp.installed_packages]
    if missing:
        lmp.close()
        raise EngineError(f"the installed LAMMPS lacks package(s) {', '.join(missing)}")
    return lmp


@functools.cache
def engine_version() -> str:
    """'LAMMPS <version date>' of the installed engine."""
    lmp = new_instance()
    try:
        return f"{ENGINE_NAME} {lmp.version()}"
    finally:
        lmp.close()
