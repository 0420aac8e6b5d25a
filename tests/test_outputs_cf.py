"""CF-clean NetCDF outputs (SPEC §10, last paragraph): every ``units`` string is one UDUNITS
reads (checked with cf-units), the values keep granflow's units (g, g D), coordinates carry
no fill value, attribute names no dots, and the IOOS compliance-checker's CF suite passes
(offline) on a continuum run, a fields file and (tests/sweep) a sweep."""

from __future__ import annotations

import json
import math

import cf_units
import h5py
import numpy as np
import pytest
import xarray as xr

from granflow.atomic import CF_CONVENTIONS, write_netcdf
from granflow.config import RunConfig, load_config
from granflow.fields import fields_from_repeats, validate
from granflow.fields.synthetic import freefall_tracks, vibrated_tracks
from granflow.scenarios.runner import run


G = 9.81  # the presets' cell.g [m/s^2]
D_MM = 3.175  # the presets' ball diameter [mm]


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    """A vibrated and a free-fall continuum run and the fields of both synthetic scenarios."""
    d = tmp_path_factory.mktemp("cf")
    paths = {}
    for sc, over in (("vibrated", ["vibration.cycles=1", "grid.nz=40"]),
                     ("freefall", ["freefall.fall_time=0.05", "grid.nz=40"])):
        paths[f"run-{sc}"] = write_netcdf(run(load_config(sc, over), progress=None)[0], d / f"run-{sc}.nc")
    tr, fr, meta = freefall_tracks(n=117, t_before=0.01, t_after=0.03)
    paths["fields-freefall"] = write_netcdf(fields_from_repeats([validate(tr, fr, meta)]), d / "ff.nc")
    tr, fr, meta, _ = vibrated_tracks(n=85, cycles=6)  # 4 transient cycles are dropped
    paths["fields-vibrated"] = write_netcdf(fields_from_repeats([validate(tr, fr, meta)]), d / "vib.nc")
    return paths


KINDS = ["run-vibrated", "run-freefall", "fields-freefall", "fields-vibrated"]


def check_units(ds: xr.Dataset) -> int:
    """Every numeric variable and coordinate has a ``units`` that cf-units parses and that
    is not a mass ("g" reads as gram); ``in_units_of`` is a dimensional unit. Returns the
    number of units checked."""
    kg = cf_units.Unit("kg")
    n = 0
    for name in list(ds.data_vars) + list(ds.coords):
        attrs = ds[name].attrs
        if ds[name].dtype.kind in "OUS":  # labels (strings) carry no unit
            continue
        assert "units" in attrs, name
        u = cf_units.Unit(attrs["units"])  # raises ValueError on a string UDUNITS cannot read
        assert not u.is_unknown() and not u.is_convertible(kg), (name, attrs["units"])
        n += 1
        if "in_units_of" in attrs:
            assert attrs["units"] == "1" and "in units of" in attrs["long_name"], name
            assert not cf_units.Unit(attrs["in_units_of"]).is_dimensionless(), name
    return n


@pytest.mark.parametrize("kind", KINDS)
def test_every_units_string_parses_and_no_gram(outputs, kind):
    ds = xr.load_dataset(outputs[kind], engine="h5netcdf")
    assert check_units(ds) >= 6


def test_values_keep_units_g_and_gD(outputs):
    """The values stay in g and g D; the strings say so and give the SI size of the unit."""
    ds = xr.load_dataset(outputs["run-vibrated"], engine="h5netcdf")
    for name in ("a_b", "a_b_cm", "force_bottom", "force_top", "g_eff", "a_plate"):
        a = ds[name].attrs
        assert a["units"] == "1" and "in units of g" in a["long_name"], name
        assert cf_units.Unit(a["in_units_of"]).convert(1.0, cf_units.Unit("m s-2")) == pytest.approx(G)
    t = ds["T"].attrs
    assert t["units"] == "1" and "in units of g D" in t["long_name"]
    # 1 g D = 9.81 m/s^2 * 3.175 mm = 0.03114675 m^2/s^2
    assert cf_units.Unit(t["in_units_of"]).convert(1.0, cf_units.Unit("m2 s-2")) == pytest.approx(0.03114675)
    # free fall: gravity points at the lid before the flip and down after it, 1 g (not 9.81)
    ff = xr.load_dataset(outputs["run-freefall"], engine="h5netcdf")
    assert ff.g_eff.values[0] == pytest.approx(1.0) and ff.g_eff.values[-1] == pytest.approx(-1.0)
    fd = xr.load_dataset(outputs["fields-freefall"], engine="h5netcdf")
    assert fd.a_b_cm.attrs["units"] == "1" and "in units of g" in fd.a_b_cm.attrs["long_name"]
    assert np.nanmin(fd.a_b_cm.values) == pytest.approx(-1.0, abs=1e-6)  # held: -1 g


@pytest.mark.parametrize("kind", KINDS)
def test_coordinates_without_fill_value_z_up_no_dotted_attributes(outputs, kind):
    with h5py.File(outputs[kind], "r") as f:
        for c in ("time", "z"):
            assert "_FillValue" not in f[c].attrs, c
        assert f["z"].attrs["positive"] in (b"up", "up")
    ds = xr.load_dataset(outputs[kind], engine="h5netcdf")
    assert ds.attrs["Conventions"] == CF_CONVENTIONS
    names = list(ds.attrs) + [a for v in list(ds.variables) for a in ds[v].attrs]
    assert names and not [n for n in names if "." in n]


def test_config_attributes_and_config_json(outputs):
    ds = xr.load_dataset(outputs["run-vibrated"], engine="h5netcdf")
    assert ds.attrs["config__vibration__cycles"] == 1 and ds.attrs["config__grid__nz"] == 40
    assert ds.attrs["config__bc"] == ds.attrs["bc"]
    cfg = RunConfig.model_validate_json(ds.attrs["config_json"])
    assert cfg.vibration.cycles == 1 and cfg.grid.nz == 40
    json.loads(ds.attrs["config_json"], parse_constant=lambda c: pytest.fail(c))


@pytest.mark.parametrize("kind", KINDS)
def test_compliance_checker_cf_suite(outputs, kind, cf_check):
    assert cf_check(outputs[kind]) == []


def test_checker_catches_what_was_fixed(tmp_path, cf_check):
    """The check can fail: the old unit strings, a dotted attribute and a coordinate fill
    value are each reported."""
    ds = xr.Dataset({"a_b": ("time", np.zeros(3), {"units": "g", "long_name": "a_b"}),
                     "T": (("time", "z"), np.ones((3, 2)), {"units": "g*D", "long_name": "T"})},
                    coords={"time": ("time", [0.0, 1.0, 2.0], {"units": "s"}),
                            "z": ("z", [0.5, 1.5], {"units": "mm", "axis": "Z"})},
                    attrs={"Conventions": CF_CONVENTIONS, "title": "t", "history": "h",
                           "config.grid.nz": 40})
    p = tmp_path / "bad.nc"
    ds.to_netcdf(p, engine="h5netcdf")  # not write_netcdf: xarray's default fill values
    text = "\n".join(m[2] for m in cf_check(p))
    assert 'units for T, "g*D" are not recognized' in text
    assert "config.grid.nz" in text and "_FillValue" in text and "positive" in text
    # "g" parses (as gram): only the unit test above catches it
    with pytest.raises(AssertionError):
        check_units(ds)
    assert math.isclose(cf_units.Unit("g").convert(1, "kg"), 1e-3)


def test_checker_is_offline(tmp_path, cf_messages):
    """A file naming a standard-name table the checker has not packaged makes it try the
    network: the guard turns that into a failure, so the checks above ran on the packaged
    table, offline."""
    ds = xr.Dataset({"a": ("x", np.zeros(2), {"units": "K", "standard_name": "air_temperature"})},
                    attrs={"Conventions": CF_CONVENTIONS, "standard_name_vocabulary": "CF Standard Name Table v12"})
    ds.to_netcdf(tmp_path / "a.nc", engine="h5netcdf")
    with pytest.raises(AssertionError, match="standard name table"):
        cf_messages(tmp_path / "a.nc")
