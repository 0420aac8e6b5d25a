"""Whether the continuum kernels will compile on this run (numba ``cache=True``).

A first run (or the first after an edit of the kernels, or with a fresh cache folder)
compiles the numba kernels, which takes tens of seconds (README); later runs load them
from the cache. ``kernels_will_compile()`` reads numba's cache index of each top-level
kernel: an index that is missing, or whose recorded source stamp no longer matches the
kernel module, is empty, and numba then compiles. The CLI prints one line then.
"""

from __future__ import annotations


def _dispatchers():
    """Kernels every run compiles, with the non-inlined solvers they call (each has its own
    cache index). Only functions a run compiles belong here: one a run never calls (as
    ``thomas`` and ``cell_closures`` since the solves were batched, 2026-12-22) would make
    every run announce a compile; ``imex_step`` is a thin caller of ``state_terms`` and
    ``imex_core`` since 2026-12-25, and the default extrap2 run does not call it)."""
    from ..continuum import kernels

    return [kernels.state_terms, kernels.imex_core, kernels.stable_dt, kernels.thomas_cols,
            kernels.thomas_rows]


def kernels_will_compile() -> bool:
    """True if some top-level continuum kernel is neither compiled in this process nor in
    numba's cache (so the next run compiles it). False when unsure."""
    try:
        for d in _dispatchers():
            if d.signatures:  # compiled (or loaded) in this process already
                continue
            cache = getattr(d, "_cache", None)
            cache_file = getattr(cache, "_cache_file", None)
            if cache_file is None:  # caching off: compiles every process
                return True
            if not cache_file._load_index():  # no index, or a stale one (source changed)
                return True
        return False
    except Exception:  # numba internals moved: say nothing rather than something wrong
        return False


#: measured cold first run (benchmarks/first_run.py): 79 s at load 11-12 on 2 cores; the
#: issue measured 13 s on a quiet machine
COMPILING_MESSAGE = ("granflow: compiling the solver's numba kernels (first run only, 10-80 s; "
                     "cached for later runs) ...")
