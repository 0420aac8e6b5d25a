"""The figures of ``granflow plot``: which figures each kind of run gets, and that the
artists a reader needs are there (legend entries, axis limits that fit the data shown, the
a_b pull readable beside the impulses, no free-fall line on vibrated plots, no margin)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from granflow.analysis import summarize
from granflow.config import load_config
from granflow.fields import fields_from_repeats, validate
from granflow.fields.synthetic import freefall_tracks, vibrated_tracks
from granflow.plotting import (ab_figure_run, flux_figure_run, number_below, plot_run, pyplot,
                               robust_limits, spacetime_figure_run)
from granflow.scenarios.runner import run

plt = pyplot()


@pytest.fixture(scope="module")
def datasets():
    out = {"vibrated-old": run(load_config("vibrated", ["vibration.cycles=2", "grid.nz=40", "bc=old"]),
                               progress=None)[0],
           "freefall-old": run(load_config("freefall", ["freefall.fall_time=0.05", "grid.nz=40", "bc=old"]),
                               progress=None)[0]}
    tr, fr, meta = freefall_tracks(n=117, t_before=0.01, t_after=0.03)
    out["freefall-particles"] = fields_from_repeats([validate(tr, fr, meta)])
    tr, fr, meta, _ = vibrated_tracks(n=85, cycles=6)  # the transient rule drops 4
    out["vibrated-particles"] = fields_from_repeats([validate(tr, fr, meta)])
    return out


def legend_texts(ax) -> list[str]:
    leg = ax.get_legend()
    return [t.get_text() for t in leg.get_texts()] if leg is not None else []


@pytest.mark.parametrize("kind", ["vibrated-old", "freefall-old", "freefall-particles", "vibrated-particles"])
def test_three_figures_per_run(datasets, kind, tmp_path):
    paths = plot_run(datasets[kind], tmp_path, stem="x", summary=summarize(datasets[kind]))
    assert [p.name for p in paths] == ["x-spacetime.png", "x-a_b.png", "x-flux.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)


def test_ab_axis_shows_the_pull_and_marks_the_impulses(datasets):
    ds = datasets["vibrated-old"]
    fig = ab_figure_run(ds, summarize(ds))
    full, ax = fig.axes
    lo, hi = ax.get_ylim()
    from granflow.plotting import cycle_series

    _, y = cycle_series(ds, "a_b")
    assert np.nanmax(y) > 5.0 and np.nanmin(y) < -0.05  # impacts of several g, a pull (old wall)
    assert lo < np.nanmin(y) < 0.0  # the pull is on the axis ...
    assert hi < 0.5 * np.nanmax(y)  # ... and the impacts do not set it
    assert (hi - lo) < 8 * abs(np.nanmin(y)) + 3.5  # a pull of 0.1 g is >= 1 % of the height
    assert full.get_ylim()[1] >= np.nanmax(y)  # the full-range strip shows the peak
    texts = legend_texts(ax)
    assert any(t.startswith("off the axis: up to +") for t in texts)
    assert any(t.startswith("$a_b$ = 0") for t in texts)
    assert any(t.startswith("minimum on this axis: -0.") for t in texts)
    # the old wall never releases: no flight, so no take-off / landing lines
    assert math.isnan(summarize(ds)["takeoff_phase"])
    assert "take-off / landing" not in texts
    assert ax.get_xlim() == (0.0, 1.0)
    plt.close(fig)


def test_nan_takeoff_draws_no_event_line(datasets):
    ds = datasets["vibrated-old"]
    fig = ab_figure_run(ds, {"takeoff_phase": math.nan, "landing_phase": math.nan})
    ax = fig.axes[1]
    assert "take-off / landing" not in legend_texts(ax)
    vertical = [ln for ln in ax.lines if len(set(np.atleast_1d(ln.get_xdata()))) == 1 and len(ln.get_xdata()) == 2]
    assert vertical == []
    plt.close(fig)


def test_every_labelled_line_is_in_the_legend(datasets):
    for kind, ds in datasets.items():
        for fig in (spacetime_figure_run(ds, flux_height=3.175), ab_figure_run(ds, summarize(ds)),
                    flux_figure_run(ds, summarize(ds), height_mm=3.175)):
            for ax in fig.axes:
                if ax.get_label() == "<colorbar>" or ax.get_title(loc="left") == "full range":
                    continue
                labels = {ln.get_label() for ln in ax.lines if not ln.get_label().startswith("_")}
                assert labels <= set(legend_texts(ax)), (kind, labels)
                # an unlabelled line is only the second line of a labelled pair (landing)
                unlabelled = [ln for ln in ax.lines if ln.get_label().startswith("_")]
                assert len(unlabelled) <= 1, (kind, [ln.get_label() for ln in ax.lines])
            plt.close(fig)


def test_spacetime_lines_in_the_legend_and_no_freefall_line_on_vibrated(datasets):
    fig = spacetime_figure_run(datasets["freefall-particles"])
    assert {"lid", "flux line"} <= set(legend_texts(fig.axes[0]))
    plt.close(fig)
    ds = datasets["vibrated-particles"]
    assert "flux_line_z" in ds.attrs  # the fields file carries the free-fall line's height ...
    fig = spacetime_figure_run(ds, flux_height=3.175)
    texts = legend_texts(fig.axes[0])
    assert "flux line" not in texts  # ... which is not drawn on a vibrated plot
    assert "plate" in texts and "flux line (3.17 mm above the plate)" in texts
    ys = [ln.get_ydata()[0] for ln in fig.axes[0].lines]
    assert not any(y == pytest.approx(ds.attrs["flux_line_z"]) for y in ys)
    plt.close(fig)


def test_spacetime_figures_have_no_wide_margin(datasets):
    for kind in ("vibrated-old", "vibrated-particles", "freefall-old"):
        fig = spacetime_figure_run(datasets[kind], flux_height=3.175)
        fig.canvas.draw()
        r = fig.canvas.get_renderer()
        boxes = [ax.get_tightbbox(r) for ax in fig.axes]
        w = fig.bbox.width
        x0, x1 = min(b.x0 for b in boxes), max(b.x1 for b in boxes)
        assert x0 < 0.04 * w and x1 > 0.96 * w, (kind, x0 / w, x1 / w)
        if kind == "freefall-old":  # the time axis is the data's
            t = datasets[kind].time.values
            assert fig.axes[0].get_xlim() == pytest.approx((t[0], t[-1]))
        plt.close(fig)


def test_freefall_flux_axes_fit_the_window_shown(datasets):
    ds = datasets["freefall-old"]
    t, j = ds.time.values, ds.flux.values
    shown = t >= -0.01
    assert j[~shown].min() < j[shown].min() - 100  # outside the window the flux goes further down
    fig = flux_figure_run(ds, summarize(ds))
    ax = fig.axes[0]
    lo, hi = ax.get_ylim()
    span = j[shown].max() - j[shown].min()
    assert lo >= j[shown].min() - 0.1 * span and hi <= j[shown].max() + 0.1 * span
    assert ax.get_xlim() == pytest.approx((-0.01, t[-1]))
    assert any(s.startswith("t50: ") for s in legend_texts(ax))
    plt.close(fig)


def test_vibrated_flux_figure(datasets):
    ds = datasets["vibrated-old"]
    fig = flux_figure_run(ds, summarize(ds), height_mm=3.175)
    ax, ax2 = fig.axes
    assert ax2.get_xlim() == (0.0, 1.0) and ax2.get_ylim()[0] == 0.0
    assert "balls below the line" in legend_texts(ax2)
    plt.close(fig)


def test_number_below_a_uniform_layer():
    """nu = 0.5 from the plate to 10 mm, D = 2 mm, width 20 mm: below 4 mm there are
    0.5 * 4 * 20 / (pi * 2^2 / 4) = 12.732 balls; below 15 mm, 0.5 * 10 * 20 / pi = 31.831."""
    z = np.arange(0.25, 20.0, 0.5)
    nu = np.where(z < 10.0, 0.5, 0.0)[None, :].repeat(3, axis=0)
    ds = xr.Dataset({"nu": (("time", "z"), nu)}, coords={"time": [0.0, 0.1, 0.2], "z": z},
                    attrs={"diameter_mm": 2.0, "cell_width_mm": 20.0})
    np.testing.assert_allclose(number_below(ds, 4.0), 40.0 / math.pi, rtol=1e-12)
    np.testing.assert_allclose(number_below(ds, 15.0), 100.0 / math.pi, rtol=1e-12)
    np.testing.assert_allclose(number_below(ds, 4.1), 0.5 * 4.1 * 20 / math.pi, rtol=1e-12)  # partial cell


def test_robust_limits_leave_out_an_impulse():
    y = np.zeros(200)
    y[50:80] = -0.4  # a pull
    y[120:160] = 1.2  # resting on the wall
    y[10:12] = 25.0  # an impact
    lo, hi = robust_limits(y)
    # range [-0.4, 1.2] padded by 8 % of 1.6 = 0.128; the impact is left out
    assert (lo, hi) == pytest.approx((-0.528, 1.328))
    assert robust_limits(np.zeros(5)) == pytest.approx((-0.25 - 0.1, 1.0 + 0.1))
