"""The NetCDF output schema of SPEC §10."""
import numpy as np
import pytest
import xarray as xr

from granflow.atomic import write_netcdf

REQUIRED = {"nu": ("time", "z"), "w": ("time", "z"), "T": ("time", "z"), "a_b": ("time",),
            "a_b_cm": ("time",), "flux": ("time",), "force_bottom": ("time",),
            "force_top": ("time",), "contact_bottom": ("time",), "contact_top": ("time",),
            "mass": ("time",)}
# values in g (accelerations, forces per unit mass) and g D (T) have units "1" and say so in
# their long_name (CF: UDUNITS reads "g" as gram); docs/outputs.md
UNITS = {"time": "s", "z": "mm", "w": "mm/s", "a_b": "1", "a_b_cm": "1", "flux": "1/s",
         "force_bottom": "1", "force_top": "1", "z_plate": "mm", "nu": "1", "T": "1"}
IN_UNITS_OF_G = ("a_b", "a_b_cm", "force_bottom", "force_top")


@pytest.mark.parametrize("sc", ["freefall", "vibrated"])
def test_schema_roundtrip(runs, sc, tmp_path):
    ds = runs[sc, "new"]
    p = write_netcdf(ds, tmp_path / "run.nc")
    back = xr.load_dataset(p, engine="h5netcdf")
    for name, dims in REQUIRED.items():
        assert back[name].dims == dims
    for name in list(back.data_vars) + list(back.coords):
        assert "units" in back[name].attrs, name
    for name, u in UNITS.items():
        if name in back:
            assert back[name].attrs["units"] == u
    for name in IN_UNITS_OF_G:
        assert back[name].attrs["long_name"].endswith("in units of g (the gravitational acceleration)")
        assert back[name].attrs["in_units_of"] == "9.81 m s-2"
    assert back["T"].attrs["long_name"].endswith("in units of g D")
    assert back.attrs["frame"] == ("lab" if sc == "freefall" else "boundary")
    for key in ("scenario", "bc", "N", "grid", "e0", "granflow_version", "steps",
                "solver_wall_seconds"):
        assert key in back.attrs
    assert back.attrs["steps"] > 0 and back.attrs["solver_wall_seconds"] > 0
    if sc == "vibrated":
        assert "phase" in back.coords and "z_plate" in back
        assert back.attrs["gamma"] == 3.0 and back.attrs["frequency"] == 10.0
        assert 0 <= float(back.phase.min()) and float(back.phase.max()) < 1
    else:
        assert float(back.time.values[0]) < 0 < float(back.time.values[-1])  # t = 0 at the flip
    assert not list(tmp_path.glob(".*tmp"))  # no temporary file left


def test_freefall_flux_counts_all_balls(runs):
    ds = runs["freefall", "new"]
    t = ds.time.values
    after = t >= 0
    n = np.trapezoid(ds.flux.values[after], t[after])
    assert n == pytest.approx(85, rel=0.01)
