"""Cost of wide continuum cells: per cell-step at 5 x 161 and 128 x 161 (1 and 2 numba
threads), the speed-up on 2 threads, and 100 drive cycles at 256 x 161.

The vibrated preset (Gamma = 3, f = 10 Hz, N = 85 per 17.5 D of width, i.e. the paper's
layer depth), run from its initial state for ``--fraction`` of a drive cycle (take-off and
flight included with the default 0.5) after a JIT warm-up. The wide cells are 100 D wide
(dx = 0.78 D at nx = 128, 0.39 D at 256) between side walls (grid.x_boundary = walls).

    .venv/bin/python benchmarks/wide.py [--fraction 0.5] [--measure-256] [--no-base]
                                        [--only-256 | --per-cycle | --kernel-only]
                                        [--pairs 3] [--kernel-reps 150] [--set KEY=VALUE ...]

``--per-cycle --fraction N`` runs N cycles at 256 x 161 and prints each cycle: its steps, the
limit that set them, extrap2's first-order fallback (the cells that kept their first-order
result, as a fraction of the cycle's cell-steps, and the steps with any such cell), and the
nets stress_bound (a fraction of the cell-sub-steps), vacuum_speed (faces) and vacuum_T
(cells), and the largest T at the cycle's end. A short host check (``HOST_REPS``,
``HOST_SAMPLES``) runs between the cycles, outside their timing, and tags each cycle; the
summary gives, beside the measured total, the 100 cycles at the pace of the cycles with the
check <= ``HOST_TWO_CORES`` at both ends (a second core given) and at the pace of the fastest
cycle.

The grid has nz = 161 rows (``NZ``; the vibrated preset's default is 321: before
2026-12-22, fourth session, this script ran 321 rows while it printed 161, so its figures
were the cost of 321 rows). ``--set`` changes the configuration of every run (e.g.
``--set solver.dt_max=4e-4``: the step limit that sets most steps at 256 x 161;
``--set grid.nz=321``: the preset's own grid).

The machine is shared: the load average is printed with every figure, and the wall time
of a 2-thread run is only meaningful when 2 cores are free (with more runnable processes
than cores every parallel region waits for a time slice). A load-insensitive bound is
printed too: the CPU time of each thread of the process (/proc/self/task) is read, and
the 1-thread CPU time over the busiest thread's CPU time of the 2-thread run is the
speed-up the work split allows (the waits at the ends of the parallel regions, which
the load inflates, not counted; libgomp's spin-waiting counts as busy). A host check runs
first: the same cache-resident arithmetic on one thread and on each of two at once, 20
samples; its ratio (1.0 with two free cores; single samples 1.0-2.8 within minutes on
2026-12-25) bounds the speed-up any 2-thread figure below can show at that hour.

Because a whole run's wall-clock speed-up is the host's as much as the kernel's, the
kernel's own is measured apart (``kernel_speedup``, ``--kernel-only``): one step of the
128 x 161 run, the same step repeated, alternating 1 and 2 threads, 150 samples each. The
median of the paired ratios (a pair lies tens of ms apart) is the figure; the ratio of the
two counts' minima is printed too, but it can pair different host states. The whole-run
speed-up is the median of ``--pairs`` alternating 1- and 2-thread runs.
"""

from __future__ import annotations

import argparse
import functools
import os
import statistics
import time

from granflow.config import load_config
from granflow.scenarios.builder import build_solver
from granflow.scenarios.setups import make_setup


def thread_cpu() -> dict[int, float]:
    """CPU seconds (user + system) of every thread of this process, by thread id."""
    tick = os.sysconf("SC_CLK_TCK")
    out = {}
    for tid in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{tid}/stat") as fh:
                f = fh.read().rsplit(")", 1)[1].split()
            out[int(tid)] = (int(f[11]) + int(f[12])) / tick  # utime, stime (fields 14, 15)
        except OSError:
            pass
    return out


@functools.cache
def _host_kernels():
    """The host check's two kernels, compiled once per process: a multiply-add loop on one
    thread, and the same loop on each of two threads at once."""
    from numba import njit, prange

    @njit(fastmath=True)
    def work(a, b, n):
        for _ in range(n):
            for i in range(a.size):
                a[i] = a[i] * b[i] + 0.5 * b[i]

    @njit(parallel=True)
    def both(A, B, n):
        for t in prange(2):
            work(A[t], B[t], n)

    return work, both


def host_check(reps: int = 100_000, samples: int = 20) -> tuple[float, float, float]:
    """How much of a second core this machine gives now: the same arithmetic (a cache-resident
    multiply-add loop, no memory traffic, no barrier inside) on one thread, then on each of
    two threads at once, ``samples`` times alternating. Returns (the fastest one-thread
    sample [s], the ratio of the fastest 2-thread sample to it, the median of the paired
    ratios): ~1.0 when the two vCPUs are two idle cores. On 2026-12-25 single samples gave
    1.0-2.8 within minutes (the host's other tenants), which caps a run's 2-thread speed-up
    at ~2/ratio while it lasts."""
    import numba
    import numpy as np

    work, both = _host_kernels()
    rng = np.random.default_rng(0)
    A, B = 0.5 * rng.random((2, 1024)), 0.5 * rng.random((2, 1024))
    work(A[0], B[0], 1)
    old = numba.get_num_threads()
    numba.set_num_threads(2)
    both(A, B, 1)
    one, two = [], []
    for _ in range(samples):
        t0 = time.perf_counter()
        work(A[0], B[0], reps)
        one.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        both(A, B, reps)
        two.append(time.perf_counter() - t0)
    numba.set_num_threads(old)
    return min(one), min(two) / min(one), float(np.median(np.array(two) / np.array(one)))


# the short host check between the cycles of ``run_cycles`` (~15 ms): its ratio tags a cycle
# whose both ends read <= HOST_TWO_CORES (the host gave a second core; 1.0-1.1 then, 1.3-2.8
# otherwise on 2026-12-25). Necessary for a fast cycle, not sufficient: at ~1.0 the cycles
# of one run took 4.1-8 s on 2026-12-25 (docs/continuum.md, "What is not done")
HOST_REPS, HOST_SAMPLES, HOST_TWO_CORES = 20_000, 3, 1.15

NZ = 161  # the grid of the targets; the vibrated preset's own default is nz = 321


def prepare(nx: int, threads: int, walls: bool, extra: tuple[str, ...] = ()):
    """The vibrated preset at nx x NZ (17.5 D wide at nx = 5, else 100 D; N = 85 per 17.5 D),
    between side walls or periodic, and its initial state after one step (the JIT warm-up for
    this thread count): (cfg, solver, setup, state)."""
    width = 17.5 if nx == 5 else 100.0
    sets = [f"grid.nx={nx}", f"grid.nz={NZ}", f"solver.threads={threads}", f"cell.width={width}",
            f"cell.n_balls={round(85 * width / 17.5)}"]
    if walls:
        sets.append("grid.x_boundary=walls")
    else:  # the nx-column kernel, not the one-column step of an x-uniform state
        sets.append("solver.x_uniform_fast_path=false")
    cfg = load_config("vibrated", sets + list(extra))
    solver = build_solver(cfg)
    setup = make_setup(cfg, solver.grid)
    state = setup.initial.copy()
    state.t = setup.t_start
    solver.step(state, setup.body_force)  # compile / load the kernel for this thread count
    return cfg, solver, setup, state


def measure(nx: int, threads: int, fraction: float, walls: bool, extra: tuple[str, ...] = ()) -> dict:
    cfg, solver, setup, state = prepare(nx, threads, walls, extra)
    t_end = setup.t_start + fraction * setup.period
    steps0 = solver.steps
    th0 = thread_cpu()
    w0, c0 = time.perf_counter(), time.process_time()
    solver.advance(state, t_end, setup.body_force)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    th1 = thread_cpu()
    busy = sorted((th1[t] - th0.get(t, 0.0) for t in th1), reverse=True)
    steps = solver.steps - steps0
    cells = nx * cfg.grid.nz
    return {"nx": nx, "nz": cfg.grid.nz, "threads": threads, "steps": steps, "wall": wall, "cpu": cpu,
            "us_cell": 1e6 * wall / (steps * cells), "cpu_us_cell": 1e6 * cpu / (steps * cells),
            "steps_per_cycle": steps / fraction, "cells": cells, "load": os.getloadavg()[0],
            "busiest_cpu": busy[0] if busy else cpu, "threads_cpu": busy[:max(threads, 1)]}


def run_cycles(nx: int, threads: int, cycles: float, extra: tuple[str, ...] = ()) -> dict:
    """``cycles`` drive cycles at nx x NZ between side walls, printing each cycle: its steps,
    which limit set them (the CFL, acceleration, dt_max or growth limit of the solver's
    step-size controller), extrap2's order_fallback (cells that kept their first-order
    result: their fraction of the cell-steps, and the steps with any) and its wall time."""
    import math
    from granflow.continuum.kernels import INFO_ORDER_FALLBACK, INFO_STRESS_BOUND, INFO_VACUUM_SPEED, INFO_VACUUM_T

    _, solver, setup, state = prepare(nx, threads, True, extra)
    num = solver.num
    steps0 = solver.steps
    hosts = [host_check(HOST_REPS, HOST_SAMPLES)[1]]  # before cycle 1, then after every cycle
    w_all = time.perf_counter()
    c = 0
    fb_all = 0
    cycle_s = []
    w_host = 0.0  # wall time of the host checks between cycles, taken out of the total
    while state.t < setup.t_start + cycles * setup.period - 1e-9:
        c += 1
        t_end = min(setup.t_start + c * setup.period, setup.t_start + cycles * setup.period)
        why = {"cfl": 0, "accel": 0, "dt_max": 0, "growth": 0}
        n = fb = fb_steps = sb = vs = vt = 0
        w0 = time.perf_counter()
        while state.t < t_end - 1e-12:
            lim = {"cfl": solver._dt_stable if solver._dt_stable is not None else math.inf,
                   "dt_max": num.dt_max, "growth": solver.dt_last * num.growth}
            if solver.amax > 0.0:
                lim["accel"] = num.accel_c * math.sqrt(solver.grid.dz / solver.amax)
            why[min(lim, key=lim.get)] += 1
            solver.step(state, setup.body_force, t_end - state.t)
            k = int(solver._info[INFO_ORDER_FALLBACK])
            fb += k
            sb += solver._info[INFO_STRESS_BOUND]
            vs += solver._info[INFO_VACUUM_SPEED]
            vt += solver._info[INFO_VACUUM_T]
            fb_steps += k > 0
            n += 1
        fb_all += fb
        w = time.perf_counter() - w0
        h0 = time.perf_counter()
        hosts.append(host_check(HOST_REPS, HOST_SAMPLES)[1])
        w_host += time.perf_counter() - h0
        cycle_s.append((w, n))
        print(f"cycle {c:3d}: {n:5d} steps (limit cfl {why['cfl']}, accel {why['accel']}, dt_max "
              f"{why['dt_max']}, growth {why['growth']}), first-order cells "
              f"{100 * fb / (n * nx * NZ):.2f} % of cell-steps ({fb_steps} steps with any), stress_bound "
              f"{100 * sb / (3 * n * nx * NZ):.1f} % of cell-sub-steps, vacuum_speed {int(vs)}, vacuum_T {int(vt)}, "
              f"T max {state.T.max():.3g}, {w:.1f} s, "
              f"{1e6 * w / (n * nx * NZ):.3f} us/cell-step, load {os.getloadavg()[0]:.1f}, "
              f"host {hosts[-2]:.2f} / {hosts[-1]:.2f}", flush=True)
    wall = time.perf_counter() - w_all - w_host
    steps = solver.steps - steps0
    # cycles with the host check <= HOST_TWO_CORES at both ends
    two = [cs for cs, a, b in zip(cycle_s, hosts[:-1], hosts[1:]) if max(a, b) <= HOST_TWO_CORES]
    return {"wall": wall, "steps": steps, "cells": nx * NZ, "cycles": cycles, "fallback_cells": fb_all,
            "two_core_cycles": two, "host_checks": hosts, "cycle_s": cycle_s}


def kernel_speedup(nx: int = 128, reps: int = 150, at: float = 0.3, extra: tuple[str, ...] = ()) -> dict:
    """The step kernel's own 2-thread speed-up, apart from the host's moments: the vibrated
    preset at nx x NZ between side walls, advanced ``at`` of a drive cycle (the layer in
    flight), then the same step (``solver.try_step``: the same state, dt and body force,
    not accepted, so every call does the same arithmetic) timed ``reps`` times on 1 and on
    2 threads, alternating, each sample the mean of 3 calls. Returns the minima and medians
    [s] per thread count, the median and quartiles of the paired ratios (a 1-thread sample
    over the 2-thread sample taken next, tens of ms later: the pairs cancel the host's slow
    changes of speed, up to 2x within minutes on 2026-12-25, which the minima do not) and
    the speed-up of the minima (meaningful only when the host's speed held still)."""
    import numpy as np

    _, solver, setup, state = prepare(nx, 2, True, extra)
    solver.advance(state, setup.t_start + at * setup.period, setup.body_force)
    dt = solver.next_dt(state)
    gx, gz = setup.body_force(state.t + dt)
    g_half = setup.body_force(state.t + 0.5 * dt)
    samples = {1: [], 2: []}
    for th in (1, 2):  # warm-up of both thread counts
        solver.threads = th
        solver.try_step(state, dt, gx, gz, g_half)
    for _ in range(reps):
        for th in (1, 2):
            solver.threads = th
            t0 = time.perf_counter()
            for _ in range(3):
                solver.try_step(state, dt, gx, gz, g_half)
            samples[th].append((time.perf_counter() - t0) / 3)
    one, two = np.array(samples[1]), np.array(samples[2])
    return {"nx": nx, "reps": reps, "min1": one.min(), "min2": two.min(), "med1": float(np.median(one)),
            "med2": float(np.median(two)), "speedup_min": one.min() / two.min(),
            "speedup_paired": float(np.median(one / two)),
            "paired_q25": float(np.percentile(one / two, 25)), "paired_q75": float(np.percentile(one / two, 75)),
            "load": os.getloadavg()[0]}


def show_kernel(k: dict, nz: int) -> None:
    print(f"kernel speed-up at {k['nx']} x {nz} (one step, {k['reps']} alternating samples per "
          f"thread count): 1 thread min {1e3 * k['min1']:.3f} ms (median {1e3 * k['med1']:.3f}), "
          f"2 threads min {1e3 * k['min2']:.3f} ms (median {1e3 * k['med2']:.3f}); speed-up: median of "
          f"the paired ratios {k['speedup_paired']:.2f} (quartiles {k['paired_q25']:.2f}-{k['paired_q75']:.2f}; "
          f"target >= 1.7), of the minima {k['speedup_min']:.2f} (load average {k['load']:.1f})", flush=True)


def show(r: dict) -> None:
    print(f"{r['nx']:>4d} x {r['nz']}  threads {r['threads']}  steps {r['steps']:>6d}  "
          f"steps/cycle {r['steps_per_cycle']:>7.0f}  wall us/cell-step {r['us_cell']:.4f}  "
          f"cpu us/cell-step {r['cpu_us_cell']:.4f}  (load average {r['load']:.1f}; thread cpu s "
          f"{', '.join(f'{c:.2f}' for c in r['threads_cpu'])})", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fraction", type=float, default=0.5, help="fraction of a drive cycle run")
    ap.add_argument("--measure-256", action="store_true", help="also run 256 x 161 (2 threads)")
    ap.add_argument("--nx", type=int, default=128, help="the wide grid (default 128)")
    ap.add_argument("--no-base", action="store_true", help="skip the 5 x 161 reference")
    ap.add_argument("--only-256", action="store_true",
                    help="run only 256 x 161 on 2 threads (e.g. --only-256 --fraction 100: the "
                         "target itself, ~11-15 min)")
    ap.add_argument("--per-cycle", action="store_true",
                    help="run only 256 x 161 on 2 threads, cycle by cycle, printing each cycle's "
                         "steps, the limits that set them and the first-order fallbacks "
                         "(--per-cycle --fraction 100: the target)")
    ap.add_argument("--kernel-reps", type=int, default=150,
                    help="samples per thread count of the kernel speed-up (0: skip it)")
    ap.add_argument("--pairs", type=int, default=3,
                    help="whole 128 x 161 runs on 1 and 2 threads, alternating (median of the pairs' ratios)")
    ap.add_argument("--kernel-only", action="store_true",
                    help="only the host check, the kernel speed-up and the 100 cycles at 256 x 161 "
                         "projected from the kernel's fastest step (~1 min)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="configuration change for every run (repeatable)")
    args = ap.parse_args()
    if args.set:
        print(f"configuration changes: {', '.join(args.set)}")
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    t1, ratio, ratio_med = host_check()
    print(f"host check: the same arithmetic on each of 2 threads takes {ratio:.2f}x the time of 1 thread "
          f"at best, {ratio_med:.2f}x in the median sample ({t1 * 1e3:.1f} ms; 1.0 = two free cores; "
          f"a 2-thread speed-up is at most ~{2 / ratio_med:.2f} at this hour)", flush=True)
    if args.per_cycle:
        r = run_cycles(256, 2, args.fraction, extra=tuple(args.set))
        print(f"{args.fraction:g} cycles at 256 x {NZ}: {r['wall'] / 60:.1f} min wall, {r['steps']} steps "
              f"({r['steps'] / args.fraction:.0f} per cycle), {1e6 * r['wall'] / (r['steps'] * r['cells']):.3f} "
              f"us/cell-step; 100 cycles at this rate: {100 * r['wall'] / args.fraction / 60:.1f} min "
              f"(target <= 10 min); first-order cells {100 * r['fallback_cells'] / (r['steps'] * r['cells']):.2f} % "
              f"of cell-steps")
        two = r["two_core_cycles"]
        if two:
            sec = sum(w for w, _ in two) / sum(n for _, n in two) * r["steps"] / args.fraction
            print(f"cycles with the host check <= {HOST_TWO_CORES} at both ends (a second core given): "
                  f"{len(two)} of {len(r['host_checks']) - 1}; 100 cycles at their pace (seconds per "
                  f"step x this run's steps per cycle): {100 * sec / 60:.1f} min")
        else:
            print(f"no cycle had the host check <= {HOST_TWO_CORES} at both ends")
        fastest = min(r["cycle_s"], key=lambda wn: wn[0] / wn[1])
        print(f"fastest cycle: {fastest[0]:.1f} s for {fastest[1]} steps, 100 cycles at its pace: "
              f"{100 * fastest[0] / fastest[1] * r['steps'] / args.fraction / 60:.1f} min")
        return
    if args.only_256:
        r = measure(256, 2, args.fraction, walls=True, extra=tuple(args.set))
        show(r)
        print(f"{args.fraction:g} cycles at 256 x {r['nz']}: {r['wall'] / 60:.1f} min wall "
              f"({100 * r['steps_per_cycle'] * r['cells'] * r['us_cell'] * 1e-6 / 60:.1f} min for 100 "
              f"cycles; target <= 10 min)")
        return
    if args.kernel_only:
        show_kernel(kernel_speedup(args.nx, max(args.kernel_reps, 1), extra=tuple(args.set)), NZ)
        # the 100 cycles at 256 x 161 from the kernel's fastest 2-thread step and the steps
        # of one measured cycle (the first cycle: 515 steps; 509 per cycle over the 100 of
        # the --per-cycle run on 2026-12-25, so the projection is ~1 % high on that count)
        k = kernel_speedup(256, 40, extra=tuple(args.set))
        cyc = measure(256, 2, 1.0, walls=True, extra=tuple(args.set))
        show(cyc)
        print(f"100 cycles at 256 x {NZ} from the kernel's fastest 2-thread step ({1e3 * k['min2']:.2f} ms; "
              f"median {1e3 * k['med2']:.2f}) x the {cyc['steps']} steps of the first cycle: "
              f"{100 * cyc['steps'] * k['min2'] / 60:.1f} min (median {100 * cyc['steps'] * k['med2'] / 60:.1f}; "
              f"target <= 10 min; the first cycle itself took {cyc['wall']:.1f} s, "
              f"{100 * cyc['wall'] / 60:.1f} min per 100)", flush=True)
        return
    base = None
    if not args.no_base:
        # the nx-column kernel (x-uniform fast path off), as the per cell-step reference
        base = measure(5, 1, args.fraction, walls=False, extra=tuple(args.set))
        show(base)
    nx = args.nx
    ratios = []
    for _ in range(max(args.pairs, 1)):  # whole runs, 1 and 2 threads alternating
        one = measure(nx, 1, args.fraction, walls=True, extra=tuple(args.set))
        show(one)
        two = measure(nx, 2, args.fraction, walls=True, extra=tuple(args.set))
        show(two)
        ratios.append(one["wall"] / two["wall"] * two["steps"] / one["steps"])
    if base is not None:
        print(f"cost per cell-step {nx} x {one['nz']} / 5 x {base['nz']} (1 thread, wall): {one['us_cell'] / base['us_cell']:.2f} "
              f"(cpu: {one['cpu_us_cell'] / base['cpu_us_cell']:.2f}; target <= 1)")
    print(f"speed-up on 2 threads at {nx} x {one['nz']} (wall, whole runs): median {statistics.median(ratios):.2f} "
          f"of {len(ratios)} pairs ({', '.join(f'{x:.2f}' for x in ratios)}; target >= 1.7; load average {two['load']:.1f})")
    print(f"speed-up the work split allows (1-thread cpu / busiest thread's cpu on 2, last pair): "
          f"{one['cpu'] / two['busiest_cpu'] * two['steps'] / one['steps']:.2f}")
    if args.kernel_reps > 0:
        show_kernel(kernel_speedup(nx, args.kernel_reps, extra=tuple(args.set)), one["nz"])
    nz = one["nz"]
    if args.measure_256:
        r = measure(256, 2, args.fraction, walls=True, extra=tuple(args.set))
        show(r)
        minutes = 100 * r["steps_per_cycle"] * 256 * nz * r["us_cell"] * 1e-6 / 60
        print(f"100 cycles at 256 x {nz}, from {args.fraction:g} cycle(s) of it: {minutes:.1f} min (target <= 10 min)")
    else:
        # (until 2026-12-25 a projection from 128 x 161 with twice its steps per cycle was
        # printed here: 25-27 min against 10-14 min measured, the x limits do not halve dt)
        print(f"100 cycles at 256 x {nz}: --per-cycle --fraction 100 runs them (the target itself, "
              f"10-14 min), --kernel-only projects them from the kernel's step")


if __name__ == "__main__":
    main()
