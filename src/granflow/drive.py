"""The vibrating plate: the single definition of the drive for continuum and particles
(layer 3: below both sources).

The lab measured the plate *position* with the camera and took the acceleration from it;
granflow does exactly the same (SPEC §6): sample the position (840 Hz default, optional
noise), take the second difference, convolve with a 5 ms top-hat, subtract the mean.

All functions here are plain numpy over SI-ish units: time in s, position in mm,
acceleration in mm/s^2 unless a name says ``_g``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .atomic import write_text
from .config import ConfigError, RunConfig, read_user_text
from .signal import second_difference, tophat
from .units import G_SI, amplitude_mm, gamma_from_amplitude


def half_sine(t: np.ndarray, amplitude: float, frequency: float) -> np.ndarray:
    """Boundary position z_b = A max(0, sin 2 pi f t) [units of amplitude]."""
    return amplitude * np.maximum(0.0, np.sin(2.0 * math.pi * frequency * np.asarray(t, float)))


def sine(t: np.ndarray, amplitude: float, frequency: float) -> np.ndarray:
    """Boundary position z_b = A sin 2 pi f t [units of amplitude] (the literature's drive)."""
    return amplitude * np.sin(2.0 * math.pi * frequency * np.asarray(t, float))


#: the synthesised plate motions, by ``vibration.waveform``
WAVEFORMS = {"half_sine": half_sine, "sine": sine}


def acceleration_from_position(z: np.ndarray, rate: float, smoothing: float,
                               periodic: bool) -> np.ndarray:
    """Lab recipe: second difference of sampled position, top-hat, mean removed [mm/s^2]."""
    dt = 1.0 / rate
    a = tophat(second_difference(z, dt, periodic), dt, smoothing, periodic)
    return a - a.mean()


def read_trajectory_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a measured plate trajectory CSV: columns time [s], position [mm].

    A header line is allowed. Times must be finite and strictly increasing, at least 8 rows.
    """
    p = Path(path)
    raw = read_user_text(p, f"vibration.trajectory_csv = '{p}': file")
    rows = []
    for lineno, line in enumerate(raw.splitlines(), 1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        parts = [x.strip() for x in s.replace(";", ",").split(",")]
        if len(parts) < 2:
            parts = s.split()
        try:
            t, z = float(parts[0]), float(parts[1])
        except (ValueError, IndexError):
            if not rows and lineno == 1:
                continue  # header
            raise ConfigError(
                f"vibration.trajectory_csv = '{p}': line {lineno} is not 'time, position' numbers"
            ) from None
        rows.append((t, z))
    if len(rows) < 8:
        raise ConfigError(f"vibration.trajectory_csv = '{p}': needs at least 8 rows, has {len(rows)}")
    arr = np.asarray(rows)
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"vibration.trajectory_csv = '{p}': contains non-finite values")
    if np.any(np.diff(arr[:, 0]) <= 0):
        raise ConfigError(f"vibration.trajectory_csv = '{p}': time must be strictly increasing")
    return arr[:, 0], arr[:, 1]


def write_trajectory_csv(path: str | Path, t: np.ndarray, z: np.ndarray) -> None:
    """Write a plate trajectory CSV (time [s], position [mm]) atomically."""
    rows = "".join(f"{ti:.9g},{zi:.9g}\n" for ti, zi in zip(t, z))
    write_text(path, "time_s,position_mm\n" + rows)


@dataclass
class PlateDrive:
    """A plate trajectory and the acceleration the lab would infer from it.

    ``t``, ``z`` are the (sampled) position [s, mm]; ``a`` the processed acceleration
    [mm/s^2] on the same samples. ``period`` is set for a periodic (synthesised) drive, in
    which case the samples cover exactly one period and evaluation wraps.
    """

    t: np.ndarray
    z: np.ndarray
    a: np.ndarray
    period: float | None
    amplitude: float  # mm
    frequency: float  # Hz
    g_mm: float  # mm/s^2
    waveform: str = "half_sine"  # the synthesised motion (WAVEFORMS); measured traces: "measured"

    # -- evaluation ----------------------------------------------------------------
    def _wrap(self, t: np.ndarray | float) -> np.ndarray:
        t = np.asarray(t, float)
        if self.period is not None:
            return np.mod(t, self.period)
        if np.any(t < self.t[0] - 1e-12) or np.any(t > self.t[-1] + 1e-12):
            raise ConfigError(
                f"vibration.trajectory_csv covers {self.t[0]:.4g}-{self.t[-1]:.4g} s, "
                f"the run needs up to {float(np.max(t)):.4g} s"
            )
        return t

    def _interp(self, t: np.ndarray | float, y: np.ndarray) -> np.ndarray:
        if self.period is not None and isinstance(t, float):  # fast scalar path (solver)
            n = self.t.size
            x = (t % self.period) / self.period * n
            j = int(x)
            f = x - j
            j %= n
            return float(y[j] + f * (y[(j + 1) % n] - y[j]))
        tw = self._wrap(t)
        if self.period is not None:
            tt = np.append(self.t, self.period)
            yy = np.append(y, y[0])
            return np.interp(tw, tt, yy)
        return np.interp(tw, self.t, y)

    def position(self, t):
        """Plate position [mm] at time t [s] (linear interpolation of the samples)."""
        return self._interp(t, self.z)

    def true_position(self, t):
        """Noise-free trajectory [mm]: the analytic half-sine or sine, or the measured samples."""
        if self.period is not None:
            return WAVEFORMS[self.waveform](np.asarray(t, float), self.amplitude, self.frequency)
        return self.position(t)

    @property
    def floor_offset(self) -> float:
        """Height [mm] added to the trajectory where the plate is a floor that cannot go below
        z = 0 (the particle cell): A for the sine (its lowest point is then the floor), 0
        for the half-sine and a measured trace (which are clipped at 0, SPEC §6)."""
        return self.amplitude if (self.period is not None and self.waveform == "sine") else 0.0

    def acceleration(self, t):
        """Processed plate acceleration [mm/s^2] at time t [s]."""
        return self._interp(t, self.a)

    def acceleration_g(self, t):
        """Processed plate acceleration in units of g."""
        return self.acceleration(t) / self.g_mm

    @property
    def duration(self) -> float:
        return self.period if self.period is not None else float(self.t[-1] - self.t[0])

    def gamma_estimate(self) -> float:
        """Gamma recovered from the position samples: A_measured (2 pi f)^2 / g, with A the
        full range for the half-sine (0 to A) and half of it for the sine (-A to A)."""
        amp = float(np.max(self.z) - np.min(self.z))
        if self.waveform == "sine":
            amp *= 0.5
        return gamma_from_amplitude(amp, self.frequency, self.g_mm * 1e-3)


def synthesised_drive(gamma: float, frequency: float, sample_rate: float = 840.0,
                      smoothing: float = 5e-3, noise_mm: float = 0.0, seed: int = 0,
                      g: float = G_SI, waveform: str = "half_sine") -> PlateDrive:
    """The half-sine (or the sine, ``waveform="sine"``) sampled over one period at
    ``sample_rate`` and processed as in the lab."""
    if waveform not in WAVEFORMS:
        raise ConfigError(f"vibration.waveform = {waveform!r}: allowed: {', '.join(WAVEFORMS)}")
    n = max(8, int(round(sample_rate / frequency)))
    dt = 1.0 / (n * frequency)  # an exact number of samples per period
    t = np.arange(n) * dt
    amp = amplitude_mm(gamma, frequency, g)
    z = WAVEFORMS[waveform](t, amp, frequency)
    if noise_mm > 0:
        z = z + np.random.default_rng(seed).normal(0.0, noise_mm, n)
    a = acceleration_from_position(z, 1.0 / dt, smoothing, periodic=True)
    return PlateDrive(t, z, a, 1.0 / frequency, amp, frequency, g * 1e3, waveform)


def measured_drive(path: str | Path, frequency: float, sample_rate: float | None = None,
                   smoothing: float = 5e-3, noise_mm: float = 0.0, seed: int = 0,
                   g: float = G_SI) -> PlateDrive:
    """A user-measured trajectory, resampled uniformly (at ``sample_rate`` if given)."""
    t_raw, z_raw = read_trajectory_csv(path)
    rate = sample_rate or 1.0 / float(np.median(np.diff(t_raw)))
    n = int(math.floor((t_raw[-1] - t_raw[0]) * rate)) + 1
    t = t_raw[0] + np.arange(n) / rate
    z = np.interp(t, t_raw, z_raw)
    if noise_mm > 0:
        z = z + np.random.default_rng(seed).normal(0.0, noise_mm, n)
    a = acceleration_from_position(z, rate, smoothing, periodic=False)
    amp = 0.5 * float(np.max(z) - np.min(z))
    return PlateDrive(t - t[0], z, a, None, 2 * amp, frequency, g * 1e3, "measured")


def drive_from_config(cfg: RunConfig) -> PlateDrive:
    """The plate drive a config describes (synthesised half-sine or sine, or measured CSV)."""
    v = cfg.vibration
    if v.trajectory_csv:
        return measured_drive(v.trajectory_csv, v.frequency, v.sample_rate, v.smoothing,
                              v.noise_mm, v.noise_seed, cfg.cell.g)
    return synthesised_drive(v.gamma, v.frequency, v.sample_rate, v.smoothing,
                             v.noise_mm, v.noise_seed, cfg.cell.g, v.waveform)


def drive_numbers(cfg: RunConfig) -> dict[str, float | str]:
    """Gamma, S = A^2 omega^2 / (g D), the amplitude A [mm] and the waveform of a config's
    drive (reported as dataset attributes, in summaries and on the CLI)."""
    from .units import shaking_parameter

    v = cfg.vibration
    wave = "measured" if v.trajectory_csv else v.waveform
    return {"waveform": wave, "gamma": v.gamma,
            "shaking_parameter": shaking_parameter(v.gamma, v.frequency, cfg.cell.diameter_mm, cfg.cell.g),
            "amplitude_mm": amplitude_mm(v.gamma, v.frequency, cfg.cell.g)}
