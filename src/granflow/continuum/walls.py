"""Wall conditions (SPEC §4).

The tangential and energy conditions are Jenkins' (1992) flat-wall conditions with
parameters ``e_w``, ``mu_w`` and ``C`` (``JenkinsWall``). The normal-velocity condition is
one of two classes:

- ``NoPenetrationWall`` (the standard, "old" condition): (u - v).n = 0 always; the wall
  pulls on the fluid when holding it needs a pull (tension, F_n < 0).
- ``CavitationWall`` (the new condition): unilateral (Signorini) contact,
  w_n >= 0, F_n >= 0, w_n F_n = 0, decided per wall column every step by projection: the
  wall-face update is computed with zero wall stress; if it points into the wall it is
  clamped to zero (contact, F_n = the clamping force), else kept (released, F_n = 0,
  no energy or tangential exchange).

In both, the mass flux through the wall is identically zero.
"""

from __future__ import annotations

from dataclasses import dataclass

from .kernels import WALL_CAVITATION, WALL_NO_PENETRATION


@dataclass(frozen=True)
class JenkinsWall:
    """Flat-wall tangential and energy parameters: restitution ``e_w``, friction ``mu_w``,
    energy-flux constant ``C`` (flux C (1-e_w) sqrt(T) p_w into the wall)."""

    e_w: float = 0.5
    mu_w: float = 0.0
    C: float = 0.6002


class NormalCondition:
    """Base of the normal-velocity wall conditions."""

    mode: int = -1
    name: str = ""

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


class NoPenetrationWall(NormalCondition):
    """(u - v).n = 0 always (the standard condition, 'old')."""

    mode = WALL_NO_PENETRATION
    name = "old"


class CavitationWall(NormalCondition):
    """Unilateral contact: the wall can push, never pull (the new condition, 'new')."""

    mode = WALL_CAVITATION
    name = "new"


def normal_condition(bc: str) -> NormalCondition:
    """``"old"`` -> NoPenetrationWall, ``"new"`` -> CavitationWall."""
    if bc == "old":
        return NoPenetrationWall()
    if bc == "new":
        return CavitationWall()
    raise ValueError(f"bc must be 'old' or 'new', got {bc!r}")
