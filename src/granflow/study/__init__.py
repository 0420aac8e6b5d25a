"""Wide-cell studies (issue 15): subharmonic waves and the Leidenfrost state, with the
particles and the continuum (new and old walls) in the same box. Layer 7b: above
``compare`` (it reuses the report style), below the CLI."""

from .run import Plan, plan_of, run_study

__all__ = ["Plan", "plan_of", "run_study"]
