"""Particle simulation of the experiment on LAMMPS (SPEC §9): the lab stand-in.

Entry points: :func:`run_repeats` (many seeded repeats in parallel, resumable, written in
the SPEC §10 tracks format) and :func:`run_one` (one repeat in this process). LAMMPS is
imported lazily, so ``import granflow.particles`` stays cheap. See docs/dem.md.
"""

from .repeats import RepeatsSummary, repeat_path, repeat_seed, run_one, run_repeats

__all__ = ["RepeatsSummary", "repeat_path", "repeat_seed", "run_one", "run_repeats"]
