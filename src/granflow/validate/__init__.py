"""``granflow validate``: both wall conditions under the calibrated dissipation against the
particles over a Gamma x N matrix, on the sweep engine, judged by compare's verdicts
(docs/validate.md). A layer above ``sweep`` and ``compare`` (docs/architecture.md)."""

from .matrix import GAMMAS, N_BALLS, REPEATS, Plan, assemble, compare_point, counts, validate

__all__ = ["GAMMAS", "N_BALLS", "REPEATS", "Plan", "assemble", "compare_point", "counts", "validate"]
