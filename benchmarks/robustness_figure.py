"""Robustness sweep (examples/robustness.toml): the check and the figure.

Reads every point file of a finished `granflow sweep examples/robustness.toml --out DIR`,
prints whether every point finished, the largest nu, the safety-net totals and budget
warnings, and draws take-off and landing phase over (Gamma, N), one column per frequency,
rows: new wall take-off, new landing, old take-off, old landing (DIR/robustness.png).
A period-k point (k >= 2) shows each cycle of its period, "a/b" ("-" for a cycle in which no
flight takes off), coloured by their mean; a blank cell has no flight event in its period; a
cross marks a point that failed (its error is printed), a question mark one not run (a sweep
stopped before its end).

    .venv/bin/python benchmarks/robustness_figure.py DIR
"""

from __future__ import annotations

import argparse
import json
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from granflow.atomic import write_figure  # noqa: E402

warnings.filterwarnings("ignore", "Mean of empty slice")  # a cycle without flight: NaN
MOVING = ("cap", "negative_density", "T_rhs_clip", "T_floor")


def copy_spread(takeoff: np.ndarray, landing: np.ndarray, k: int) -> tuple[float, float]:
    """Largest spread (max - min) of the take-off and of the landing phase [cycle] over the
    last three copies of a period-k state, each cycle of the period with its own copies."""
    out = []
    for arr in (takeoff, landing):
        n, m = len(arr), 0.0
        for j in range(k):
            v = arr[max(n - 3 * k, 0) + j:n:k]
            v = v[np.isfinite(v)]
            if v.size > 1:
                m = max(m, float(v.max() - v.min()))
        out.append(m)
    return out[0], out[1]


def collect(d: Path) -> list[dict]:
    rows = []
    index = json.loads((d / "index.json").read_text())
    for p in index["points"]:
        row = {"status": p["status"], "error": p.get("error"), **p["values"]}
        if p["status"] == "done":
            with xr.open_dataset(d / p["file"]) as ds:
                a = ds.attrs
                per = max(int(a.get("period_cycles", 1)), 1)
                row.update(N=int(a["N"]), gamma=float(a["gamma"]), f=float(a["frequency"]), bc=a["bc"],
                           nu_max=float(a["nu_max"]), limiter_nu=float(a["limiter_nu_max"]),
                           moving=sum(int(a[f"{k}_total"]) for k in MOVING),
                           limiter_dense=int(a["limiter_dense_total"]),
                           warnings=a.get("net_warnings", ""), cycles=int(a.get("cycles_used", 0)),
                           period=int(a.get("period_cycles", 0)),
                           extended=int(a.get("converging_from_cycle", 0)),
                           measure=str(a.get("periodic_measure", "nu")),
                           nu_change=float(a.get("periodicity_change_nu", np.nan)),
                           takeoff_k=np.atleast_1d(a.get("period_takeoff_phase",
                                                         ds.takeoff_phase.values[-per:])).copy(),
                           landing_k=np.atleast_1d(a.get("period_landing_phase",
                                                         ds.landing_phase.values[-per:])).copy())
                row["spread"] = copy_spread(ds.takeoff_phase.values, ds.landing_phase.values, per)
                row["takeoff"] = float(np.nanmean(row["takeoff_k"])) if np.isfinite(row["takeoff_k"]).any() else np.nan
                row["landing"] = float(np.nanmean(row["landing_k"])) if np.isfinite(row["landing_k"]).any() else np.nan
        else:
            v = p["values"]
            row.update(N=int(v["cell.n_balls"]), gamma=float(v["vibration.gamma"]),
                       f=float(v["vibration.frequency"]), bc=v.get("bc"))
        rows.append(row)
    fixed = {r["bc"] for r in rows if r["status"] == "done"}
    for r in rows:  # a sweep with a fixed top-level bc: the one its finished points have
        if r["bc"] is None and len(fixed) == 1:
            r["bc"] = next(iter(fixed))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir", type=Path)
    args = ap.parse_args()
    rows = collect(args.dir)
    done = [r for r in rows if r["status"] == "done"]
    print(f"{len(done)} of {len(rows)} points finished")
    for r in rows:
        if r["status"] != "done":
            print(f"  {r['status']}: (N={r['N']}, G={r['gamma']:g}, f={r['f']:g}, {r['bc']}): "
                  f"{r['error'] or ''}")
    print(f"largest nu: {max(r['nu_max'] for r in done):.4f} (nu_c = 0.82)")
    print(f"activations of the nets that move matter ({', '.join(MOVING)}): "
          f"{sum(r['moving'] for r in done)}")
    print(f"budget warnings: {sum(1 for r in done if r['warnings'])}")
    ld = [r for r in done if r["limiter_dense"]]
    print(f"positivity limiter at nu >= 0.01: {len(ld)} points, densest cell "
          f"{max(r['limiter_nu'] for r in done):.3f}"
          + "".join(f"; (N={r['N']}, G={r['gamma']:g}, f={r['f']:g}, {r['bc']}): {r['limiter_dense']} "
                    f"activations, densest {r['limiter_nu']:.3f}" for r in ld))
    bym = [r for r in done if r["measure"] == "mass"]
    print(f"periodic by the mass measure (the nu change stayed above tolerance): {len(bym)} points "
          + ", ".join(f"(N={r['N']}, G={r['gamma']:g}, f={r['f']:g}, {r['bc']}: nu change "
                      f"{100 * r['nu_change']:.2f} %)" for r in bym))
    for meas in ("nu", "mass"):
        rs = [r for r in done if r["measure"] == meas]
        if rs:
            w = max(rs, key=lambda r: r["spread"][1])
            print(f"phase spread over the last three copies of the period, {meas} measure "
                  f"({len(rs)} points): take-off <= {max(r['spread'][0] for r in rs):.4f}, "
                  f"landing <= {max(r['spread'][1] for r in rs):.4f} cycle (largest: N={w['N']}, "
                  f"G={w['gamma']:g}, f={w['f']:g}, {w['bc']}, period {w['period']})")
    periods = sorted({r["period"] for r in done})
    print(f"cycles used: {min(r['cycles'] for r in done)}-{max(r['cycles'] for r in done)}; periods: "
          + ", ".join(f"{k}: {sum(1 for r in done if r['period'] == k)} points" for k in periods))
    for k in periods:
        if k >= 2:
            print(f"  period {k}: " + ", ".join(f"(N={r['N']}, G={r['gamma']:g}, f={r['f']:g}, {r['bc']})"
                                               for r in done if r["period"] == k))
    ext = [r for r in done if r["extended"]]
    print(f"extended past vibration.patience_cycles while converging: {len(ext)} points "
          + ", ".join(f"(N={r['N']}, G={r['gamma']:g}, f={r['f']:g}, {r['bc']}: from cycle "
                      f"{r['extended']}, period {r['period']} after {r['cycles']})" for r in ext))
    nof = [r for r in done if not (np.isfinite(r["takeoff"]) and np.isfinite(r["landing"]))]
    print(f"no flight event in the reported period: {len(nof)} points "
          + ", ".join(f"(N={r['N']}, G={r['gamma']:g}, f={r['f']:g}, {r['bc']})" for r in nof))

    Ns = sorted({r["N"] for r in done})
    Gs = sorted({r["gamma"] for r in done})
    fs = sorted({r["f"] for r in done})
    bcs = [b for b in ("new", "old") if any(r["bc"] == b for r in rows)]
    panels = [(bc, key) for bc in bcs for key in ("takeoff", "landing")]
    fig, axes = plt.subplots(len(panels), len(fs), figsize=(3.2 * len(fs), 2.5 * len(panels)),
                             squeeze=False, constrained_layout=True)
    for row, (bc, key) in enumerate(panels):
        for col, f in enumerate(fs):
            grid = np.full((len(Ns), len(Gs)), np.nan)
            label = {}
            for r in rows:
                if r["bc"] != bc or r["f"] != f or r["N"] not in Ns or r["gamma"] not in Gs:
                    continue
                ij = (Ns.index(r["N"]), Gs.index(r["gamma"]))
                if r["status"] != "done":  # failed: a cross; not run (yet): a question mark
                    label[ij] = "×" if r["status"] == "failed" else "?"
                    continue
                grid[ij] = r[key]
                vals = r[f"{key}_k"]
                if np.isfinite(vals).any():
                    label[ij] = "/".join("-" if not np.isfinite(x) else f"{x:.2f}" for x in vals)
            ax = axes[row, col]
            im = ax.imshow(grid, origin="lower", vmin=0, vmax=1, cmap="viridis", aspect="auto")
            for (i, j), text in label.items():
                dark = np.isfinite(grid[i, j]) and grid[i, j] < 0.5
                ax.text(j, i, text, ha="center", va="center", fontsize=7 if "/" not in text else 5,
                        color="w" if dark else "k")
            ax.set_xticks(range(len(Gs)), [f"{g:g}" for g in Gs])
            ax.set_yticks(range(len(Ns)), [str(n) for n in Ns])
            ax.set_title(f"{bc} wall, {key}, f = {f:g} Hz", fontsize=9)
            if row == len(panels) - 1:
                ax.set_xlabel("Γ")
            if col == 0:
                ax.set_ylabel("N")
    fig.colorbar(im, ax=axes, shrink=0.6, label="phase [cycle]")
    out = write_figure(fig, args.dir / "robustness.png", dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
