"""Cost of one continuum step, by layer: the kernel alone, the solver's step (Python around
the kernel) and the step with the run's observers, on a state of the default vibrated run.

The state is the default vibrated run (new wall, N = 85) after ``--warm`` steps from its
initial state. Then, on copies of that state (the input is not advanced, so every call does
the same arithmetic and the figure is reproducible):

- ``kernel``: ``imex_step`` (or ``extrap_step`` with ``--scheme extrap2``) on the grid
  the solver steps (1 x nz when the x-uniform fast path applies, else nx x nz);
- ``try_step``: ``ContinuumSolver.try_step`` (fast-path check, kernel, broadcast);
- ``step``: ``ContinuumSolver.step`` (body force, try_step, report copies);
- ``step+observers``: ``step`` and the run's per-step observers (Recorder, NetBudget).

CPU time (time.process_time) per call, best of ``--repeat``; the load average is printed.
Under valgrind (``--calls N --only kernel``) it gives deterministic instruction counts:

    .venv/bin/python benchmarks/kernel_cost.py [--nx 5] [--nz 161] [--calls 2000]
    valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.out \\
        .venv/bin/python benchmarks/kernel_cost.py --calls 200 --only kernel
    (instructions per call = (Ir(--calls N) - Ir(--calls 0)) / N)
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from granflow.config import load_config
from granflow.continuum.kernels import extrap_step, imex_step, imex_step_parallel
from granflow.scenarios.observers import Budgets, NetBudget, Recorder
from granflow.scenarios.runner import prepare


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nx", type=int, default=5)
    ap.add_argument("--nz", type=int, default=161)
    ap.add_argument("--bc", default="new")
    ap.add_argument("--scheme", default="euler", choices=("euler", "extrap2"))
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--walls", action="store_true", help="grid.x_boundary = walls")
    ap.add_argument("--fast-path", default="true", choices=("true", "false"))
    ap.add_argument("--warm", type=int, default=300, help="steps from the initial state")
    ap.add_argument("--calls", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", default="", help="kernel | try_step | step | observers")
    ap.add_argument("--set", action="append", default=[], help="extra config key=value")
    a = ap.parse_args()
    sets = [f"bc={a.bc}", f"grid.nx={a.nx}", f"grid.nz={a.nz}", f"solver.time_scheme={a.scheme}",
            f"solver.threads={a.threads}", f"solver.x_uniform_fast_path={a.fast_path}", *a.set]
    if a.walls:
        sets.append("grid.x_boundary=walls")
    cfg = load_config("vibrated", sets)
    solver, setup = prepare(cfg)
    st = setup.initial.copy()
    st.t = setup.t_start
    for _ in range(a.warm):
        solver.step(st, setup.body_force)
    dt = solver.next_dt(st)
    gx, gz = setup.body_force(st.t + dt)
    gh = setup.body_force(st.t + 0.5 * dt)
    uniform = solver.x_uniform(st, gx, gh)
    if uniform:
        args_in = (st.rho[:1], st.u[:1], st.w[:1], st.T[:1])
        par, b, r, info = solver._col_par, solver._col_buf, solver._col_report, solver._col_info
    else:
        args_in = (st.rho, st.u, st.w, st.T)
        par, b, r, info = solver.par, solver._buf, solver.report, solver._info
    md_b, md_t = solver.bottom.mode, solver.top.mode
    no_flux = np.zeros((0, 0))  # imex_step's flux accumulators (unused: acc = 0)

    def kernel() -> None:
        if a.scheme == "extrap2":
            extrap_step(*args_in, dt, gx, gz, gh[0], gh[1], par, md_b, md_t, b.rho, b.u, b.w, b.T,
                        r.S_bot, r.S_top, r.contact_bot, r.contact_top, info, r.side)
        else:
            k = imex_step_parallel if solver.threads > 1 else imex_step
            k(*args_in, dt, gx, gz, par, md_b, md_t, b.rho, b.u, b.w, b.T,
              r.S_bot, r.S_top, r.contact_bot, r.contact_top, info, r.side, no_flux, no_flux, 0.0)

    def try_step() -> None:
        solver.try_step(st, dt, gx, gz, gh if a.scheme == "extrap2" else None)

    base = st.copy()
    work = st.copy()
    rec = Recorder(solver, setup, 4)
    budget = NetBudget(Budgets(), cfg.grid.nx * cfg.grid.nz)

    def reset() -> None:
        for name in ("rho", "u", "w", "T"):
            getattr(work, name)[:] = getattr(base, name)
        work.t = base.t

    def step() -> None:
        # the solver swaps buffers with the state: step a fresh copy of the same state
        reset()
        solver.step(work, setup.body_force)

    def observers() -> None:
        reset()
        d = solver.step(work, setup.body_force)
        rec.step(work, d, solver.report)
        budget.step(work, d, solver.report)

    def nothing() -> None:
        reset()

    cases = {"kernel": kernel, "try_step": try_step, "reset": nothing, "step": step,
             "observers": observers}
    if a.only:
        cases = {a.only: cases[a.only]}
    print(f"{a.nx} x {a.nz}, bc={a.bc}, {a.scheme}, threads {solver.threads}, stepped as "
          f"{'1 column (x-uniform)' if uniform else f'{a.nx} columns'}, dt = {dt:.4g} t0, "
          f"load average {os.getloadavg()[0]:.2f}", flush=True)
    res = {}
    for name, fn in cases.items():
        fn()  # compile / warm
        best = np.inf
        for _ in range(a.repeat if a.calls else 0):
            c0 = time.process_time()
            for _ in range(a.calls):
                fn()
            best = min(best, (time.process_time() - c0) / a.calls)
        res[name] = best
        print(f"{name:<12} {1e6 * best:9.2f} us CPU per call", flush=True)
    if "reset" in res:
        for name in ("step", "observers"):
            if name in res:
                print(f"{name:<12} {1e6 * (res[name] - res['reset']):9.2f} us CPU per call "
                      "without the state reset", flush=True)
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
