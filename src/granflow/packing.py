"""Hexagonal (triangular) packings of equal balls (layer 3: plain numpy).

Lengths in ball diameters D. Rows are ``ROW_SPACING`` D apart and alternately shifted by
D/2; row 0 starts with a ball touching the wall x = 0.
"""

from __future__ import annotations

import math

import numpy as np

ROW_SPACING = math.sqrt(3.0) / 2.0  # close-packed row spacing [D]


def balls_per_hex_row(width: float) -> int:
    """Balls in each row of a hexagonal packing whose rows alternate by D/2, in a cell
    ``width`` D wide (17 for 17.5 D)."""
    return int(math.floor(width - 0.5 + 1e-9))


def hex_lattice(n: int, per_row: int, row_spacing: float = ROW_SPACING,
                centre_partial: bool = False) -> np.ndarray:
    """(n, 2) centres (x, h) [D] of ``n`` balls in rows of ``per_row``.

    Row r lies at h = r ``row_spacing``; its first centre at x = 0.5 (even r) or 1.0 (odd r).
    The last row holds what is left of ``n``; ``centre_partial`` centres it in the row.
    """
    if per_row < 1:
        raise ValueError(f"per_row = {per_row}: a hexagonal row needs at least 1 ball")
    pts = []
    for r in range(math.ceil(n / per_row)):
        k = min(per_row, n - r * per_row)
        x0 = 0.5 + (0.5 if r % 2 else 0.0) + (0.5 * (per_row - k) if centre_partial else 0.0)
        pts.extend((x0 + i, r * row_spacing) for i in range(k))
    return np.asarray(pts, float).reshape(-1, 2)
