"""Experiment analysis (SPEC §7-§8): tracks -> modified Voronoi fields -> nu(z, t), flux, a_b.

Plain functions over arrays and DataFrames; numerics (:mod:`.voronoi`, :mod:`.average`,
:mod:`.kinematics`) are separate from I/O (:mod:`.io`, :mod:`.run`) and from the camera
step (:mod:`.camera`, imports trackpy lazily).
"""

from .average import horizontal_average, masked_average, phase_bin, phase_of, time_bin
from .io import Repeat, load_repeat, validate
from .kinematics import a_b_from_cm, a_b_from_forces, line_crossings, track_velocities
from .pipeline import Settings, combine, fields_from_repeats, repeat_sums
from .run import compute_fields
from .voronoi import PixelGrid, close_pairs, modified_voronoi_cells, raster_frame

__all__ = [
    "PixelGrid", "Repeat", "Settings", "a_b_from_cm", "a_b_from_forces", "close_pairs", "combine",
    "compute_fields", "fields_from_repeats", "horizontal_average", "line_crossings",
    "load_repeat", "masked_average", "modified_voronoi_cells", "phase_bin", "phase_of",
    "raster_frame", "repeat_sums", "time_bin", "track_velocities", "validate",
]
