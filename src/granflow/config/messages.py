"""One-line messages for configuration errors: key, value and the allowed range."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ValidationError

from ..errors import GranflowError


class ConfigError(GranflowError, ValueError):
    """A user-facing configuration error; its message is one line naming key, value, range."""


def range_text(model: type[BaseModel], loc: tuple) -> str:
    """Allowed range of the field at ``loc`` as text, from its pydantic metadata."""
    cls: Any = model
    info = None
    for part in loc:
        if not (isinstance(cls, type) and issubclass(cls, BaseModel)) or part not in cls.model_fields:
            return ""
        info = cls.model_fields[part]
        cls = info.annotation
    if info is None:
        return ""
    lo = hi = None
    lo_s = hi_s = ""
    for m in info.metadata:
        for attr, sym in (("ge", ">="), ("gt", ">")):
            if getattr(m, attr, None) is not None:
                lo, lo_s = getattr(m, attr), sym
        for attr, sym in (("le", "<="), ("lt", "<")):
            if getattr(m, attr, None) is not None:
                hi, hi_s = getattr(m, attr), sym
    unit = (info.json_schema_extra or {}).get("unit", "") if isinstance(info.json_schema_extra, dict) else ""
    parts = []
    if lo is not None:
        parts.append(f"{lo_s} {lo}")
    if hi is not None:
        parts.append(f"{hi_s} {hi}")
    if not parts:
        return ""
    return "allowed: " + " and ".join(parts) + (f" [{unit}]" if unit and unit != "1" else "")


def format_error(err: ValidationError, model: type[BaseModel]) -> str:
    """The first error of ``err`` as one line naming the dotted key, the value and the range."""
    e = err.errors()[0]
    if e["type"] == "granflow_cross_field":  # names both keys itself
        return e["msg"]
    loc = tuple(str(p) for p in e["loc"])
    key = ".".join(loc) or "<config>"
    if e["type"] == "extra_forbidden":
        return f"unknown config key '{key}'"
    value = e.get("input")
    rng = range_text(model, loc)
    msg = e["msg"]
    shown = _short(value)
    kind = _TYPE_WORDS.get(e["type"])
    if kind:
        return f"invalid value {key} = {shown}: must be {kind}" + (f" ({rng})" if rng else "")
    if rng:
        return f"invalid value {key} = {shown}: {rng}"
    return f"invalid value {key} = {shown}: {msg}"


_TYPE_WORDS = {"float_type": "a number", "int_type": "a whole number", "string_type": "a string",
               "bool_type": "true or false", "finite_number": "a finite number",
               "int_from_float": "a whole number", "dict_type": "a table of keys",
               "model_type": "a table of keys"}


def _short(value: Any, limit: int = 60) -> str:
    """``repr`` of a value, cut to ``limit`` characters (a huge integer stays one short line)."""
    r = repr(value)
    return r if len(r) <= limit else r[: limit - 3] + "..."
