"""An elastic column relaxes to the hydrostatic profile of the equation of state."""
import math

import numpy as np
import pytest

from granflow.continuum import closures as C

from .conftest import layer, make_solver


def hydrostatic_profile(z, T, mass, par):
    """Integrate dp/dz = -rho g (g = 1) with p(rho, T) = rho T (1 + 2 G(nu)) at uniform T,
    from the top down, for the column mass ``mass``; returns rho(z) at the given heights."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    gf = C.g_at_freezing(par[C.P_NUF])

    def dpdrho(rho):
        nu = math.pi * rho / 4
        g = C.radial_distribution(nu, par[C.P_NUF], par[C.P_NUC], gf)
        gp = C.radial_distribution_slope(nu, par[C.P_NUF], par[C.P_NUC], gf)
        return T * (1 + 2 * (2 * nu * g + nu * nu * gp))

    def column(rho_top):
        sol = solve_ivp(lambda zz, r: [-r[0] / dpdrho(r[0])], [z[-1], z[0]], [rho_top],
                        dense_output=True, rtol=1e-10, atol=1e-14)
        return sol

    dz = z[1] - z[0]

    def mass_err(log_rho_top):
        sol = column(math.exp(log_rho_top))
        return sol.sol(z)[0].sum() * dz - mass

    lr = brentq(mass_err, -40.0, math.log(1.0))
    return column(math.exp(lr)).sol(z)[0]


@pytest.mark.parametrize("bc", ["old", "new"])
def test_elastic_column_is_hydrostatic(bc):
    s = make_solver(nz=81, height=20.0, bc=bc, elastic=True, nu_vacuum=1e-9)
    st = layer(s, mass=2.0, nu=0.3, T=1.0)
    s.advance(st, 300.0, lambda t: (0.0, -1.0))
    T = st.T[0]
    rho = st.rho[0]
    dense = rho > 1e-3
    Tm = float((rho * T).sum() / rho.sum())
    assert T[dense].std() / Tm < 0.01  # isothermal
    ref = hydrostatic_profile(s.grid.z_cells, Tm, rho.sum() * s.grid.dz, s.par)
    err = np.abs(rho - ref)[dense].max() / rho.max()
    assert err < 5e-3  # within 0.5 % of the peak density (measured 1.6e-4 at nz = 81)
    assert np.abs(st.w).max() < 1e-3  # at rest
