"""Figures of a sweep's combined file (``granflow plot DIR/sweep.nc``)."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np

from ..atomic import write_figure

GAMMA = "vibration.gamma"


def _reference(ds, gammas: np.ndarray) -> np.ndarray | None:
    """Completely inelastic bouncing-ball flight fraction for the sweep's drive (the base
    config's frequency, sampling and smoothing; Gamma from the axis)."""
    from ..config import RunConfig
    from ..observables import bouncing_ball_flight
    from ..drive import drive_from_config

    try:
        base = RunConfig.model_validate_json(ds.attrs["base_config"])
    except Exception:  # noqa: BLE001 - no base config: no reference curve
        return None
    if base.scenario != "vibrated" or base.vibration.trajectory_csv:
        return None
    out = []
    for g in gammas:
        cfg = base.model_copy(deep=True)
        cfg.vibration.gamma = float(g)
        drive = drive_from_config(cfg)
        out.append(bouncing_ball_flight(float(g), drive, cfg.vibration.frequency,
                                        g=cfg.cell.g)["flight_fraction"])
    return np.asarray(out)


def plot_sweep(ds, out_dir: str | Path, stem: str) -> list[Path]:
    """Flight fraction vs Gamma per combination of the other swept keys (+ the completely
    inelastic bouncing ball); without a Gamma axis, each summary vs the first swept key."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    dims = json.loads(ds.attrs.get("swept_keys", "[]")) or list(ds.flight_fraction.dims)
    x = GAMMA if GAMMA in dims else next((d for d in dims if ds[d].dtype.kind in "iuf"), dims[0])
    others = [d for d in dims if d != x]
    var = "flight_fraction"
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    xs = ds[x].values
    combos = list(itertools.product(*(range(ds.sizes[d]) for d in others))) if others else [()]
    styles = itertools.cycle(["o-", "s--", "^-.", "v:", "D-", "x--"])
    for c in combos[:12]:
        sel = {d: i for d, i in zip(others, c)}
        y = ds[var].isel(sel).values
        label = ", ".join(f"{d.split('.')[-1]}={ds[d].values[i]}" for d, i in sel.items()) or var
        ax.plot(xs, y, next(styles), label=label)
    if x == GAMMA:
        gg = np.linspace(float(np.min(xs)), float(np.max(xs)), 25) if len(xs) > 1 else xs
        ref = _reference(ds, gg)
        if ref is not None:
            ax.plot(gg, ref, "k-", lw=1.0, alpha=0.7, label="inelastic bouncing ball")
        ax.set_xlabel(r"$\Gamma$")
    else:
        ax.set_xlabel(x)
    ax.set_ylabel("flight fraction of the cycle")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"sweep: flight fraction vs {'Γ' if x == GAMMA else x}")
    fig.tight_layout()
    path = out_dir / f"{stem}-flight-fraction.png"
    write_figure(fig, path, dpi=130)
    plt.close(fig)
    return [path]
