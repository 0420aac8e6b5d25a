import numpy as np
import pytest

from granflow.fields.synthetic import freefall_tracks, vibrated_tracks

D = 3.175


@pytest.fixture(scope="session")
def freefall():
    return freefall_tracks(n=117, t_before=0.01, t_after=0.06)


@pytest.fixture(scope="session")
def vibrated():
    return vibrated_tracks(n=85, cycles=3)


def hex_points(rows=12, per_row=17, d=D):
    from granflow.fields.synthetic import hex_packing
    return hex_packing(rows * per_row - rows // 2, d, 17.5 * d)
