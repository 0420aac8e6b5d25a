"""Writing files so that nothing is half-written: a temporary file beside the target, then an
atomic rename. One implementation for every file granflow writes (NetCDF, tracks, CSV,
JSON, HTML, pickles, checkpoints, figures), and the one check that a folder is writable.

Not granflow's files, so not written here: the scratch space a dask cluster keeps for itself
during a sweep.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

#: the CF conventions version that every granflow NetCDF file declares (attribute ``Conventions``)
CF_CONVENTIONS = "CF-1.10"


def atomic_write(path: str | Path, writer: Callable[[Path], None]) -> Path:
    """Call ``writer(tmp)`` to write a temporary file beside ``path``, then rename it to
    ``path``; the temporary file is removed whatever happens."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        writer(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def write_bytes(path: str | Path, data: bytes | memoryview) -> Path:
    """Write ``data`` atomically (flushed to disk before the rename)."""

    def put(tmp: Path) -> None:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())

    return atomic_write(path, put)


def write_text(path: str | Path, text: str) -> Path:
    """Write UTF-8 ``text`` atomically."""
    return write_bytes(path, text.encode("utf-8"))


def write_figure(fig, path: str | Path, **savefig_kw) -> Path:
    """Save a matplotlib figure atomically; the format is the suffix of ``path`` (.png, .pdf)."""
    path = Path(path)
    fmt = path.suffix.lstrip(".") or None
    return atomic_write(path, lambda tmp: fig.savefig(tmp, format=fmt, **savefig_kw))


def probe_writable(folder: str | Path) -> Path:
    """Create ``folder`` (and parents) and check that a file can be written in it, before
    long work starts; raises the OSError (e.g. read-only, no space for a new entry)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    probe = folder / f".write-probe.{os.getpid()}"
    try:
        probe.write_bytes(b"")
    finally:
        probe.unlink(missing_ok=True)
    return folder


def _netcdf_bytes(ds) -> memoryview:
    """The NetCDF file as bytes. Inside a dask worker xarray would take a distributed lock
    named after the in-memory buffer (which fails): use the local scheduler's locks."""
    try:
        import dask
    except ImportError:
        return ds.to_netcdf(engine="h5netcdf")
    with dask.config.set(scheduler="synchronous"):
        return ds.to_netcdf(engine="h5netcdf")


def write_netcdf(ds, path: str | Path) -> Path:
    """Write an xarray Dataset to NetCDF (h5netcdf) atomically, creating the folder.

    The file is serialised in memory first and written as plain bytes: a failed disk write
    (e.g. disk full) is then an ordinary OSError naming the file, whereas HDF5 writing to a
    full disk itself segfaults when it tears down the file it could not flush.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = _netcdf_bytes(ds)
    try:
        return write_bytes(path, data)
    except OSError as exc:
        if exc.filename is None:
            exc.filename = str(path)
        raise


class OutputLocked(OSError):
    """Another live process holds the lock of an output path (see ``output_lock``)."""


def lock_path(path: str | Path) -> Path:
    """The lock file of output ``path``: ``.NAME.lock`` beside it."""
    path = Path(path)
    return path.with_name(f".{path.name}.lock")


def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's
        return True
    return True


class output_lock:
    """Hold an exclusive lock on output ``path`` while it is written: ``.NAME.lock`` beside
    it is created with O_EXCL and holds the pid; it is removed on exit, also on error.

    A second writer gets :class:`OutputLocked` naming the holder's pid. A lock whose pid no
    longer runs (a killed writer) is stale: it is removed and taken. The folder is created.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.lock = lock_path(self.path)
        self._held = False

    def __enter__(self) -> "output_lock":
        self.lock.parent.mkdir(parents=True, exist_ok=True)
        for _ in range(2):
            try:
                fd = os.open(self.lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                try:
                    pid = int(self.lock.read_text().split()[0])
                except (OSError, ValueError, IndexError):
                    pid = -1  # unreadable or half-written: treat as stale
                if pid == os.getpid() or _pid_alive(pid):
                    raise OutputLocked(f"'{self.path}' is being written by another granflow "
                                       f"process (pid {pid}; lock file '{self.lock}')") from None
                self.lock.unlink(missing_ok=True)  # stale: its writer is gone
                continue
            with os.fdopen(fd, "w") as fh:
                fh.write(f"{os.getpid()}\n")
            self._held = True
            return self
        raise OutputLocked(f"cannot take the lock '{self.lock}' of '{self.path}'")

    def __exit__(self, *exc) -> None:
        if self._held:
            self.lock.unlink(missing_ok=True)
            self._held = False
