"""The config -> continuum solver builder (scenarios.builder)."""
import pytest

from granflow.config import ConfigError, load_config
from granflow.continuum import closures as C
from granflow.continuum.walls import CavitationWall, NoPenetrationWall
from granflow.scenarios.builder import build_solver, grid_of, model_of, numerics_of, walls_of


def test_builder_maps_sections_to_internal_units():
    cfg = load_config("vibrated", ["bc=old", "grid.nz=81", "solver.dt_max=1e-4",
                                   "material.jam_nu=0.79", "material.jam_stiffness=200"])
    g = grid_of(cfg)
    assert (g.nx, g.nz, g.width, g.height) == (5, 81, cfg.cell.width, cfg.cell.height)
    m = model_of(cfg)
    assert (m.nu_jam, m.K_jam, m.e0, m.wall.e_w) == (0.79, 200.0, 0.7, 0.5)
    assert numerics_of(cfg).dt_max == pytest.approx(1e-4 / cfg.cell.t0)
    bottom, top = walls_of(cfg)
    assert isinstance(bottom, NoPenetrationWall) and isinstance(top, NoPenetrationWall)
    s = build_solver(cfg)
    assert (s.par[C.P_NUJ], s.par[C.P_KJ]) == (0.79, 200.0)
    assert isinstance(walls_of(load_config("vibrated", ["bc=new"]))[0], CavitationWall)


def test_jam_parameters_live_in_material():
    with pytest.raises(ConfigError):
        load_config("vibrated", ["solver.jam_nu=0.79"])
