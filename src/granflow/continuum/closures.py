"""Kinetic-theory closures for inelastic disks (SPEC §3), as small numba functions.

Internal units: particle diameter sigma = 1, mass m = 1, g = 1. ``rho`` is the mass
density (number density, since m = 1), ``nu = pi rho / 4`` the area fraction, ``T`` the
granular temperature per component [g sigma].

Dense limit (SPEC §3, a model decision, see docs/continuum.md): the kinetic pressure is
complemented by a *jammed-state* pressure ``p_jam = K (nu - nu_j)^2 / (nu_c - nu)`` for
``nu > nu_j``: it carries the weight of a packed, cold layer (where kinetic theory has no
state) and diverges at nu_c, so nu stays below nu_c without a temperature floor. It does
no work on the granular temperature (it models enduring elastic contacts). No closure is
clamped: g, p_jam and c2 are evaluated at the cell's own nu, which the kernels keep below
nu_c (the dense cap of the mass update is the safety net behind the diverging p_jam).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

PI = math.pi
SQRT_PI = math.sqrt(math.pi)

# Parameter vector layout shared by the kernels (see ``pack_params``).
P_DX, P_DZ, P_E0, P_T0, P_EX, P_NU0, P_NUF, P_NUC, P_GF = 0, 1, 2, 3, 4, 5, 6, 7, 8
P_EW, P_MUW, P_CW, P_NUJ, P_KJ, P_NUMAX, P_TFLOOR, P_RHOFLOOR = 9, 10, 11, 12, 13, 14, 15, 16
P_NUV, P_CFL = 17, 18
# x boundary: -1 periodic; else side walls at x = 0 and x = width with this normal mode
# (kernels.WALL_NO_PENETRATION = 0 / WALL_CAVITATION = 1)
P_XWALL = 19
# density face limiter (kernels.LIM_*), donor value at wall-adjacent faces (1) or mean (0)
P_RLIM, P_WALLUP = 20, 21
# x stepping: 1 = x-pressure, x-viscous stress and x-conduction implicit (a tridiagonal
# per row after the column solves), 0 = explicit with the x-acoustic / x-diffusive limits
P_XIMP = 22
# 1: the viscous stress is bounded by the pressure (Model.stress_bound, kernels.STRESS_BOUND)
P_SBOUND = 23
N_PARAMS = 24

# fast-math without 'nnan'/'ninf', so NaN checks survive
FASTMATH = {"contract", "arcp", "reassoc", "nsz", "afn"}


@njit(cache=True, inline="always", fastmath=FASTMATH)
def radial_distribution(nu, nu_f, nu_c, g_f):
    """Torquato (1995) contact value g(nu) for disks; g_f = g at nu_f (continuity)."""
    if nu < nu_f:
        return (1.0 - 7.0 * nu / 16.0) / ((1.0 - nu) * (1.0 - nu))
    return g_f * (nu_c - nu_f) / (nu_c - nu)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def radial_distribution_slope(nu, nu_f, nu_c, g_f):
    """d g / d nu of the Torquato form."""
    if nu < nu_f:
        a = 1.0 - nu
        return -7.0 / 16.0 / (a * a) + 2.0 * (1.0 - 7.0 * nu / 16.0) / (a * a * a)
    d = nu_c - nu
    return g_f * (nu_c - nu_f) / (d * d)


def g_at_freezing(nu_f: float) -> float:
    """g(nu_f) from the low-density branch (makes g continuous)."""
    return (1.0 - 7.0 * nu_f / 16.0) / (1.0 - nu_f) ** 2


@njit(cache=True, inline="always", fastmath=FASTMATH)
def restitution(T, e0, T0, ex):
    """e(T) = 1 - (1 - e0)(T/T0)^ex below T0, e0 above (collisions elastic as T -> 0)."""
    if T >= T0:
        return e0
    return 1.0 - (1.0 - e0) * (T / T0) ** ex


@njit(cache=True, inline="always", fastmath=FASTMATH)
def cutoff(nu, nu0):
    """Low-density transport cutoff chi = nu^2 / (nu0^2 + nu^2)."""
    return nu * nu / (nu0 * nu0 + nu * nu)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def jam_pressure(nu, nu_j, nu_c, K):
    """Jammed-state pressure K (nu-nu_j)^2/(nu_c-nu) above nu_j [m g / sigma]."""
    if nu <= nu_j:
        return 0.0
    x = nu - nu_j
    return K * x * x / (nu_c - nu)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def jam_pressure_slope(nu, nu_j, nu_c, K):
    """d p_jam / d nu."""
    if nu <= nu_j:
        return 0.0
    x = nu - nu_j
    d = nu_c - nu
    return K * (2.0 * x * d + x * x) / (d * d)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def closures_of_cell(rho, T, par):
    """All closures of one cell: (p_kin, p_jam, c2, lambda, mu, kappa, gamma/T, e);
    c2 = dp/drho at fixed T. Inlined into the kernels' cell loops (no call, no buffer)."""
    nu_f, nu_c, g_f = par[P_NUF], par[P_NUC], par[P_GF]
    # no clamp: the caller guarantees 0 <= nu < nu_c (closure_fields turns nu >= nu_c into
    # an error; empty cells, rho < rho_floor, never get here), so g, p_jam and c2 diverge
    # as nu -> nu_c and resist the flux that would overfill a cell
    nu = 0.25 * PI * rho
    g = radial_distribution(nu, nu_f, nu_c, g_f)
    gp = radial_distribution_slope(nu, nu_f, nu_c, g_f)
    G = nu * g
    e = restitution(T, par[P_E0], par[P_T0], par[P_EX])
    sT = math.sqrt(T)
    # vacuum cutoff of the pressure (Knudsen regime, nu << nu0): p -> p nu^2/(nu_v^2+nu^2)
    chv = cutoff(nu, par[P_NUV])
    p = rho * T * (1.0 + (1.0 + e) * G) * chv
    pj = jam_pressure(nu, par[P_NUJ], nu_c, par[P_KJ])
    nv2 = par[P_NUV] * par[P_NUV]
    dchv = 2.0 * nu * nv2 / ((nv2 + nu * nu) * (nv2 + nu * nu)) * 0.25 * PI  # d chi_v / d rho
    c2 = T * (1.0 + (1.0 + e) * (2.0 * nu * g + nu * nu * gp)) * chv \
        + rho * T * (1.0 + (1.0 + e) * G) * dchv \
        + 0.25 * PI * jam_pressure_slope(nu, par[P_NUJ], nu_c, par[P_KJ])
    chi = cutoff(nu, par[P_NU0])
    # rho / G = (4/pi) / g, finite as rho -> 0
    rho_over_G = 4.0 / (PI * g)
    lam = 2.0 * rho * sT / SQRT_PI * G * chi
    mu = SQRT_PI * sT / 8.0 * (rho_over_G + 2.0 * rho + (1.0 + 8.0 / PI) * rho * G) * chi
    kap = SQRT_PI * sT / 2.0 * (rho_over_G + 3.0 * rho + (2.25 + 4.0 / PI) * rho * G) * chi
    gam_over_T = 4.0 * rho * G * sT * (1.0 - e * e) / SQRT_PI
    return p, pj, c2, lam, mu, kap, gam_over_T, e


@njit(cache=True, fastmath=FASTMATH)
def cell_closures(rho, T, par, out):
    """All closures of one cell into ``out`` (length 8), as ``closures_of_cell``.

    out = [p_kin, p_jam, c2, lambda, mu, kappa, gamma/T, e]; c2 = dp/drho at fixed T.
    """
    p, pj, c2, lam, mu, kap, gam_over_T, e = closures_of_cell(rho, T, par)
    out[0] = p
    out[1] = pj
    out[2] = c2
    out[3] = lam
    out[4] = mu
    out[5] = kap
    out[6] = gam_over_T
    out[7] = e


def closures_numpy(rho: np.ndarray, T: np.ndarray, par: np.ndarray) -> dict[str, np.ndarray]:
    """Vectorised convenience wrapper (tests, diagnostics): closures of arrays of cells.
    A density at or above nu_c (no state of the model) is a ValueError."""
    rho = np.atleast_1d(np.asarray(rho, float))
    if (0.25 * PI * rho >= par[P_NUC]).any():
        raise ValueError(f"nu = {0.25 * PI * rho.max():.6g} >= nu_c = {par[P_NUC]}: no state of the model")
    T = np.broadcast_to(np.asarray(T, float), rho.shape)
    out = np.empty((rho.size, 8))
    buf = np.empty(8)
    for n, (r, t) in enumerate(zip(rho.ravel(), T.ravel())):
        cell_closures(r, t, par, buf)
        out[n] = buf
    names = ["p", "p_jam", "c2", "lam", "mu", "kappa", "gamma_over_T", "e"]
    return {k: out[:, j].reshape(rho.shape) for j, k in enumerate(names)}
