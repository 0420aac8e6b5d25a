"""Loading: presets, user TOML files (``base = "vibrated"``), dotted overrides, validation."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from .dotted import deep_update, nest
from .messages import ConfigError, format_error
from .schema import RunConfig


PRESETS = ("freefall", "vibrated", "waves", "leidenfrost")  # waves, leidenfrost: wide cells (granflow study)


def _parse_value(text: str) -> Any:
    """Parse an override value with TOML rules; bare words become strings."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_overrides(items: list[str] | None) -> dict:
    """``["vibration.gamma=2.5", "bc=old"]`` -> nested dict."""
    flat: dict[str, Any] = {}
    for item in items or []:
        if "=" not in item:
            raise ConfigError(f"override '{item}' must be key=value (e.g. vibration.gamma=2.5)")
        key, text = item.split("=", 1)
        key = key.strip()
        if not key:
            raise ConfigError(f"override '{item}' has an empty key")
        flat[key] = _parse_value(text.strip())
    return nest(flat, ConfigError, what="override")


def read_user_text(path: str | Path, label: str) -> str:
    """Text of a file the user named, with one-line errors that start with ``label``."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{label} not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{label} cannot be read: {exc}") from None


def read_toml(path: str | Path) -> dict:
    """Read a TOML file into a dict, with one-line errors."""
    p = Path(path)
    text = read_user_text(p, f"config file '{p}'")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file '{p}' is not valid TOML: {exc}") from None


def preset_dict(name: str) -> dict:
    """The TOML dict of a shipped preset."""
    text = resources.files("granflow").joinpath("presets", f"{name}.toml").read_text()
    return tomllib.loads(text)


def from_dict(data: dict) -> RunConfig:
    """Validate a nested dict into a RunConfig, raising ConfigError with a one-line message."""
    try:
        return RunConfig.model_validate(data)
    except ValidationError as err:
        raise ConfigError(format_error(err, RunConfig)) from None


def load_config(preset_or_path: str | Path = "vibrated", overrides: list[str] | dict | None = None,
                **top: Any) -> RunConfig:
    """Load a preset name or TOML path, apply dotted overrides and top-level keys (e.g. bc)."""
    name = str(preset_or_path)
    if name in PRESETS:
        data = preset_dict(name)
    else:
        data = read_toml(name)
        base = data.pop("base", None)
        if base is not None:
            if base not in PRESETS:
                raise ConfigError(f"invalid value base = {base!r}: allowed: {', '.join(PRESETS)}")
            data = deep_update(preset_dict(base), data)
    upd = overrides if isinstance(overrides, dict) else parse_overrides(overrides)
    deep_update(data, upd)
    deep_update(data, {k: v for k, v in top.items() if v is not None})
    return from_dict(data)
