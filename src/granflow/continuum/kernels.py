"""Numba kernels of one IMEX time step on the staggered (MAC) grid. Pure numerics, no I/O.

Layout (see docs/continuum.md): cells (i, k), i = 0..nx-1 periodic in x, k = 0..nz-1
between the bottom wall (face k = 0) and the top wall (face k = nz).
``rho[i, k]``, ``T[i, k]`` at cell centres; ``u[i, k]`` on the left x-face of cell (i, k);
``w[i, k]`` on the bottom z-face of cell (i, k), shape (nx, nz+1). Faces 0 and nz of w are
the walls: their mass flux is identically zero, their velocity is the fluid's normal
velocity at the wall (zero under the old condition, free while a cavitation wall is
released).

One step (first order in time, second order in space):

1. closures at cells from (rho, T)^n;
2. u (x-momentum): explicit x-stresses, implicit z-viscous term (tridiagonal per column);
3. w (z-momentum): explicit forces, implicit (lambda+mu) normal viscous stress *and*
   linearised implicit pressure p^{n+1} = p^n + c^2 (rho^{n+1} - rho^n) (so sound waves
   in the packed layer do not set the step); the wall rows are solved free (zero wall
   stress) and, where that would move fluid into the wall or under the old condition,
   re-solved with w = 0 (contact): the wall force is what the clamp needs;
4. mass: face fluxes rho_face w^{n+1}, exactly conservative, zero at walls, with a
   conservative limiter keeping 0 <= rho and nu <= nu_max;
5. T: implicit conduction, collisional cooling, expansion cooling, wall energy loss;
   explicit viscous heating, compression heating, advection.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .closures import (
    FASTMATH, P_CFL, P_CW, P_DX, P_DZ, P_EW, P_MUW, P_NUMAX, P_NUV, P_RHOFLOOR, P_TFLOOR,
    cell_closures,
)

PI = math.pi

# wall modes
WALL_NO_PENETRATION = 0
WALL_CAVITATION = 1

# status codes
OK = 0
BAD_DENSITY = 1
BAD_TEMPERATURE = 2
NOT_FINITE = 3


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _harm(a, b):
    s = a + b
    if s <= 0.0:
        return 0.0
    return 2.0 * a * b / s


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _muscl(rm2, rm1, rp1, rp2, vel, has_m2, has_p2):
    """Face value between cells m1 and p1 by van Leer-limited upwind reconstruction
    (second order on smooth fields, monotone at fronts: no odd-even stripes)."""
    # next to a wall the upwind cell has one neighbour only: its one-sided slope is used
    # (the face value is then the mean of the two cells, still between them)
    if vel >= 0.0:
        b = rp1 - rm1
        a = rm1 - rm2 if has_m2 else b
        s_ = 2.0 * a * b / (a + b) if a * b > 0.0 else 0.0
        return rm1 + 0.5 * s_
    a = rp1 - rm1
    b = rp2 - rp1 if has_p2 else a
    s_ = 2.0 * a * b / (a + b) if a * b > 0.0 else 0.0
    return rp1 - 0.5 * s_


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _vl(a, b):
    """van Leer limited slope of two one-sided differences."""
    return 2.0 * a * b / (a + b) if a * b > 0.0 else 0.0


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _cell_in_out(Fz, Fx, i, k, dt, dz, dx, has_x):
    """Mass per unit area a cell receives and gives in a step through its faces."""
    nx = Fx.shape[0]
    inn = dt * (max(-Fz[i, k + 1], 0.0) + max(Fz[i, k], 0.0)) / dz
    out = dt * (max(Fz[i, k + 1], 0.0) + max(-Fz[i, k], 0.0)) / dz
    if has_x:
        ip = (i + 1) % nx
        inn += dt * (max(-Fx[ip, k], 0.0) + max(Fx[i, k], 0.0)) / dx
        out += dt * (max(Fx[ip, k], 0.0) + max(-Fx[i, k], 0.0)) / dx
    return inn, out


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _scale_faces(Fz, Fx, sc, by_donor, has_x):
    """Scale every interior face flux by the factor of its donor (upwind) cell, or of its
    receiver: a shared face keeps one flux, so mass stays exactly conserved."""
    nx, nz = sc.shape
    for i in range(nx):
        im = (i - 1) % nx
        for k in range(1, nz):
            f = Fz[i, k]
            below_gives = f > 0.0
            Fz[i, k] = f * (sc[i, k - 1] if below_gives == by_donor else sc[i, k])
        if has_x:
            for k in range(nz):
                f = Fx[i, k]
                left_gives = f > 0.0
                Fx[i, k] = f * (sc[im, k] if left_gives == by_donor else sc[i, k])


@njit(cache=True, fastmath=FASTMATH)
def thomas(a, b, c, d, x, n):
    """Solve a tridiagonal system (sub a, diag b, super c, rhs d) of size n into x.

    a[0] and c[n-1] are ignored. Work arrays are overwritten (c and d).
    """
    c0 = c[0] / b[0]
    c[0] = c0
    d[0] = d[0] / b[0]
    for k in range(1, n):
        m = b[k] - a[k] * c[k - 1]
        c[k] = c[k] / m
        d[k] = (d[k] - a[k] * d[k - 1]) / m
    x[n - 1] = d[n - 1]
    for k in range(n - 2, -1, -1):
        x[k] = d[k] - c[k] * x[k + 1]


@njit(cache=True, fastmath=FASTMATH)
def imex_step(rho, u, w, T, dt, gx, gz, par, mode_bot, mode_top,
              rho_n, u_n, w_n, T_n, S_bot, S_top, con_bot, con_top, info):
    """Advance (rho, u, w, T) by dt into (rho_n, u_n, w_n, T_n).

    gx, gz: body force per unit mass [g]. mode_bot/top: WALL_NO_PENETRATION or
    WALL_CAVITATION. Outputs per column i: S_bot/S_top = normal force of each wall on the
    fluid along its inward normal, per unit wall length [m g / sigma]; con_bot/top = 1 in
    contact, 0 released. info (float64[16]) receives: [status, i, k, max|dw/dt| over faces,
    limiter activations (mass), floor activations (T), energy added by the T floor,
    next stable dt, total wall forces bottom/top (sum S dx), contact fractions bottom/top,
    dense-cap activations].
    Returns the status code.
    """
    nx, nz = rho.shape
    dx = par[P_DX]
    dz = par[P_DZ]
    rfl = par[P_RHOFLOOR]
    rho_max = par[P_NUMAX] * 4.0 / PI
    Tfl = par[P_TFLOOR]
    Cw = par[P_CW] * (1.0 - par[P_EW])
    muw = par[P_MUW]
    has_x = nx > 1

    # ---------------------------------------------------------------- 1. closures
    cl = np.empty((nx, nz, 8))
    buf = np.empty(8)
    for i in range(nx):
        for k in range(nz):
            if rho[i, k] < rfl:  # empty cell: no pressure, no transport
                for q in range(7):
                    cl[i, k, q] = 0.0
                cl[i, k, 7] = 1.0
                continue
            cell_closures(rho[i, k], T[i, k], par, buf)
            for q in range(8):
                cl[i, k, q] = buf[q]
    p = cl[:, :, 0]
    pj = cl[:, :, 1]
    c2 = cl[:, :, 2]
    lam = cl[:, :, 3]
    mu = cl[:, :, 4]
    kap = cl[:, :, 5]
    gamT = cl[:, :, 6]

    # velocity gradients at cells (step n)
    dudx = np.zeros((nx, nz))
    dwdz = np.empty((nx, nz))
    for i in range(nx):
        ip = (i + 1) % nx
        for k in range(nz):
            if has_x:
                dudx[i, k] = (u[ip, k] - u[i, k]) / dx
            dwdz[i, k] = (w[i, k + 1] - w[i, k]) / dz

    # corner quantities at (i-1/2, k-1/2): shape (nx, nz+1); walls at k = 0, nz
    mu_c = np.zeros((nx, nz + 1))
    dudz_c = np.zeros((nx, nz + 1))
    dwdx_c = np.zeros((nx, nz + 1))
    for i in range(nx):
        im = (i - 1) % nx
        for k in range(1, nz):
            m1 = _harm(mu[im, k - 1], mu[i, k - 1])
            m2 = _harm(mu[im, k], mu[i, k])
            mu_c[i, k] = _harm(m1, m2) if has_x else _harm(mu[i, k - 1], mu[i, k])
            dudz_c[i, k] = (u[i, k] - u[i, k - 1]) / dz
            if has_x:
                dwdx_c[i, k] = (w[i, k] - w[im, k]) / dx

    # ---------------------------------------------------------------- 2. u momentum
    a_ = np.empty(nz + 1)
    b_ = np.empty(nz + 1)
    c_ = np.empty(nz + 1)
    d_ = np.empty(nz + 1)
    x_ = np.empty(nz + 1)
    if has_x:
        # explicit P_xx at cells
        Pxx = np.empty((nx, nz))
        for i in range(nx):
            for k in range(nz):
                Pxx[i, k] = p[i, k] + pj[i, k] - (lam[i, k] + mu[i, k]) * dudx[i, k] \
                    - (lam[i, k] - mu[i, k]) * dwdz[i, k]
        for i in range(nx):
            im = (i - 1) % nx
            ip = (i + 1) % nx
            for k in range(nz):
                rf = 0.5 * (rho[im, k] + rho[i, k])
                if rf < rfl:
                    rf = rfl
                # explicit shear part at corners (dw/dx), top corner k+1, bottom corner k
                sx_top = -mu_c[i, k + 1] * dwdx_c[i, k + 1]
                sx_bot = -mu_c[i, k] * dwdx_c[i, k]
                force = -(Pxx[i, k] - Pxx[im, k]) / dx - (sx_top - sx_bot) / dz + rf * gx
                # advection, mass-flux-weighted upwind (vacuum carries no momentum):
                # x explicit with the cell-centred x mass fluxes, z implicit with corner fluxes
                uu = u[i, k]
                fr_ = 0.25 * ((rho[i, k] + rho[ip, k]) * u[ip, k] + (rho[im, k] + rho[i, k]) * uu)
                fl_ = 0.25 * ((rho[im, k] + rho[i, k]) * uu + (rho[(i - 2) % nx, k] + rho[im, k]) * u[im, k])
                advx = (min(fr_, 0.0) * (u[ip, k] - uu) + max(fl_, 0.0) * (uu - u[im, k])) / dx
                ft_ = 0.0
                fb_ = 0.0
                if k + 1 < nz:
                    ft_ = 0.25 * ((rho[im, k] + rho[im, k + 1]) * w[im, k + 1]
                                  + (rho[i, k] + rho[i, k + 1]) * w[i, k + 1])
                if k >= 1:
                    fb_ = 0.25 * ((rho[im, k - 1] + rho[im, k]) * w[im, k]
                                  + (rho[i, k - 1] + rho[i, k]) * w[i, k])
                # implicit z viscous + advection: rf/dt u' - d/dz(mu_c du'/dz) + upwind
                mt = mu_c[i, k + 1] if k + 1 < nz else 0.0
                mb = mu_c[i, k] if k >= 1 else 0.0
                at = -min(ft_, 0.0) / dz
                ab = max(fb_, 0.0) / dz
                a_[k] = -mb / (dz * dz) - ab
                c_[k] = -mt / (dz * dz) - at
                b_[k] = rf / dt + (mb + mt) / (dz * dz) + at + ab
                d_[k] = rf / dt * uu + force - advx
                # wall friction (Jenkins, flat wall): |traction| = mu_w p_w opposing slip
                if muw > 0.0 and (k == 0 or k == nz - 1):
                    pw = 0.5 * (p[im, k] + p[i, k])
                    fr = muw * pw / dz
                    cap = rf * abs(uu) / dt
                    if fr > cap:
                        fr = cap
                    d_[k] -= fr * (1.0 if uu > 0.0 else -1.0)
            thomas(a_, b_, c_, d_, x_, nz)
            for k in range(nz):
                u_n[i, k] = x_[k]
    else:
        for k in range(nz):
            u_n[0, k] = 0.0

    # ---------------------------------------------------------------- 3. w momentum
    nf = nz + 1
    amax = 0.0
    Rh = np.zeros((nx, nf))
    for i in range(nx):
        im = (i - 1) % nx
        ip = (i + 1) % nx
        # explicit part of P_zz at cells
        Pe = np.empty(nz)
        eta = np.empty(nz)
        for k in range(nz):
            Pe[k] = p[i, k] + pj[i, k] - (lam[i, k] - mu[i, k]) * dudx[i, k]
            eta[k] = lam[i, k] + mu[i, k]
        rh = Rh[i]  # face densities of the mass flux (upwind-biased), zero at walls
        rh[0] = 0.0
        rh[nz] = 0.0
        for k in range(1, nz):
            rh[k] = _muscl(rho[i, k - 2] if k >= 2 else 0.0, rho[i, k - 1], rho[i, k],
                           rho[i, k + 1] if k + 1 < nz else 0.0, w[i, k], k >= 2, k + 1 < nz)
        # limited slopes of w (deferred second-order correction of the upwind advection)
        sw = np.zeros(nf)
        for k in range(1, nz):
            sw[k] = _vl(w[i, k] - w[i, k - 1], w[i, k + 1] - w[i, k])
        sw[0] = w[i, 1] - w[i, 0]  # one-sided at the walls
        sw[nz] = w[i, nz] - w[i, nz - 1]
        # interior rows
        for k in range(1, nz):
            rf = 0.5 * (rho[i, k - 1] + rho[i, k])  # face inertia (arithmetic)
            if rf < rfl:
                rf = rfl
            ww = w[i, k]
            force = rf * gz
            advx = 0.0
            if has_x:
                # -d/dx P_xz at face level k: corners (i, k) left and (ip, k) right
                sr = -mu_c[ip, k] * (dudz_c[ip, k] + dwdx_c[ip, k])
                sl = -mu_c[i, k] * (dudz_c[i, k] + dwdx_c[i, k])
                force -= (sr - sl) / dx
                fr_ = 0.25 * ((rho[ip, k - 1] + rho[i, k - 1]) * u[ip, k - 1]
                              + (rho[ip, k] + rho[i, k]) * u[ip, k])
                fl_ = 0.25 * ((rho[im, k - 1] + rho[i, k - 1]) * u[i, k - 1]
                              + (rho[im, k] + rho[i, k]) * u[i, k])
                advx = (min(fr_, 0.0) * (w[ip, k] - ww) + max(fl_, 0.0) * (ww - w[im, k])) / dx
            # z advection (implicit, mass-flux-weighted upwind): cell-centred mass fluxes
            fa = 0.5 * (rh[k] * ww + rh[k + 1] * w[i, k + 1])     # cell k (above face k)
            fb = 0.5 * (rh[k - 1] * w[i, k - 1] + rh[k] * ww)     # cell k-1 (below)
            at = -min(fa, 0.0) / dz
            ab = max(fb, 0.0) / dz
            # deferred MUSCL correction of the flux form d(F w)/dz - w dF/dz (second order)
            ca = 0.5 * sw[k] if fa > 0.0 else -0.5 * sw[k + 1]
            cb = 0.5 * sw[k - 1] if fb > 0.0 else -0.5 * sw[k]
            advx += (fa * ca - fb * cb) / dz
            ku = dt * c2[i, k] * rh[k + 1] + eta[k]      # Pi_k coefficient on w'_{k+1}
            kd = dt * c2[i, k] * rh[k] + eta[k]          # Pi_k coefficient on w'_k
            lu = dt * c2[i, k - 1] * rh[k] + eta[k - 1]  # Pi_{k-1} on w'_k
            ld = dt * c2[i, k - 1] * rh[k - 1] + eta[k - 1]  # Pi_{k-1} on w'_{k-1}
            a_[k] = -ld / (dz * dz) - ab
            c_[k] = -ku / (dz * dz) - at
            b_[k] = rf / dt + (kd + lu) / (dz * dz) + at + ab
            d_[k] = rf / dt * ww + force - advx - (Pe[k] - Pe[k - 1]) / dz
        # wall rows, free (zero wall stress)
        r0 = rho[i, 0] if rho[i, 0] > rfl else rfl
        b_[0] = r0 / dt + 2.0 * eta[0] / (dz * dz)
        c_[0] = -2.0 * (dt * c2[i, 0] * rh[1] + eta[0]) / (dz * dz)
        a_[0] = 0.0
        d_[0] = r0 / dt * w[i, 0] + r0 * gz - 2.0 * Pe[0] / dz
        rN = rho[i, nz - 1] if rho[i, nz - 1] > rfl else rfl
        b_[nz] = rN / dt + 2.0 * eta[nz - 1] / (dz * dz)
        a_[nz] = -2.0 * (dt * c2[i, nz - 1] * rh[nz - 1] + eta[nz - 1]) / (dz * dz)
        c_[nz] = 0.0
        d_[nz] = rN / dt * w[i, nz] + rN * gz + 2.0 * Pe[nz - 1] / dz
        # keep copies of the free rows for the wall-force residual
        b0, c0, d0 = b_[0], c_[0], d_[0]
        bN, aN, dN = b_[nz], a_[nz], d_[nz]
        A = a_.copy()
        B = b_.copy()
        C = c_.copy()
        D = d_.copy()
        fix_b = mode_bot == WALL_NO_PENETRATION
        fix_t = mode_top == WALL_NO_PENETRATION
        if not (fix_b and fix_t):
            thomas(A, B, C, D, x_, nf)
            if not fix_b and x_[0] < 0.0:
                fix_b = True
            if not fix_t and x_[nz] > 0.0:
                fix_t = True
        if fix_b or fix_t:
            A[:] = a_
            B[:] = b_
            C[:] = c_
            D[:] = d_
            if fix_b:
                B[0] = 1.0
                C[0] = 0.0
                D[0] = 0.0
            if fix_t:
                B[nz] = 1.0
                A[nz] = 0.0
                D[nz] = 0.0
            thomas(A, B, C, D, x_, nf)
            if fix_b:
                x_[0] = 0.0
            if fix_t:
                x_[nz] = 0.0
        # wall forces: residual of the free wall rows (per-volume rows times dz/2)
        if fix_b:
            S_bot[i] = (b0 * x_[0] + c0 * x_[1] - d0) * 0.5 * dz
            con_bot[i] = 1.0
        else:
            S_bot[i] = 0.0
            con_bot[i] = 0.0
        if fix_t:
            S_top[i] = -(bN * x_[nz] + aN * x_[nz - 1] - dN) * 0.5 * dz
            con_top[i] = 1.0
        else:
            S_top[i] = 0.0
            con_top[i] = 0.0
        for k in range(nf):
            # empty faces (no mass on either side) carry no momentum: vacuum is at rest
            if k >= 1 and k < nz and rho[i, k - 1] + rho[i, k] < 2.0 * rfl:
                x_[k] = 0.0
            w_n[i, k] = x_[k]
            acc = abs(x_[k] - w[i, k]) / dt
            if acc > amax:
                amax = acc

    # ---------------------------------------------------------------- 4. mass
    Fz = np.zeros((nx, nz + 1))
    Fx = np.zeros((nx, nz))
    for i in range(nx):
        for k in range(1, nz):
            Fz[i, k] = Rh[i, k] * w_n[i, k]
        if has_x:
            im = (i - 1) % nx
            for k in range(nz):
                Fx[i, k] = _muscl(rho[(i - 2) % nx, k], rho[im, k], rho[i, k], rho[(i + 1) % nx, k],
                                  u_n[i, k], True, True) * u_n[i, k]
    # positivity: scale each cell's outgoing fluxes so it keeps >= 0 (donor-based)
    lim_count = 0.0
    cap_count = 0.0
    sc = np.ones((nx, nz))
    for i in range(nx):
        for k in range(nz):
            inn, out = _cell_in_out(Fz, Fx, i, k, dt, dz, dx, has_x)
            if out > rho[i, k]:
                sc[i, k] = rho[i, k] / out
                lim_count += 1.0
    _scale_faces(Fz, Fx, sc, True, has_x)
    # dense cap: scale each cell's incoming fluxes so nu <= nu_max (receiver-based)
    for i in range(nx):
        for k in range(nz):
            inn, out = _cell_in_out(Fz, Fx, i, k, dt, dz, dx, has_x)
            sc[i, k] = 1.0
            room = rho_max - rho[i, k] + out
            if inn > room and inn > 0.0:
                sc[i, k] = max(room, 0.0) / inn
                cap_count += 1.0
    _scale_faces(Fz, Fx, sc, False, has_x)
    for i in range(nx):
        ip = (i + 1) % nx
        for k in range(nz):
            r = rho[i, k] - dt * (Fz[i, k + 1] - Fz[i, k]) / dz
            if has_x:
                r -= dt * (Fx[ip, k] - Fx[i, k]) / dx
            if r < 0.0:
                if r < -1e-12 * (rho[i, k] + 1e-300) - 1e-300:
                    info[0] = BAD_DENSITY
                    info[1] = i
                    info[2] = k
                    return BAD_DENSITY
                r = 0.0
            rho_n[i, k] = r

    # ---------------------------------------------------------------- 5. temperature
    floor_count = 0.0
    floor_energy = 0.0
    sT = np.zeros(nz)
    for i in range(nx):
        im = (i - 1) % nx
        ip = (i + 1) % nx
        for k in range(1, nz - 1):
            sT[k] = _vl(T[i, k] - T[i, k - 1], T[i, k + 1] - T[i, k])
        sT[0] = _vl(T[i, 1] - T[i, 0], T[i, 1] - T[i, 0])
        sT[nz - 1] = _vl(T[i, nz - 1] - T[i, nz - 2], T[i, nz - 1] - T[i, nz - 2])
        for k in range(nz):
            rn = rho_n[i, k] if rho_n[i, k] > rfl else rfl
            TT = T[i, k]
            # velocity gradients at n+1
            exx = (u_n[ip, k] - u_n[i, k]) / dx if has_x else 0.0
            ezz = (w_n[i, k + 1] - w_n[i, k]) / dz
            div = exx + ezz
            # shear rate at the four corners (n+1), free-slip walls give zero
            sh = 0.0
            for q in range(4):
                ci = i if q % 2 == 0 else ip
                ck = k if q < 2 else k + 1
                if ck == 0 or ck == nz:
                    continue
                s_ = (u_n[ci, ck] - u_n[ci, ck - 1]) / dz
                if has_x:
                    s_ += (w_n[ci, ck] - w_n[(ci - 1) % nx, ck]) / dx
                sh += 0.25 * s_ * s_
            phi = lam[i, k] * div * div + mu[i, k] * ((exx - ezz) * (exx - ezz) + sh)
            # advection with the step's own (limited) mass fluxes, upwind: implicit in z
            # (M-matrix, keeps T > 0), explicit in x (donor cell)
            rhs = rn / dt * TT + phi
            if has_x:
                fxr = Fx[ip, k]
                fxl = Fx[i, k]
                rhs -= (min(fxr, 0.0) * (T[ip, k] - TT) + max(fxl, 0.0) * (TT - T[im, k])) / dx
                if rhs < 0.0:
                    rhs = 0.0
            fzt = Fz[i, k + 1]
            fzb = Fz[i, k]
            at = -min(fzt, 0.0) / dz
            ab = max(fzb, 0.0) / dz
            # deferred second-order correction (dropped where it would make rhs negative)
            # (flux form d(F T)/dz - T dF/dz with MUSCL face values of T)
            corr = 0.0
            if k + 1 < nz:
                corr += fzt * (0.5 * sT[k] if fzt > 0.0 else -0.5 * sT[k + 1]) / dz
            if k >= 1:
                corr -= fzb * (0.5 * sT[k - 1] if fzb > 0.0 else -0.5 * sT[k]) / dz
            if rhs - corr >= 0.0:
                rhs -= corr
            diag = rn / dt + gamT[i, k]
            if div < 0.0:
                rhs += -p[i, k] * div
            else:
                diag += p[i, k] / TT * div if TT > 0.0 else 0.0
            # explicit x conduction
            if has_x:
                kr = _harm(kap[i, k], kap[ip, k])
                kl = _harm(kap[im, k], kap[i, k])
                rhs += (kr * (T[ip, k] - TT) - kl * (TT - T[im, k])) / (dx * dx)
            # implicit z conduction (harmonic face conductivities, no flux through walls)
            kt = _harm(kap[i, k], kap[i, k + 1]) if k + 1 < nz else 0.0
            kb = _harm(kap[i, k - 1], kap[i, k]) if k >= 1 else 0.0
            a_[k] = -kb / (dz * dz) - ab
            c_[k] = -kt / (dz * dz) - at
            diag += (kb + kt) / (dz * dz) + at + ab
            # Jenkins wall energy loss C(1-e_w) sqrt(T) p_w, only while in contact
            if k == 0 and con_bot[i] > 0.5 and TT > 0.0:
                diag += Cw * math.sqrt(TT) * p[i, k] / TT / dz
            if k == nz - 1 and con_top[i] > 0.5 and TT > 0.0:
                diag += Cw * math.sqrt(TT) * p[i, k] / TT / dz
            b_[k] = diag
            d_[k] = rhs
        thomas(a_, b_, c_, d_, x_, nz)
        for k in range(nz):
            t = x_[k]
            if not (t == t) or abs(t) > 1e300:
                info[0] = NOT_FINITE
                info[1] = i
                info[2] = k
                return NOT_FINITE
            if t < Tfl:
                if t < -1e-9:
                    info[0] = BAD_TEMPERATURE
                    info[1] = i
                    info[2] = k
                    return BAD_TEMPERATURE
                floor_count += 1.0
                floor_energy += (Tfl - t) * rho_n[i, k] * dx * dz
                t = Tfl
            T_n[i, k] = t
    for i in range(nx):
        for k in range(nf):
            v = w_n[i, k]
            if not (v == v) or abs(v) > 1e12:
                info[0] = NOT_FINITE
                info[1] = i
                info[2] = k
                return NOT_FINITE
    info[0] = OK
    info[3] = amax
    info[4] = lim_count
    info[5] = floor_count
    info[6] = floor_energy
    # step limit for the next step: advective CFL on the new velocities (faces with mass),
    # and with nx > 1 the explicit x-acoustic and x-diffusive limits (closures at n)
    cfl = par[P_CFL]
    rho_v = par[P_NUV] * 4.0 / PI
    dtn = 1e300
    for i in range(nx):
        for k in range(nf):
            v = abs(w_n[i, k])
            rfa = rho_n[i, k - 1] if k >= 1 else 0.0
            rfb = rho_n[i, k] if k < nz else 0.0
            if v > 0.0 and (rfa >= rho_v or rfb >= rho_v):
                d = cfl * dz / v
                if d < dtn:
                    dtn = d
    if has_x:
        for i in range(nx):
            for k in range(nz):
                v = abs(u_n[i, k]) + math.sqrt(max(c2[i, k], 0.0))
                if v > 0.0:
                    d = cfl * dx / v
                    if d < dtn:
                        dtn = d
                dif = max(lam[i, k] + 2.0 * mu[i, k], kap[i, k])
                r = rho_n[i, k]
                if dif > 0.0 and r > rho_v:
                    d = 0.4 * r * dx * dx / dif
                    if d < dtn:
                        dtn = d
    info[7] = dtn
    sb = 0.0
    st = 0.0
    cb = 0.0
    ct = 0.0
    for i in range(nx):
        sb += S_bot[i]
        st += S_top[i]
        cb += con_bot[i]
        ct += con_top[i]
    info[8] = sb * dx
    info[9] = st * dx
    info[10] = cb / nx
    info[11] = ct / nx
    info[12] = cap_count
    return OK


@njit(cache=True)
def stable_dt(rho, u, w, T, par, cfl):
    """Advective (and, with nx > 1, explicit x-acoustic / x-diffusive) step limit."""
    nx, nz = rho.shape
    dx = par[P_DX]
    dz = par[P_DZ]
    dt = 1e300
    buf = np.empty(8)
    # faces in near-vacuum (nu < nu_vacuum on both sides) carry no mass worth resolving:
    # advection there is implicit and the limiter keeps rho >= 0, so they do not set dt
    rho_v = par[P_NUV] * 4.0 / PI
    for i in range(nx):
        for k in range(nz + 1):
            v = abs(w[i, k])
            rfa = rho[i, k - 1] if k >= 1 else 0.0
            rfb = rho[i, k] if k < nz else 0.0
            if rfa < rho_v and rfb < rho_v:
                continue
            if v > 0.0:
                d = cfl * dz / v
                if d < dt:
                    dt = d
    if nx > 1:
        for i in range(nx):
            for k in range(nz):
                cell_closures(rho[i, k], T[i, k], par, buf)
                c = math.sqrt(max(buf[2], 0.0))
                v = abs(u[i, k]) + c
                if v > 0.0:
                    d = cfl * dx / v
                    if d < dt:
                        dt = d
                r = rho[i, k]
                dif = max(buf[3] + 2.0 * buf[4], buf[5])
                if dif > 0.0 and r > 0.0:
                    d = 0.4 * r * dx * dx / dif
                    if d < dt:
                        dt = d
    return dt
