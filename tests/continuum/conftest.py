import numpy as np
import pytest

from granflow.continuum.grid import StaggeredGrid, State
from granflow.continuum.solver import ContinuumSolver, Model, Numerics
from granflow.continuum.walls import CavitationWall, JenkinsWall, NoPenetrationWall, normal_condition


def make_solver(nx=1, nz=81, height=20.0, bc="new", elastic=False, dt_max=0.011, **model_kw):
    grid = StaggeredGrid(nx, nz, 17.5, height)
    wall = JenkinsWall(e_w=1.0) if elastic else JenkinsWall()
    model = Model(e0=1.0 if elastic else 0.7, wall=wall, **model_kw)
    cond = normal_condition(bc)
    return ContinuumSolver(grid, model, Numerics(dt_max=dt_max), cond, cond)


@pytest.fixture
def solver_factory():
    return make_solver


def layer(solver, mass=85 / 17.5, nu=0.6, T=0.5, bottom=True):
    return State.uniform_layer(solver.grid, mass, nu_layer=nu, T=T, bottom=bottom)
