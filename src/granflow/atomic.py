"""Writing files so that nothing is half-written: a temporary file beside the target, then an
atomic rename. One implementation for every file granflow writes (NetCDF, tracks, CSV,
JSON, HTML, pickles, checkpoints, figures), and the one check that a folder is writable.

JSON is strict (RFC 8259): ``write_json``/``json_text`` write NaN and +-inf as ``null``
(meaning "not defined", e.g. a take-off phase of a run that never left the plate), numpy
scalars and arrays as numbers and lists; ``json.loads`` of any granflow JSON never meets the
non-standard ``NaN``/``Infinity`` tokens.

Not granflow's files, so not written here: the scratch space a dask cluster keeps for itself
during a sweep.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Callable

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


def json_safe(obj: Any, default: Callable[[Any], Any] | None = None) -> Any:
    """``obj`` as plain JSON values: NaN and +-inf -> None, numpy scalars -> Python numbers,
    numpy arrays, tuples and sets -> lists, paths -> strings, mapping keys -> strings.
    Anything else goes through ``default`` (if given) or raises TypeError."""
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, dict):
        return {k if isinstance(k, str) else str(k): json_safe(v, default) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v, default) for v in obj]
    if isinstance(obj, (set, frozenset)):
        return sorted(json_safe(v, default) for v in obj)
    if isinstance(obj, int):
        return int(obj)
    if isinstance(obj, float):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    try:
        import numpy as np
    except ImportError:  # pragma: no cover - numpy is a dependency
        np = None
    if np is not None:
        if isinstance(obj, np.bool_):
            return bool(obj)
        if isinstance(obj, np.integer):
            return int(obj)
        if isinstance(obj, np.floating):
            return json_safe(float(obj))
        if isinstance(obj, np.ndarray):
            return json_safe(obj.tolist(), default)
    if default is not None:
        return json_safe(default(obj))
    raise TypeError(f"cannot write a {type(obj).__name__} as JSON")


def json_text(obj: Any, indent: int | None = 1, sort_keys: bool = True,
              default: Callable[[Any], Any] | None = None) -> str:
    """Strict JSON text of ``obj`` (see ``json_safe``: NaN/inf are written as null)."""
    return json.dumps(json_safe(obj, default), indent=indent, sort_keys=sort_keys, allow_nan=False)


def write_json(path: str | Path, obj: Any, indent: int | None = 1, sort_keys: bool = True,
               default: Callable[[Any], Any] | None = None) -> Path:
    """Write ``obj`` as strict JSON (NaN/inf as null), atomically: every JSON file granflow
    writes (summary.json, index.json, receipts, sidecars) goes through here."""
    return write_text(path, json_text(obj, indent, sort_keys, default) + "\n")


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


#: a string-valued dimension coordinate ``k`` (a sweep's ``bc``) is written as the CF label
#: (auxiliary coordinate) ``k_label(k)``: CF coordinate variables are numeric (CF-1.10 §1.3)
LABEL_SUFFIX = "_label"


def cf_encoded(ds):
    """``ds`` (a shallow copy) as granflow writes it: no ``_FillValue`` on its coordinates
    (CF §2.5.1 allows no missing values in coordinate variables, and xarray would otherwise
    give every float coordinate ``_FillValue = NaN``; data variables keep it), and each
    string-valued dimension coordinate as its label ``<dim>_label`` (``LABEL_SUFFIX``)."""
    ds = ds.copy(deep=False)
    for dim in list(ds.dims):
        if dim in ds.coords and ds[dim].dtype.kind in "OUS":
            lab = ds[dim].variable.to_base_variable()
            ds = ds.drop_vars(dim).assign_coords({f"{dim}{LABEL_SUFFIX}": lab})
    for name in ds.coords:
        ds[name].encoding["_FillValue"] = None
    return ds


def labels_as_index(ds):
    """The inverse of ``cf_encoded``'s labels, for a dataset read back: each ``<dim>_label``
    becomes the index coordinate ``<dim>`` again (so that ``ds.sel(bc="new")`` works)."""
    for name in list(ds.coords):
        dim = name[: -len(LABEL_SUFFIX)] if name.endswith(LABEL_SUFFIX) else None
        if dim and ds[name].dims == (dim,) and dim not in ds.coords:
            ds = ds.assign_coords({dim: ds[name].variable}).drop_vars(name)
    return ds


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
    """Write an xarray Dataset to NetCDF (h5netcdf) atomically, creating the folder; the
    coordinates are written without ``_FillValue`` (``cf_encoded``).

    The file is serialised in memory first and written as plain bytes: a failed disk write
    (e.g. disk full) is then an ordinary OSError naming the file, whereas HDF5 writing to a
    full disk itself segfaults when it tears down the file it could not flush.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = _netcdf_bytes(cf_encoded(ds))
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
