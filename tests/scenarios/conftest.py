import pytest

from granflow.config import load_config
from granflow.scenarios.runner import run


@pytest.fixture(scope="session")
def runs():
    """The four default runs (freefall/vibrated x new/old), computed once per session."""
    out = {}
    for sc in ("freefall", "vibrated"):
        for bc in ("new", "old"):
            out[sc, bc] = run(load_config(sc, [f"bc={bc}"]))[0]
    return out
