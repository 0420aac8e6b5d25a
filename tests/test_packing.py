"""granflow.packing: the one hexagonal lattice of the DEM start and the synthetic tracks."""
import math

import numpy as np

from granflow.packing import ROW_SPACING, balls_per_hex_row, hex_lattice


def test_rows_alternate_and_partial_row_centred():
    assert balls_per_hex_row(17.5) == 17
    p = hex_lattice(20, 17)
    assert p.shape == (20, 2) and p[0, 0] == 0.5 and p[17, 0] == 1.0
    assert np.allclose(p[17:, 1], ROW_SPACING)
    c = hex_lattice(20, 17, centre_partial=True)
    assert c[17, 0] == 1.0 + 0.5 * 14
    d = np.hypot(*(p[:, None, :] - p[None, :, :]).transpose(2, 0, 1))
    np.fill_diagonal(d, np.inf)
    assert math.isclose(d.min(), 1.0)
