"""The sweep figure shows the sweep's numbers (issue 13: 'a PNG larger than 10 kB' could
not fail on wrong content): the plotted curve is the combined file's flight fraction over
Gamma, and the reference is the inelastic bouncing ball of the same drive."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

import granflow.plotting as plotting
from granflow.observables import bouncing_ball_flight

from test_run import small  # noqa: F401 - the module-scoped two-point sweep


def test_sweep_figure_plots_the_combined_numbers(small, tmp_path, monkeypatch):  # noqa: F811
    _, _, path, _, _ = small
    figs = []
    real = plotting.write_figure

    def capture(fig, p, **kw):
        figs.append(fig)
        return real(fig, p, **kw)

    monkeypatch.setattr(plotting, "write_figure", capture)
    pngs = plotting.plot_file(path, tmp_path)
    assert len(pngs) == 1 and len(figs) == 1
    ax = figs[0].axes[0]
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        gam = ds["vibration.gamma"].values
        ff = ds.flight_fraction.isel(bc=0).values if "bc" in ds.flight_fraction.dims else ds.flight_fraction.values
    data, ref = ax.lines[0], ax.lines[-1]
    assert np.allclose(data.get_xdata(), gam) and np.allclose(data.get_ydata(), ff, equal_nan=True)
    assert ref.get_label() == "inelastic bouncing ball"
    g = ref.get_xdata()
    assert g[0] == pytest.approx(gam.min()) and g[-1] == pytest.approx(gam.max())
    k = len(g) // 2
    assert ref.get_ydata()[k] == pytest.approx(bouncing_ball_flight(float(g[k]))["flight_fraction"], abs=0.02)
    assert ax.get_xlabel() == r"$\Gamma$" and ax.get_ylabel() == "flight fraction of the cycle"
