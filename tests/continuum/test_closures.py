"""Closures against their defining formulas (SPEC §3)."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from granflow.continuum import closures as C
from granflow.continuum.grid import StaggeredGrid
from granflow.continuum.solver import Model, Numerics, pack_params


@pytest.fixture(scope="module")
def par():
    return pack_params(StaggeredGrid(1, 10, 1.0, 1.0), Model(), Numerics())


def test_torquato_is_continuous_at_freezing():
    gf = C.g_at_freezing(0.69)
    below = C.radial_distribution(0.69 - 1e-12, 0.69, 0.82, gf)
    above = C.radial_distribution(0.69, 0.69, 0.82, gf)
    assert above == pytest.approx(below, rel=1e-9)
    assert C.radial_distribution(0.0, 0.69, 0.82, gf) == 1.0


def test_restitution_law():
    assert C.restitution(2.0, 0.7, 1.0, 0.1) == 0.7
    assert C.restitution(1e-10, 0.7, 1.0, 0.1) == pytest.approx(1 - 0.3 * 1e-1, rel=1e-12)
    assert C.restitution(0.5, 0.7, 1.0, 0.1) == pytest.approx(1 - 0.3 * 0.5 ** 0.1)


@settings(max_examples=50, deadline=None)
@given(nu=st.floats(0.01, 0.77), T=st.floats(1e-3, 10.0))
def test_closures_match_formulas(par, nu, T):
    rho = 4 * nu / math.pi
    out = C.closures_numpy(rho, T, par)
    gf = C.g_at_freezing(0.69)
    g = C.radial_distribution(nu, 0.69, 0.82, gf)
    G = nu * g
    e = C.restitution(T, 0.7, 1.0, 0.1)
    chi = nu**2 / (par[C.P_NU0] ** 2 + nu**2)
    chv = nu**2 / (par[C.P_NUV] ** 2 + nu**2)
    assert out["p"][0] == pytest.approx(rho * T * (1 + (1 + e) * G) * chv, rel=1e-10)
    assert out["lam"][0] == pytest.approx(2 * rho * math.sqrt(T / math.pi) * G * chi, rel=1e-10)
    mu = rho * math.sqrt(math.pi * T) / 8 * (1 / G + 2 + (1 + 8 / math.pi) * G) * chi
    kap = rho * math.sqrt(math.pi * T) / 2 * (1 / G + 3 + (9 / 4 + 4 / math.pi) * G) * chi
    assert out["mu"][0] == pytest.approx(mu, rel=1e-10)
    assert out["kappa"][0] == pytest.approx(kap, rel=1e-10)
    gam = 4 * rho * G * T**1.5 * (1 - e * e) / math.sqrt(math.pi)
    assert out["gamma_over_T"][0] * T == pytest.approx(gam, rel=1e-10)
    assert out["p_jam"][0] == 0.0  # below nu_jam


@settings(max_examples=30, deadline=None)
@given(nu=st.floats(0.02, 0.80).filter(lambda v: abs(v - 0.69) > 1e-4 and abs(v - 0.78) > 1e-4),
       T=st.floats(1e-3, 5.0))
def test_sound_speed_is_dp_drho(par, nu, T):
    """c2 is dp/drho at fixed T (away from the kinks of g at nu_f and of p_jam at nu_j)."""
    rho = 4 * nu / math.pi
    h = 1e-6 * rho
    pp = C.closures_numpy(rho + h, T, par)
    pm = C.closures_numpy(rho - h, T, par)
    num = ((pp["p"] + pp["p_jam"]) - (pm["p"] + pm["p_jam"]))[0] / (2 * h)
    assert C.closures_numpy(rho, T, par)["c2"][0] == pytest.approx(num, rel=1e-4)


def test_jam_pressure_diverges_at_nu_c(par):
    p1 = C.jam_pressure(0.81, 0.78, 0.82, 100.0)
    p2 = C.jam_pressure(0.8199, 0.78, 0.82, 100.0)
    assert 0 < p1 < p2 and p2 > 100 * p1 / 10
