"""The fixed list of critical mutants (issue 13), each applied alone to a copy of the source
and tested with the fast tests named for it. Exit 1 if a mutant survives, if a patch no
longer applies (its text is not found exactly once: the list must follow the code), or if
the named tests fail on the unmutated copy.

    python tests/mutants/critical.py            # all (CI: .ci/run)
    python tests/mutants/critical.py flux_sign  # one, by name
    python tests/mutants/critical.py --planted  # the further planted bugs (not in CI)

One copy of ``src`` is made and each mutant is written into it and undone (content and
time stamps restored), so numba's on-disk cache of the copy stays valid between mutants.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


@dataclass(frozen=True)
class Mutant:
    name: str
    path: str  # under src/granflow
    old: str
    new: str
    tests: tuple[str, ...]
    why: str


MUTANTS = (
    Mutant("flux_sign", "signal.py",
           "return tc, np.where(down[hit], 1.0, -1.0)", "return tc, np.where(down[hit], 1.0, 1.0)",
           ("tests/test_promises_signal_drive.py::test_down_up_down_through_the_line_nets_one",),
           "upward crossings of the flux line counted as downward"),
    Mutant("verdict_time_tol", "compare/verdict.py",
           "time_tol: float = 5e-3", "time_tol: float = 15e-3",
           ("tests/compare/test_verdict_tolerances.py",),
           "the verdict's time tolerance 5 ms -> 15 ms"),
    Mutant("verdict_phase_sem", "compare/verdict.py",
           "tol = max(th.phase_tol, th.n_stderr * sem) if _all_finite(sem) else th.phase_tol",
           "tol = th.phase_tol",
           ("tests/compare/test_verdict_tolerances.py",),
           "the phase tolerance no longer widens with the particles' standard error"),
    Mutant("drive_zero_mean", "drive.py",
           "return a - a.mean()", "return a",
           ("tests/test_promises_signal_drive.py::test_measured_drive_over_a_fraction_of_periods_has_zero_mean",),
           "the plate drive's zero-mean correction removed"),
    Mutant("ball_restitution", "particles/contact.py",
           "return self._lammps(self.restitution, self.friction, self.mass / 2, self.radius / 2)",
           "return self._lammps(self.wall_restitution, self.friction, self.mass / 2, self.radius / 2)",
           ("tests/particles/test_contact_promises.py::test_head_on_collision_restitution_is_the_ball_value",),
           "ball-ball restitution silently replaced by the wall restitution (LAMMPS collision)"),
    Mutant("landing_threshold", "observables.py",
           "elif airborne and a[i] > landing >= a[i - 1]:",
           "elif airborne and a[i] > takeoff >= a[i - 1]:",
           ("tests/test_promises_events.py::test_noisy_hysteresis_one_flight_per_cycle",),
           "no hysteresis: landing at the take-off threshold"),
    Mutant("config_thresholds", "analysis.py",
           '"landing": analysis.landing_threshold}', '"landing": 0.25}',
           ("tests/test_promises_events.py::test_summary_takes_the_last_full_cycle_and_the_config_thresholds",),
           "the config's landing threshold ignored by summarize_run"),
    Mutant("average_width", "fields/pipeline.py",
           "size = avg.kernel_size(s.average_diameters * D, grid.h)", "size = avg.kernel_size(D, grid.h)",
           ("tests/fields/test_promises_fields.py::test_average_spans_2d_on_a_step_profile",),
           "the masked average spans 1 D instead of 2 D"),
    Mutant("combine_last_repeat", "fields/pipeline.py",
           'acc[off:off + p["nb"]] += p[key]', 'acc[off:off + p["nb"]] = p[key]',
           ("tests/fields/test_promises_fields.py::test_repeats_that_differ_combine_as_a_frame_weighted_mean",),
           "combine keeps the last repeat's sums instead of adding them"),
    Mutant("calibration_scale", "fields/camera.py",
           "mpp = diameter / pixels_per_diameter", "mpp = diameter / (pixels_per_diameter + 1)",
           ("tests/fields/test_promises_fields.py::test_calibration_against_hand_numbers",),
           "a consistent scale error in the calibration (cancels when rendering and tracking agree)"),
    Mutant("footprint_pairs", "fields/voronoi.py",
           "    dmax = 2.0 * diameter\n", "    dmax = 1.5 * diameter\n",
           ("tests/fields/test_promises_fields.py::test_raster_labels_are_the_nearest_centre_inside_the_footprint",),
           "the footprint joins pairs closer than 1.5 D instead of 2 D"),
    Mutant("cell_list_neighbours", "fields/voronoi.py",
           "for xb in range(max(0, bx[i] - 1), min(nbx, bx[i] + 2)):",
           "for xb in range(max(0, bx[i] - 1), min(nbx, bx[i] + 1)):",
           ("tests/fields/test_fast_paths.py::test_close_pairs_cell_list_and_tree_give_every_pair_closer_than_2d",),
           "the compiled cell list skips the right-hand neighbour bin: pairs across a bin edge lost"),
    Mutant("a_b_cm_normal", "fields/kinematics.py",
           "return (a + g) / g * normal_z", "return (a + g) / g",
           ("tests/fields/test_pipeline.py::test_freefall_dataset_contract_and_physics",),
           "a_b_cm without the reference wall's normal (the lid pulls instead of pushing)"),
    Mutant("sweep_hash_separators", "sweep/spec.py",
           "return _hash(d, compact=True)", "return _hash(d, compact=False)",
           ("tests/sweep/test_spec_values.py::test_point_hash_is_the_sha256_of_the_compact_sorted_json",),
           "the sweep point hash with other JSON separators: every stored receipt goes stale"),
    Mutant("dem_timestep_longer_contact", "particles/contact.py",
           "return min(bb, bw)", "return max(bb, bw)",
           ("tests/particles/test_contact_estimates.py::test_model_takes_the_shorter_contact_time_and_the_larger_overlap",),
           "the DEM time step resolves the longer (ball-wall) contact, not the shorter ball-ball one"),
)

# Further planted bugs, one per new test that the critical list does not already exercise:
# run on demand (``--planted``), not in CI (some need a reproduce run or a dask cluster).
PLANTED = (
    Mutant("scheduler_ignored", "sweep/run.py", "    if scheduler:\n", "    if False:\n",
           ("tests/sweep/test_scheduler.py::test_sweep_runs_on_the_given_scheduler",),
           "sweep --scheduler ADDRESS silently starts a local cluster"),
    Mutant("phase_bins_flag", "fields/run.py", "        s.phase_bins = phase_bins\n",
           "        s.phase_bins = s.phase_bins\n",
           ("tests/fields/test_cli_overrides.py::test_vibrated_flags",), "granflow fields --phase-bins ignored"),
    Mutant("keep_2d_flag", "fields/run.py", "time_bin=time_bin, keep_2d=keep_2d)",
           "time_bin=time_bin, keep_2d=False)",
           ("tests/fields/test_cli_overrides.py::test_freefall_flags",), "granflow fields --keep-2d ignored"),
    Mutant("takeoff_at_zero", "observables.py", "            if ap[i] < -g:", "            if ap[i] < 0.0:",
           ("tests/test_observables_promises.py",), "the inelastic ball leaves when the plate decelerates at all"),
    Mutant("passage_no_interp", "observables.py", "f = (lv - cum[k - 1]) / (cum[k] - cum[k - 1])", "f = 0.0",
           ("tests/test_observables_promises.py::test_passage_times_by_hand",),
           "passage times not interpolated within the sample"),
    Mutant("last_cycle_shift", "observables.py", "start = np.floor(t_end * f + 1e-9) / f - 1.0 / f",
           "start = np.floor(t_end * f + 1e-9) / f - 0.5 / f",
           ("tests/test_observables_promises.py::test_last_cycle",), "last_cycle starts half a cycle late"),
    Mutant("ms_text", "compare/verdict.py", 'f"{1e3 * x:.1f} ms"', 'f"{1e3 * x:.2f} ms"',
           ("tests/compare/test_verdict_texts.py",), "verdict texts quote times with another precision"),
    Mutant("plate_profile_max", "compare/verdict.py", "prof = np.nanmean(nu, axis=1)", "prof = np.nanmax(nu, axis=1)",
           ("tests/compare/test_verdict_texts.py::test_plate_emptying_by_hand",),
           "the plate region's nu taken as its maximum, not its mean"),
    Mutant("x_pressure_increment_dropped", "continuum/kernels.py",
           "            ac = dt * c2[ic, k]\n            am = dt * c2[im, k]\n",
           "            ac = 0.0 * c2[ic, k]\n            am = 0.0 * c2[im, k]\n",
           ("tests/continuum/test_x_implicit.py::test_sound_in_a_dense_gas_on_a_coarse_x_grid_is_damped_above_the_explicit_limit",),
           "the implicit x-pressure increment c^2 dt d(rho_f u')/dx left out of the row solve"),
    Mutant("x_viscous_dropped", "continuum/kernels.py",
           "            ec = lam[ic, k] + mu[ic, k]\n            em = lam[im, k] + mu[im, k]\n",
           "            ec = 0.0 * mu[ic, k]\n            em = 0.0 * mu[im, k]\n",
           ("tests/continuum/test_x_implicit.py::test_packed_column_along_x_is_hydrostatic_far_above_the_explicit_step_limits",),
           "the x-normal viscous stress left out of the row solve (and so of u altogether)"),
    Mutant("side_wall_force_explicit", "continuum/kernels.py",
           "                    side[SIDE_S_LEFT + s, k] += sgn",
           "                    side[SIDE_S_LEFT + s, k] += 0.0 * sgn",
           ("tests/continuum/test_symmetry.py::test_gravity_along_x_between_side_walls_is_the_z_column_transposed",),
           "the side-wall force keeps the explicit P_xx of x_walls (the interior's is implicit)"),
    Mutant("draining_T_cap_dropped", "continuum/kernels.py",
           "                    if -corr > cap:\n",
           "                    if False:\n",
           ("tests/continuum/test_vacuum_bounds.py",),
           "a draining cell's T correction heats without the neighbourhood cap (the vacuum runaway)"),
    Mutant("x_conduction_dropped", "continuum/kernels.py",
           "                kr[i, k] = 0.0 if (xw and i == nx - 1) else _harm(kap[i, k], kap[ir, k])\n",
           "                kr[i, k] = 0.0\n                kl[i, k] = 0.0\n",
           ("tests/continuum/test_symmetry.py::test_gravity_along_x_between_side_walls_is_the_z_column_transposed",),
           "the implicit x-conduction's face conductivities zeroed (no x heat flux)"),
    Mutant("fct_outflow_unlimited", "continuum/kernels.py",
           "                r_out[i, k] = max(have, 0.0) / p_out\n",
           "                r_out[i, k] = 1.0\n",
           ("tests/continuum/test_extrap_local.py",),
           "extrap2's density correction takes more out of a cell than it has (no FCT outflow limit)"),
    Mutant("min_a_b_max", "analysis.py", "out[\"min_a_b\"] = float(np.nanmin(a[sel]))",
           "out[\"min_a_b\"] = float(np.nanmax(a[sel]))",
           ("tests/compare/test_reproduce_values.py",), "the vibrated min a_b is the maximum (reproduce --quick)"),
)


def _copy_source(dest: Path) -> Path:
    src = dest / "src"
    shutil.copytree(ROOT / "src", src, ignore=shutil.ignore_patterns("*.egg-info"))
    return src


# Per-run time limits [s]. The unmutated baseline runs every named test (5 s on an idle
# machine) and must pass, so its limit is generous. A mutant's run stops at MUTANT_TIMEOUT and
# counts as killed: the longest mutant takes 15 s. ``cell_list_neighbours`` ran into the
# limit in CI (300 s on 2026-12-22, 120 s on 2026-12-25): under CI=true pytest explained its
# failed set comparison with an untruncated difflib diff (docs/testing.md; the test now
# compares the sets itself).
BASELINE_TIMEOUT = 600.0
MUTANT_TIMEOUT = 60.0


def _pytest(src: Path, tests, timeout: float) -> tuple[int, str]:
    """Run the tests on the copy; (return code, last line of output), (-1, "timeout") after
    ``timeout`` s. pytest's faulthandler dumps every thread's stack 10 s before the limit,
    and a timeout prints the dump's first lines (the innermost frames: where a hung run
    waits)."""
    env = dict(os.environ, PYTHONPATH=str(src))
    cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", "--no-header",
           "-o", "addopts=", "-o", f"faulthandler_timeout={max(timeout - 10.0, 1.0):g}", *tests]
    try:
        r = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        out = b"".join(x for x in (exc.stdout, exc.stderr) if isinstance(x, bytes))
        lines = out.decode(errors="replace").splitlines()
        at = next((n for n, t in enumerate(lines) if t.startswith("Timeout (")), max(len(lines) - 25, 0))
        print("\n".join(f"    | {t}" for t in lines[at:at + 25]))  # the innermost frames first
        return -1, "timeout"
    lines = (r.stdout + r.stderr).strip().splitlines()
    return r.returncode, lines[-1] if lines else ""


def main(names: list[str]) -> int:
    pool = MUTANTS
    if "--planted" in names:
        names = [n for n in names if n != "--planted"]
        pool = MUTANTS + PLANTED if names else PLANTED
    chosen = [m for m in pool if not names or m.name in names]
    unknown = set(names) - {m.name for m in pool}
    if unknown:
        print(f"unknown mutant(s): {', '.join(sorted(unknown))}", file=sys.stderr)
        return 2
    failed = []
    with tempfile.TemporaryDirectory(prefix="granflow-mutants-") as tmp:
        src = _copy_source(Path(tmp))
        probe = subprocess.run([sys.executable, "-c", "import granflow; print(granflow.__file__)"],
                               env=dict(os.environ, PYTHONPATH=str(src)), capture_output=True, text=True)
        if not probe.stdout.strip().startswith(str(src)):
            print(f"the copy is not imported (granflow from {probe.stdout.strip()!r})", file=sys.stderr)
            return 1
        # every patch must apply exactly once, or the list has rotted
        for m in chosen:
            n = (src / "granflow" / m.path).read_text().count(m.old)
            if n != 1:
                failed.append(m.name)
                print(f"{m.name}: patch text found {n} times in src/granflow/{m.path} (must be 1)")
        if failed:
            return 1
        tests = sorted({t for m in chosen for t in m.tests})
        t0 = time.perf_counter()
        rc, last = _pytest(src, tests, BASELINE_TIMEOUT)
        print(f"baseline (unmutated): {last} [{time.perf_counter() - t0:.0f} s]")
        if rc != 0:
            print("the named tests fail without a mutant: fix them first")
            return 1
        for m in chosen:
            f = src / "granflow" / m.path
            text, st = f.read_text(), f.stat()
            f.write_text(text.replace(m.old, m.new))
            t0 = time.perf_counter()
            try:
                rc, last = _pytest(src, m.tests, MUTANT_TIMEOUT)
            finally:
                f.write_text(text)
                os.utime(f, ns=(st.st_atime_ns, st.st_mtime_ns))
            killed = rc not in (0, 5)  # 5: no tests collected counts as survived
            print(f"{m.name:22s} {'killed' if killed else 'SURVIVED'} [{time.perf_counter() - t0:.0f} s] "
                  f"{m.why} ({last})")
            if not killed:
                failed.append(m.name)
    if failed:
        print(f"{len(failed)} critical mutant(s) survived: {', '.join(failed)}")
        return 1
    print(f"all {len(chosen)} critical mutants killed")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
