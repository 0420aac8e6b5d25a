"""A Recording -> the SPEC §10 tracks format (mm, mm/s, N) with TracksMeta."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..config import RunConfig
from ..hashing import config_hash
from ..tracks import TracksMeta
from .protocols import RunInfo
from .simulation import FORCE_COLUMNS, Recording


def config_digest(cfg: RunConfig) -> str:
    """Short hash of the resolved config without ``dem.seed``-independent noise (for resume checks)."""
    return config_hash(cfg.model_dump(mode="json"), length=16)


def tracks_table(rec: Recording) -> pd.DataFrame:
    """One row per ball per frame: frame, particle, x, z [mm], vx, vz [mm/s]."""
    n_f, n_b, _ = rec.position.shape
    return pd.DataFrame({
        "frame": np.repeat(np.arange(n_f, dtype=np.int64), n_b),
        "particle": np.tile(np.arange(n_b, dtype=np.int64), n_f),
        "x": rec.position[..., 0].ravel() * 1e3,
        "z": rec.position[..., 1].ravel() * 1e3,
        "vx": rec.velocity[..., 0].ravel() * 1e3,
        "vz": rec.velocity[..., 1].ravel() * 1e3,
    })


def frames_table(rec: Recording) -> pd.DataFrame:
    """One row per frame: frame, time [s], z_plate [mm], wall forces on the balls [N]."""
    out = {"frame": np.arange(len(rec.time), dtype=np.int64), "time": rec.time,
           "z_plate": rec.z_plate * 1e3}
    out.update({name: rec.forces[name] for name in FORCE_COLUMNS})
    return pd.DataFrame(out)


def tracks_meta(cfg: RunConfig, rec: Recording, info: RunInfo, *, repeat: int, seed_entropy,
                engine: str, ball_mass: float) -> TracksMeta:
    """Metadata of one repeat (SPEC §10 keys + provenance in ``extra``)."""
    d = cfg.cell.diameter_mm
    vib = cfg.scenario == "vibrated"
    extra = {
        "seed": int(cfg.dem.seed), "seed_entropy": str(seed_entropy), "repeat": int(repeat),
        "ball_mass_kg": ball_mass, "n_balls": cfg.cell.n_balls, "engine": engine,
        "youngs_modulus_pa": cfg.dem.youngs_modulus, "timestep_s": info.dt,
        "impact_speed_m_s": info.impact_speed, "predicted_peak_overlap_d": info.predicted_overlap / (d * 1e-3),
        "steps": rec.steps, "solver_wall_seconds": rec.wall_seconds,
        "force_columns": "mean wall force on the balls over the frame interval centred on the frame [N]",
        "config_digest": config_digest(cfg), "dem": cfg.dem.model_dump(mode="json"),
        "config": cfg.flat(),
    }
    if vib:  # Gamma is a SPEC key; the waveform and S = A^2 omega^2 / (g D) ride along
        from ..drive import drive_numbers

        dn = drive_numbers(cfg)
        extra["waveform"], extra["shaking_parameter"] = dn["waveform"], dn["shaking_parameter"]
    if rec.max_overlap is not None:
        extra["max_overlap_d"] = rec.max_overlap / (d * 1e-3)
    return TracksMeta(
        frame_rate=cfg.dem.frame_rate, diameter=d, cell_width=cfg.cell.width * d,
        cell_height=cfg.cell.height * d, scenario=cfg.scenario,
        frequency=cfg.vibration.frequency if vib else None,
        gamma=cfg.vibration.gamma if vib else None, length_unit="mm",
        release_frame=info.release_frame, extra=extra,
    )
