"""Hashes of configurations and files (layer 1: imports nothing of granflow).

Stored hashes name files and validate caches (checkpoints, DEM repeats, reproduce reuse,
sweep resume), so a caller's ``length`` and ``compact`` must never change.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any


def config_hash(obj: Any, length: int | None = None, compact: bool = False) -> str:
    """sha256 hex digest of ``obj`` as JSON with sorted keys (non-JSON values by ``str``).

    ``length`` keeps the first characters only (None: all 64); ``compact`` drops the spaces
    after ``,`` and ``:`` in the JSON text.
    """
    seps = (",", ":") if compact else None
    text = json.dumps(obj, sort_keys=True, separators=seps, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:length]


def file_sha256(path: str | Path, chunk: int = 1 << 20) -> str:
    """sha256 hex digest of a file's bytes, read ``chunk`` bytes at a time."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(chunk), b""):
            h.update(block)
    return h.hexdigest()
