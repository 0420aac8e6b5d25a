"""Typed, validated configuration: the one place every parameter of granflow lives.

- ``schema``: the sections and ``RunConfig``; every value carries a unit
  (``json_schema_extra={"unit": ...}``) and an allowed range;
- ``loading``: presets (``freefall``, ``vibrated`` in ``granflow/presets``), TOML files and
  dotted overrides (``vibration.gamma=2.5``) for any key;
- ``messages``: ``ConfigError`` and its one-line texts (key, value, allowed range);
- ``dotted``: dotted keys to and from nested dicts.
"""

from .loading import (PRESETS, from_dict, load_config, parse_overrides, preset_dict, read_toml,
                      read_user_text)
from .messages import ConfigError
from .schema import (DEM, Analysis, Cell, FreeFall, GridSettings, Material, RunConfig, Solver,
                     Vibration, Wall, q)

__all__ = ["PRESETS", "from_dict", "load_config", "parse_overrides", "preset_dict", "read_toml",
           "read_user_text", "ConfigError", "DEM", "Analysis", "Cell", "FreeFall", "GridSettings",
           "Material", "RunConfig", "Solver", "Vibration", "Wall", "q"]
