"""Dotted keys (``"vibration.gamma"``) to and from nested dicts: the one implementation that
config overrides, NetCDF attributes and sweep files share."""

from __future__ import annotations

from typing import Any

from ..errors import GranflowError


def flatten(tree: dict, prefix: str = "", *, drop_none: bool = False,
            empty_table_error: type[GranflowError] | None = None) -> dict[str, Any]:
    """``{"a": {"b": 1}}`` -> ``{"a.b": 1}``. ``drop_none`` leaves out None values; with
    ``empty_table_error`` an empty sub-table raises it (it would set nothing)."""
    out: dict[str, Any] = {}
    for k, v in tree.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            if not v and empty_table_error is not None:
                raise empty_table_error(f"invalid value set.{key} = {{}}: an empty table sets nothing")
            out.update(flatten(v, key + ".", drop_none=drop_none, empty_table_error=empty_table_error))
        elif v is not None or not drop_none:
            out[key] = v
    return out


def nest(flat: dict[str, Any], error: type[GranflowError] = GranflowError, what: str = "key") -> dict:
    """``{"a.b": 1}`` -> ``{"a": {"b": 1}}``; a key that is both a value and a table raises
    ``error`` naming it (``what`` says what the keys are, e.g. "override")."""
    out: dict = {}
    for key, v in flat.items():
        parts = key.split(".")
        node = out
        for p in parts[:-1]:
            nxt = node.setdefault(p, {})
            if not isinstance(nxt, dict):
                raise error(f"{what} '{key}' conflicts with {what} '{p}'")
            node = nxt
        if isinstance(node.get(parts[-1]), dict):
            raise error(f"{what} '{key}' conflicts with a table of the same name")
        node[parts[-1]] = v
    return out


def deep_update(base: dict, upd: dict) -> dict:
    """Merge ``upd`` into ``base`` in place, table by table; returns ``base``."""
    for k, v in upd.items():
        if isinstance(v, dict) and isinstance(base.get(k), dict):
            deep_update(base[k], v)
        else:
            base[k] = v
    return base
