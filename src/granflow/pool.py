"""One process-pool loop over independent tasks (repeats), results in task order (layer 1:
no knowledge of granflow's data)."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing import get_context
from typing import Any, Callable, Sequence


def pool_map(fn: Callable[..., Any], tasks: Sequence[tuple], workers: int = 1,
             done: Callable[[int, Any], None] | None = None, start_method: str | None = None,
             inline: bool = True) -> list:
    """``[fn(*task) for task in tasks]``, on ``workers`` processes.

    ``done(i, result)`` is called in this process as each task ``i`` finishes (in the order
    they finish). With ``inline`` and one worker the tasks run here, one after the other;
    otherwise in a process pool (``start_method`` e.g. ``"spawn"``; None: the platform's
    default). If a task raises, the tasks not yet started are cancelled and the error is
    raised here.
    """
    results: list = [None] * len(tasks)
    if not tasks:
        return results
    if inline and workers <= 1:
        for i, task in enumerate(tasks):
            results[i] = fn(*task)
            if done:
                done(i, results[i])
        return results
    ctx = get_context(start_method) if start_method else None
    with ProcessPoolExecutor(max_workers=max(1, workers), mp_context=ctx) as pool:
        futures = {pool.submit(fn, *task): i for i, task in enumerate(tasks)}
        try:
            for fut in as_completed(futures):
                i = futures[fut]
                results[i] = fut.result()
                if done:
                    done(i, results[i])
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise
    return results
