import pytest

from granflow.config import load_config


@pytest.fixture
def short_freefall():
    """Free fall of the default layer, shortened (hold 5 ms, 60 ms after release)."""
    return load_config("freefall", ["dem.hold_time=0.005", "dem.fall_time=0.06"])


@pytest.fixture
def short_vibrated():
    """One drive cycle of a 2-row layer after a short settle."""
    return load_config("vibrated", ["cell.n_balls=34", "dem.settle_time=0.05", "dem.cycles=1"])
