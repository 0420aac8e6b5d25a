"""granflow.pool.pool_map: results in task order, in this process or in a pool."""
import pytest

from granflow.pool import pool_map


def _square(x, y=0):
    if x < 0:
        raise ValueError("negative")
    return x * x + y


@pytest.mark.parametrize("workers", [1, 2])
def test_results_in_task_order(workers):
    seen = []
    out = pool_map(_square, [(i, 1) for i in range(6)], workers, lambda i, r: seen.append(i))
    assert out == [i * i + 1 for i in range(6)] and sorted(seen) == list(range(6))


def test_error_is_raised_here():
    with pytest.raises(ValueError, match="negative"):
        pool_map(_square, [(1,), (-1,)], 2)
    assert pool_map(_square, [], 2) == []
