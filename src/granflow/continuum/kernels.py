"""Numba kernels of one IMEX time step on the staggered (MAC) grid. Pure numerics, no I/O.

Layout (see docs/continuum.md): cells (i, k), i = 0..nx-1 periodic in x, k = 0..nz-1
between the bottom wall (face k = 0) and the top wall (face k = nz).
``rho[i, k]``, ``T[i, k]`` at cell centres; ``u[i, k]`` on the left x-face of cell (i, k);
``w[i, k]`` on the bottom z-face of cell (i, k), shape (nx, nz+1). Faces 0 and nz of w are
the walls: their mass flux is identically zero, their velocity is the fluid's normal
velocity at the wall (zero under the old condition, free while a cavitation wall is
released).

One step (first order in time, second order in space), ``imex_step``, calls one function
per phase:

1. ``closure_fields``, ``velocity_gradients``: closures at cells from (rho, T)^n;
2. ``z_momentum`` (w): explicit forces, implicit (lambda+mu) normal viscous stress *and*
   linearised implicit pressure p^{n+1} = p^n + c^2 (rho^{n+1} - rho^n) (so sound waves
   in the packed layer do not set the step); ``wall_projection_cols`` solves the wall rows free
   (zero wall stress) and, where that would move fluid into the wall or under the old
   condition, re-solves with w = 0 (contact): the wall force is what the clamp needs;
3. ``x_momentum`` (u): explicit x-stresses, implicit z-viscous term (tridiagonal per
   column), wall friction where step 2 found contact;
4. ``mass_update``: face fluxes rho_face w^{n+1}, exactly conservative, zero at walls,
   with a conservative limiter keeping 0 <= rho and nu <= nu_max;
5. ``energy_update`` (T): implicit conduction, collisional cooling, expansion cooling,
   wall energy loss; explicit viscous heating, compression heating, advection;
6. ``step_limit``: the stability limit of the next step.

Results and diagnostics go to the ``info`` vector, slots ``INFO_*`` (size ``INFO_SIZE``).
Internal units: sigma = m = g = 1, times in t0 = sqrt(sigma/g).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .closures import (
    FASTMATH, P_CFL, P_CW, P_DX, P_DZ, P_EW, P_MUW, P_NUC, P_NUMAX, P_NUV, P_RHOFLOOR, P_TFLOOR,
    P_XWALL, P_RLIM, P_WALLUP, P_XIMP, P_SBOUND, closures_of_cell,
)

PI = math.pi
# density face limiters (par[P_RLIM], solver.density_limiter)
LIM_VAN_LEER, LIM_MC, LIM_SUPERBEE, LIM_KOREN = 0, 1, 2, 3
LIMITERS = {"van_leer": LIM_VAN_LEER, "mc": LIM_MC, "superbee": LIM_SUPERBEE, "koren": LIM_KOREN}

# wall modes
WALL_NO_PENETRATION = 0
WALL_CAVITATION = 1

# status codes
OK = 0
BAD_DENSITY = 1
BAD_TEMPERATURE = 2
NOT_FINITE = 3
DENSE = 4  # nu >= nu_c reached a closure: no state of the model (not retried)
CAP_NOT_CONVERGED = 5  # the dense cap's fixed point did not converge in its pass budget


@njit(cache=True, fastmath=FASTMATH)  # a call, not numba-IR inlining (compile time)
def _harm(a, b):
    s = a + b
    if s <= 0.0:
        return 0.0
    return 2.0 * a * b / s


@njit(cache=True, fastmath=FASTMATH)  # a call, not numba-IR inlining (compile time)
def _limited_slope(up, down, kind):
    """Limited slope of a cell from its upwind and downwind one-sided differences (the
    downwind one points to the face being reconstructed): kind 0 van Leer (harmonic), 1 MC
    (monotonized central), 2 superbee, 3 Koren (third order where smooth, phi = (1 + 2r)/3,
    and compressive at fronts: phi = min(2r, 2)); 0 at an extremum."""
    if up * down <= 0.0:
        return 0.0
    if kind == LIM_VAN_LEER:
        return 2.0 * up * down / (up + down)
    aa = abs(up)
    bb = abs(down)
    sg = 1.0 if up > 0.0 else -1.0
    if kind == LIM_MC:
        return sg * min(2.0 * aa, 2.0 * bb, 0.5 * (aa + bb))
    if kind == LIM_KOREN:
        return sg * min(2.0 * aa, (bb + 2.0 * aa) / 3.0, 2.0 * bb)
    return sg * max(min(2.0 * aa, bb), min(aa, 2.0 * bb))


@njit(cache=True, fastmath=FASTMATH)  # a call, not numba-IR inlining (compile time)
def _x_limiter(kind):
    """The density limiter of the x faces: superbee (solver.density_limiter's default, chosen
    for the z front of a landing layer) is replaced by van Leer along x, where superbee made
    runs with x-structure blow up (study waves --quick with nx = 12, issue 11); the other
    limiters act in both directions."""
    return LIM_VAN_LEER if kind == LIM_SUPERBEE else kind


@njit(cache=True, fastmath=FASTMATH)  # a call, not numba-IR inlining (compile time)
def _muscl(rm2, rm1, rp1, rp2, vel, has_m2, has_p2, kind, wall_upwind):
    """Face value between cells m1 and p1 by limited upwind reconstruction (second order on
    smooth fields, monotone at fronts: no odd-even stripes); ``kind``: the limiter
    (``_limited_slope``, par[P_RLIM]).

    Next to a wall the upwind cell has one neighbour only: with ``wall_upwind``
    (par[P_WALLUP], solver.wall_face_density = "upwind") the face takes the donor cell's own
    value (first order at that one face: a cell next to a wall cannot give more than it
    holds through a face density above its own); otherwise its one-sided slope is used
    (the face value is then the mean of the two cells)."""
    if vel >= 0.0:
        if not has_m2 and wall_upwind:
            return rm1
        b = rp1 - rm1
        a = rm1 - rm2 if has_m2 else b
        return rm1 + 0.5 * _limited_slope(a, b, kind)
    if not has_p2 and wall_upwind:
        return rp1
    a = rp1 - rm1
    b = rp2 - rp1 if has_p2 else a
    return rp1 - 0.5 * _limited_slope(b, a, kind)


@njit(cache=True, fastmath=FASTMATH)  # a call, not numba-IR inlining (compile time)
def _vl(a, b):
    """van Leer limited slope of two one-sided differences."""
    return 2.0 * a * b / (a + b) if a * b > 0.0 else 0.0


@njit(cache=True, fastmath=FASTMATH)  # a call, not numba-IR inlining (compile time)
def _wrap(j, n):
    """j % n for j in [-n, 2n) (the periodic neighbours of a node, two at most either
    side): compares instead of an integer division per cell. j is made int64 first: a
    prange index is unsigned in the parallel build, and unsigned - signed is a float in
    numba (an array index must be an integer)."""
    jj = np.int64(j)
    if jj < 0:
        return jj + n
    if jj >= n:
        return jj - n
    return jj


@njit(cache=True, inline="always", fastmath=FASTMATH)  # small: inlined at its 3 call sites
def _x_upwind(fr, fl, q, q_right, q_left, dx, dt, m):
    """First-order upwind x-advection F dq/dx of a node of mass m [m/sigma^2] (a face's
    inertia, a cell's density). fr, fl: the mass fluxes [m/(sigma t0)] through the node's
    right and left cell faces (or their means); q, q_right, q_left: the node's and its
    neighbours' values. Returns (adv, xin, xdiag, implicit):

    - explicit (adv = the upwind term at step n, xin = xdiag = 0) where its inflow
      Courant number dt (|min(fr, 0)| + max(fl, 0)) / (m dx) is <= 1, the range where the
      explicit update is a convex combination of the node and its upwind neighbours;
    - point-implicit above (adv = 0; the caller adds xdiag to the diagonal and xin to the
      right-hand side: xdiag q' - xin = (|min(fr, 0)| (q' - q_right) + max(fl, 0)
      (q' - q_left)) / dx), again a convex combination, for any step; ``implicit`` True
      (counted as x_upwind_implicit, group "fringe").

    The second case is a near-vacuum node next to a dense column: there the explicit form
    gave |w| ~ 3e3 (tests/continuum/test_step_limit.py) and u ~ 1e6 in a side-wall run, which
    is why the step limit counted every fringe face in x-resolved runs until 2026-12-22.
    The point-implicit form's effective speed is F / (1 + C): first order in dt, used only
    where the explicit one is unstable (docs/continuum.md, "Wide cells").
    """
    a_r = -min(fr, 0.0) / dx
    a_l = max(fl, 0.0) / dx
    if dt * (a_r + a_l) <= m:
        return (min(fr, 0.0) * (q_right - q) + max(fl, 0.0) * (q - q_left)) / dx, 0.0, 0.0, False
    return 0.0, a_r * q_right + a_l * q_left, a_r + a_l, True


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _x_slopes(q, out, periodic):
    """van Leer slope along x of every node of q (n, m) into out (n, m), periodic or
    one-sided at the two ends (as the z slopes at the walls): the neighbour
    indices once per node column, not per value (per value the calls cost 2-3x the
    time, /tmp probe of 2026-12-22)."""
    n, m = q.shape
    for j in prange(n):
        if periodic:
            jm = _wrap(j - 1, n)
            jp = _wrap(j + 1, n)
            for k in range(m):
                out[j, k] = _vl(q[j, k] - q[jm, k], q[jp, k] - q[j, k])
        elif j == 0:
            for k in range(m):
                out[j, k] = q[1, k] - q[0, k]
        elif j == n - 1:
            for k in range(m):
                out[j, k] = q[n - 1, k] - q[n - 2, k]
        else:
            for k in range(m):
                out[j, k] = _vl(q[j, k] - q[j - 1, k], q[j + 1, k] - q[j, k])


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _z_slopes(q, i, out):
    """van Leer slope along z of every node of the column q[i, :] into out (length >= m),
    one-sided at the ends."""
    m = q.shape[1]
    out[0] = q[i, 1] - q[i, 0]
    for k in range(1, m - 1):
        out[k] = _vl(q[i, k] - q[i, k - 1], q[i, k + 1] - q[i, k])
    out[m - 1] = q[i, m - 1] - q[i, m - 2]


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _cell_in_out(Fz, Fx, i, k, dt, dz, dx, has_x):
    """Mass per unit area a cell receives and gives in a step through its faces."""
    nx = Fx.shape[0]
    inn = dt * (max(-Fz[i, k + 1], 0.0) + max(Fz[i, k], 0.0)) / dz
    out = dt * (max(Fz[i, k + 1], 0.0) + max(-Fz[i, k], 0.0)) / dz
    if has_x:
        ip = _wrap(i + 1, nx)
        inn += dt * (max(-Fx[ip, k], 0.0) + max(Fx[i, k], 0.0)) / dx
        out += dt * (max(Fx[ip, k], 0.0) + max(-Fx[i, k], 0.0)) / dx
    return inn, out


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _scale_faces(Fz, Fx, sc, by_donor, has_x):
    """Scale every interior face flux by the factor of its donor (upwind) cell, or of its
    receiver: a shared face keeps one flux, so mass stays exactly conserved."""
    nx, nz = sc.shape
    for i in prange(nx):  # each column writes only its own faces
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


ROW_BLOCKS = 8  # blocks of rows of the x-row solves (``_solve_rows``)


@njit(cache=True, fastmath=FASTMATH)
def thomas_rows(a, b, c, d, x, n, k0, k1):
    """Thomas algorithm for many independent tridiagonal systems (sub a, diag b, super c,
    rhs d) of size n into x: system k (k0 <= k < k1) has its node j at [j, k] of the
    (>= n, m) arrays; a[0, k] and c[n-1, k] are ignored, c and d overwritten. The inner
    loops run over the systems, along the contiguous axis: no division chain per node and
    no strided access (the x-row solves, which ran one row at a time, 2026-12-22)."""
    for k in range(k0, k1):
        c[0, k] = c[0, k] / b[0, k]
        d[0, k] = d[0, k] / b[0, k]
    for j in range(1, n):
        for k in range(k0, k1):
            m = b[j, k] - a[j, k] * c[j - 1, k]
            c[j, k] = c[j, k] / m
            d[j, k] = (d[j, k] - a[j, k] * d[j - 1, k]) / m
    for k in range(k0, k1):
        x[n - 1, k] = d[n - 1, k]
    for j in range(n - 2, -1, -1):
        for k in range(k0, k1):
            x[j, k] = d[j, k] - c[j, k] * x[j + 1, k]


@njit(cache=True, fastmath=FASTMATH)
def thomas_cyclic_rows(a, b, c, d, x, n, k0, k1, cp, z):
    """Cyclic tridiagonal systems of size n >= 2, laid out as ``thomas_rows``: row j of
    system k is a x[j-1] + b x[j] + c x[j+1] = d with x[-1] = x[n-1] and x[n] = x[0]
    (a[0, k] and c[n-1, k] are the corner couplings; for n = 2 they add to c[0] and a[1]).
    Sherman-Morrison on the Thomas algorithm, both right-hand sides in one sweep; d is
    overwritten, cp, z are work arrays shaped as the others. A zero right-hand side gives
    x = 0 exactly (the x-uniform states of the implicit x-solves stay bit-identical)."""
    for k in range(k0, k1):
        gam = -b[0, k]
        m = b[0, k] - gam
        cp[0, k] = c[0, k] / m
        d[0, k] = d[0, k] / m
        z[0, k] = gam / m
    for j in range(1, n):
        last = j == n - 1
        for k in range(k0, k1):
            bk = b[j, k]
            uk = 0.0
            if last:
                alpha = c[n - 1, k]
                beta = a[0, k]
                bk -= alpha * beta / (-b[0, k])
                uk = alpha
            m = bk - a[j, k] * cp[j - 1, k]
            cp[j, k] = c[j, k] / m
            d[j, k] = (d[j, k] - a[j, k] * d[j - 1, k]) / m
            z[j, k] = (uk - a[j, k] * z[j - 1, k]) / m
    for k in range(k0, k1):
        x[n - 1, k] = d[n - 1, k]
    for j in range(n - 2, -1, -1):
        for k in range(k0, k1):
            x[j, k] = d[j, k] - cp[j, k] * x[j + 1, k]
            z[j, k] = z[j, k] - cp[j, k] * z[j + 1, k]
    for k in range(k0, k1):
        gam = -b[0, k]
        beta = a[0, k]
        fact = (x[0, k] + beta * x[n - 1, k] / gam) / (1.0 + z[0, k] + beta * z[n - 1, k] / gam)
        for j in range(n):
            x[j, k] -= fact * z[j, k]


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _solve_rows(ta, tb, tc, td, tx, n, periodic, cp, zz, k0, k1):
    """The x-row systems k0 <= k < k1 (``thomas_rows`` layout), in blocks of rows solved in
    parallel: cyclic when x is periodic (``thomas_cyclic_rows``), else plain (a[0] and
    c[n-1] ignored). ROW_BLOCKS blocks (even shares for 1, 2, 4 or 8 threads; numba's
    thread count read in a kernel would stop it from being cached); each system's
    arithmetic does not depend on the blocks, so neither do the bits."""
    nb = ROW_BLOCKS
    if nb > k1 - k0:
        nb = k1 - k0
    for bl in prange(nb):
        b0 = k0 + bl * (k1 - k0) // nb
        b1 = k0 + (bl + 1) * (k1 - k0) // nb
        if periodic:
            thomas_cyclic_rows(ta, tb, tc, td, tx, n, b0, b1, cp, zz)
        else:
            thomas_rows(ta, tb, tc, td, tx, n, b0, b1)


COL_BLOCK = 8  # columns per block of the batched column solves (``_solve_cols``)


@njit(cache=True, fastmath=FASTMATH)
def thomas_cols(a, b, c, d, x, n, i0, i1):
    """Thomas algorithm (as ``thomas_rows``) for the columns i0 <= i < i1 at once: system
    i has its node k at [i, k] of the (m, >= n) arrays (the kernels' column layout),
    a[i, 0] and c[i, n-1] ignored. Node by node over the block's
    columns, so the divisions of different columns overlap instead of each column's
    chain of divisions running alone (10.7 -> 5.7 ns per node at 256 x 161 in blocks of
    8, /tmp probe of 2026-12-22); one reciprocal per node. c and d are overwritten."""
    for i in range(i0, i1):
        r = 1.0 / b[i, 0]
        c[i, 0] = c[i, 0] * r
        d[i, 0] = d[i, 0] * r
    for k in range(1, n):
        for i in range(i0, i1):
            r = 1.0 / (b[i, k] - a[i, k] * c[i, k - 1])
            c[i, k] = c[i, k] * r
            d[i, k] = (d[i, k] - a[i, k] * d[i, k - 1]) * r
    for i in range(i0, i1):
        x[i, n - 1] = d[i, n - 1]
    for k in range(n - 2, -1, -1):
        for i in range(i0, i1):
            x[i, k] = d[i, k] - c[i, k] * x[i, k + 1]


@njit(cache=True, fastmath=FASTMATH)
def thomas_cols_clamped(a, b, c, d, x, n, i0, i1, clamp, cb, ct, cw, dw):
    """``thomas_cols`` that leaves a, b, c, d as they are (the eliminated c and d go to the
    work arrays cw, dw, shaped as them) and, with clamp > 0 (a float: a literal bool would
    compile it twice), replaces node 0 of system i by
    x = 0 where cb[i] > 0.5 and node n-1 where ct[i] > 0.5 (b = 1, the other coefficients
    and the right-hand side 0: the arithmetic, and so the bits, of those rows written into
    a copy, without the copy)."""
    for i in range(i0, i1):
        c0 = c[i, 0]
        d0 = d[i, 0]
        b0 = b[i, 0]
        if clamp > 0.0 and cb[i] > 0.5:
            b0 = 1.0
            c0 = 0.0
            d0 = 0.0
        r = 1.0 / b0
        cw[i, 0] = c0 * r
        dw[i, 0] = d0 * r
    for k in range(1, n - 1):
        for i in range(i0, i1):
            r = 1.0 / (b[i, k] - a[i, k] * cw[i, k - 1])
            cw[i, k] = c[i, k] * r
            dw[i, k] = (d[i, k] - a[i, k] * dw[i, k - 1]) * r
    k = n - 1
    for i in range(i0, i1):
        ak = a[i, k]
        bk = b[i, k]
        dk = d[i, k]
        if clamp > 0.0 and ct[i] > 0.5:
            ak = 0.0
            bk = 1.0
            dk = 0.0
        r = 1.0 / (bk - ak * cw[i, k - 1])
        cw[i, k] = c[i, k] * r
        dw[i, k] = (dk - ak * dw[i, k - 1]) * r
    for i in range(i0, i1):
        x[i, n - 1] = dw[i, n - 1]
    for k in range(n - 2, -1, -1):
        for i in range(i0, i1):
            x[i, k] = dw[i, k] - cw[i, k] * x[i, k + 1]


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _solve_cols(ta, tb, tc, td, tx, n, i0, i1):
    """The column systems i0 <= i < i1 (``thomas_cols`` layout, a[i, 0] and c[i, n-1]
    ignored) in blocks of COL_BLOCK columns, the blocks in parallel; a system's arithmetic
    does not depend on the blocks (nor on the thread count)."""
    nb = (i1 - i0 + COL_BLOCK - 1) // COL_BLOCK
    for bl in prange(nb):
        b0 = i0 + bl * COL_BLOCK
        b1 = min(b0 + COL_BLOCK, i1)
        thomas_cols(ta, tb, tc, td, tx, n, b0, b1)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _x_diffusion_rows(q, m, kl, kr, dt, dx, periodic, k0, k1, d):
    """The implicit x-diffusion of the rows k0 <= k < k1 of q (node i of row k at [i, k],
    nodes 0..n-1 along x), in delta form: m/dt d - d/dx(K dd/dx) = d/dx(K dq/dx), so
    q' = q + d. m: the node inertia, kl, kr: the face coefficients left and right of each
    node (zero through a side wall), all shaped as q; d (as q) receives the increments of
    those rows. An x-uniform row gives d = 0 to the bit."""
    n, nk = q.shape
    idx2 = 1.0 / (dx * dx)
    ta, tb, tc, td, cp, zz = np.empty((6, n, nk))  # the systems' rows and work arrays
    for i in prange(n):
        ip = _wrap(i + 1, n)
        im = _wrap(i - 1, n)
        for k in range(k0, k1):
            ta[i, k] = -kl[i, k] * idx2
            tc[i, k] = -kr[i, k] * idx2
            tb[i, k] = m[i, k] / dt + (kl[i, k] + kr[i, k]) * idx2
            qs = q[i, k]
            td[i, k] = (kr[i, k] * (q[ip, k] - qs) - kl[i, k] * (qs - q[im, k])) * idx2
    _solve_rows(ta, tb, tc, td, d, n, periodic, cp, zz, k0, k1)


# ------------------------------------------------------------------------- info vector
# Slots of the float64 ``info`` vector that ``imex_step`` fills (size INFO_SIZE).
INFO_STATUS = 0        # status code of the step (OK, BAD_DENSITY, ...)
INFO_COLUMN = 1        # column i of the first failing cell (on failure)
INFO_CELL = 2          # cell k of the first failing cell / face (on failure)
INFO_AMAX = 3          # max |dw/dt| over the z-faces with mass (with x-motion: all) [g]
INFO_LIMITER = 4       # positivity-limiter activations (cells)
INFO_FLOOR_COUNT = 5   # temperature-floor activations (cells)
INFO_FLOOR_ENERGY = 6  # energy added by the temperature floor [m g sigma] per unit depth
INFO_DT_STABLE = 7     # stability limit of the next step [t0]
INFO_FORCE_BOT = 8     # total bottom-wall force, sum over columns of S_bot dx [m g]
INFO_FORCE_TOP = 9     # total top-wall force [m g]
INFO_FRAC_BOT = 10     # fraction of columns in contact with the bottom wall [1]
INFO_FRAC_TOP = 11     # fraction of columns in contact with the top wall [1]
INFO_CAP = 12          # dense-cap activations (cells, summed over the fixed-point passes)
INFO_NU_MAX = 13       # max nu of the new state [1] (on DENSE: nu of the failing cell)
INFO_CAP_PASSES = 14   # passes of the dense cap's fixed point (1: nothing to cap)
# counters of the remaining safety nets (activations in this step; see NETS)
INFO_EMPTY = 15         # cells below rho_floor whose closures are zeroed (vacuum)
INFO_INERTIA_FLOOR = 16  # faces whose inertia rho_face was raised to rho_floor
INFO_REST = 17          # interior z-faces and x-faces with no mass on either side set to rest
INFO_FRICTION_CAP = 18  # wall faces where Coulomb friction was capped (slip stopped)
INFO_LIMITER_DENSE = 19  # positivity-limiter activations in cells with nu >= 0.01
INFO_NEG_DENSITY = 20   # round-off negative densities (> -1e-12 rho) set to 0
INFO_T_RHS_CLIP = 21    # cells whose explicit T right-hand side was clipped to 0
INFO_MUSCL_DROP = 22    # cells whose deferred MUSCL correction of T was dropped
INFO_LIMITER_NU = 23    # densest cell (nu [1]) the positivity limiter acted in (0: none)
INFO_MUSCL_NU = 24      # densest cell (nu [1]) whose T MUSCL correction was dropped
INFO_ORDER_FALLBACK = 25  # extrap2: cells that kept (part of) their first-order result
INFO_FORCE_LEFT = 26    # total left side-wall force, sum over rows of S_left dz [m g] (0: periodic)
INFO_FORCE_RIGHT = 27   # total right side-wall force [m g]
INFO_FRAC_LEFT = 28     # fraction of rows in contact with the left side wall [1] (0: periodic)
INFO_FRAC_RIGHT = 29    # fraction of rows in contact with the right side wall [1]
INFO_MUSCL_DROP_U = 30  # u-faces whose deferred MUSCL correction was dropped (Courant > 1)
INFO_MUSCL_DROP_W = 31  # w-faces whose deferred x-MUSCL correction was dropped (Courant > 1)
INFO_X_UPWIND_IMPLICIT = 32  # u-, w-faces and T cells whose x-upwind advection was point-implicit
INFO_VACUUM_SPEED = 33  # faces with both sides below nu_vacuum whose speed was bounded
INFO_STRESS_BOUND = 34  # cells whose shear viscosity was bounded by mu |S| <= p (realizability)
INFO_VACUUM_T = 35      # cells below nu_vacuum whose T was bounded (VACUUM_BOUND^2 x the scale)
INFO_SIZE = 36

# Below nu_vacuum (a cell with a thousandth of a grain per grain area and less) the continuum
# has no state to speak of (the pressure is cut off, docs/continuum.md), and in x-resolved
# runs such cells' T and face speeds ran away unchecked (T ~ 1e29 g sigma, u ~ 1e13
# sqrt(g sigma) over ~9 cycles, then a non-finite value: the new wall's waves point at
# Gamma = 2, issue 15). Face speeds there are bounded by VACUUM_BOUND times the larger of
# the fastest face with mass and the free-fall speed of the cell sqrt(2 g H), counted as
# vacuum_speed (group "fringe"). T was left unbounded then (the column's dilute gas is
# routinely hotter than 100x the layer, docs/decisions.md); it is bounded since 2026-12-25:
VACUUM_BOUND = 10.0
# The same for T (2026-12-25): in x-resolved runs the near-vacuum gas's T still ran away
# (1e2 -> 1e8 g sigma within a cycle at nu ~ 1e-9 - 1e-5, 256 x 161 with side walls; the
# stress bound and the draining cell's heating below did not stop it: the run lost its step
# size, 1 000 - 4 000 steps per cycle). Cells below nu_vacuum (rho^{n+1}) get
# T <= VACUUM_BOUND^2 max(the hottest cell with mass at n, 2 g H), counted as vacuum_T
# (group "fringe").

# The Navier-Stokes deviatoric stress tau = mu (2 S - div I) has the eigenvalues +-mu |S|,
# |S|^2 = (du/dx - dw/dz)^2 + (du/dz + dw/dx)^2; the pressure tensor P I - tau of a gas
# (any velocity distribution: its second moment) has non-negative eigenvalues, so
# mu |S| <= P, with P = p + p_jam the model's isotropic pressure. In the Knudsen regime of
# the rarefied gas (mean free path above the cell size) mu ~ sqrt(T) does not fall with
# the density, and the viscous stress passed P there (in nearly every cell below
# nu = 1e-2 of a 256 x 161 run, none above nu = 0.1). mu is bounded to STRESS_BOUND P / |S|
# at the cells (``velocity_gradients``), in the momentum and energy equations alike (the
# heating stays the work of the same stress), counted as stress_bound (group "model": the
# model's viscosity is then min(mu, P / |S|), a constitutive bound that acts in ~10-15 % of
# the cells of a wide run's dilute gas, not a repair of the step). Off by default
# (material.stress_bound, par[P_SBOUND]): it removes the old wall's tension, a viscous normal
# stress above the pressure, and so changes the paper's comparison (docs/continuum.md).
STRESS_BOUND = 1.0

# rows of the side-wall array ``side`` (4, nz) that imex_step fills
SIDE_S_LEFT, SIDE_S_RIGHT, SIDE_CON_LEFT, SIDE_CON_RIGHT = 0, 1, 2, 3

# Every safety net of the step: (name, info slot, group). Groups (docs/continuum.md):
# "vacuum": acts only where rho < rho_floor by construction (no mass to move);
# "fringe": acts in the dilute fringe (the positivity limiter, the dropped T MUSCL
#   correction; the densest cell each acted in is reported, INFO_LIMITER_NU /
#   INFO_MUSCL_NU, and limiter activations at nu >= 0.01 are counted as limiter_dense);
# "net": moves mass, energy or momentum where there is matter - zero in the default runs;
# "model": friction_cap is the stick branch of Coulomb friction (the traction stops the
#   slip, never reverses it), part of the wall model, counted but not budgeted;
#   stress_bound: the realizability bound mu |S| <= p + p_jam of the viscosity (STRESS_BOUND),
#   part of the constitutive model in the rarefied gas, counted but not budgeted;
#   order_fallback: cells of the second-order scheme (``extrap_step``) that kept (part of)
#   their first-order result (a wall contact switch in their column or row, a density
#   correction limited to keep 0 <= rho <= rho_max, or an extrapolated T below the floor):
#   it moves nothing, it lowers the local order; counted, warned past
#   solver.order_fallback_warn (a fraction of cell-steps).
NETS = (
    ("empty_cell", INFO_EMPTY, "vacuum"),
    ("inertia_floor", INFO_INERTIA_FLOOR, "vacuum"),
    ("rest_face", INFO_REST, "vacuum"),
    ("limiter", INFO_LIMITER, "fringe"),
    ("muscl_drop", INFO_MUSCL_DROP, "fringe"),
    ("muscl_drop_u", INFO_MUSCL_DROP_U, "fringe"),
    ("muscl_drop_w", INFO_MUSCL_DROP_W, "fringe"),
    ("x_upwind_implicit", INFO_X_UPWIND_IMPLICIT, "fringe"),
    ("limiter_dense", INFO_LIMITER_DENSE, "fringe"),
    ("vacuum_speed", INFO_VACUUM_SPEED, "fringe"),
    ("vacuum_T", INFO_VACUUM_T, "fringe"),
    ("cap", INFO_CAP, "net"),
    ("negative_density", INFO_NEG_DENSITY, "net"),
    ("T_rhs_clip", INFO_T_RHS_CLIP, "net"),
    ("T_floor", INFO_FLOOR_COUNT, "net"),
    ("friction_cap", INFO_FRICTION_CAP, "model"),
    ("stress_bound", INFO_STRESS_BOUND, "model"),
    ("order_fallback", INFO_ORDER_FALLBACK, "model"),
)


# The phase functions are inlined into imex_step by numba (inline="always"): compiled as
# separate calls the step is about 8 % slower (their array arguments may alias, so LLVM
# keeps reloads). Each can still be called on its own (tests, diagnostics).

# ------------------------------------------------------------------------- 1. closures
@njit(cache=True, inline="always", fastmath=FASTMATH)
def closure_fields(rho, T, par, cl, info):
    """Closures at every cell from (rho [m/sigma^2], T [g sigma]) into cl (8, nx, nz).

    Slots as ``cell_closures``: p, p_jam [m g/sigma], c^2 = dp/drho [g sigma], lambda, mu,
    kappa [m/t0], gamma/T [m/(sigma^2 t0)], e [1]. Empty cells (rho < rho_floor) get no
    pressure and no transport (slots 0-6 zero, e = 1). A cell at nu >= nu_c (no state of
    the model; the closures diverge there) writes DENSE, i, k and nu to info and stops.
    Returns (status, number of empty cells).
    """
    nx, nz = rho.shape
    rfl = par[P_RHOFLOOR]
    rho_c = par[P_NUC] * 4.0 / PI
    # columns in parallel (prange); per-column counts and the first dense cell, summed and
    # searched serially afterwards (results do not depend on the thread count)
    emp = np.zeros(nx)
    bad = np.full(nx, -1, dtype=np.int64)
    for i in prange(nx):
        e = 0.0
        for k in range(nz):
            if rho[i, k] < rfl:  # empty cell: no pressure, no transport
                for q in range(7):
                    cl[q, i, k] = 0.0
                cl[7, i, k] = 1.0
                e += 1.0
                continue
            if not rho[i, k] < rho_c:
                bad[i] = k
                break
            c0, c1, c2, c3, c4, c5, c6, c7 = closures_of_cell(rho[i, k], T[i, k], par)
            cl[0, i, k] = c0
            cl[1, i, k] = c1
            cl[2, i, k] = c2
            cl[3, i, k] = c3
            cl[4, i, k] = c4
            cl[5, i, k] = c5
            cl[6, i, k] = c6
            cl[7, i, k] = c7
        emp[i] = e
    empty = 0.0
    for i in range(nx):
        if bad[i] >= 0:
            kb = bad[i]
            info[INFO_STATUS] = DENSE
            info[INFO_COLUMN] = i
            info[INFO_CELL] = kb
            info[INFO_NU_MAX] = 0.25 * PI * rho[i, kb]
            return DENSE, empty
        empty += emp[i]
    return OK, empty


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _corner_viscosity(mu, i, im, k, has_x):
    """The viscosity at the corner (i-1/2, k-1/2) [m/t0]: the harmonic mean of its four cells
    (im = the column left of i), of its two cells when nx == 1."""
    if has_x:
        return _harm(_harm(mu[im, k - 1], mu[i, k - 1]), _harm(mu[im, k], mu[i, k]))
    return _harm(mu[i, k - 1], mu[i, k])


@njit(cache=True, inline="always", fastmath=FASTMATH)
def velocity_gradients(u, w, mu, p, pj, par, dudx, dwdz, mu_c, dudz_c, dwdx_c, info):
    """Velocity gradients of step n [1/t0], the realizability bound of the shear viscosity
    and the corner viscosities [m/t0].

    dudx, dwdz at cells (nx, nz); du/dz and dw/dx at the corners (i-1/2, k-1/2), shape
    (nx, nz+1), left untouched (zero) at the walls k = 0, nz. dudx and dwdx_c are left
    untouched (zero) when nx == 1. Then mu (cells, in place) is bounded so that the
    deviatoric stress mu |S| (|S|^2 = (du/dx - dw/dz)^2 + the mean over the cell's four
    corners of (du/dz + dw/dx)^2) does not exceed the pressure p + p_jam: the pressure
    tensor (p + p_jam) I - tau keeps non-negative eigenvalues (``STRESS_BOUND``; counted in
    INFO_STRESS_BOUND). mu_c is the harmonic mean of the (bounded) four cells.
    """
    nx, nz = mu.shape
    dx = par[P_DX]
    dz = par[P_DZ]
    has_x = nx > 1
    xw = par[P_XWALL] >= 0.0
    for i in prange(nx):
        ip = i + 1 if xw else (i + 1) % nx
        for k in range(nz):
            if has_x:
                dudx[i, k] = (u[ip, k] - u[i, k]) / dx
            dwdz[i, k] = (w[i, k + 1] - w[i, k]) / dz

    # corner quantities at (i-1/2, k-1/2): shape (nx, nz+1); walls at k = 0, nz, and with
    # side walls at i = 0 (left; the right wall's corners i = nx are not stored): zero there
    # (mu_c in the same pass when the viscosity is not bounded; after the bound when it is)
    sbound = par[P_SBOUND] > 0.0
    for i in prange(nx):
        im = (i - 1) % nx
        if xw and i == 0:
            continue
        for k in range(1, nz):
            dudz_c[i, k] = (u[i, k] - u[i, k - 1]) / dz
            if has_x:
                dwdx_c[i, k] = (w[i, k] - w[im, k]) / dx
            if not sbound:
                mu_c[i, k] = _corner_viscosity(mu, i, im, k, has_x)
    if sbound:
        # realizability (Model.stress_bound): mu |S| <= p + p_jam at every cell (the
        # corners of cell i are i and i + 1, the right side wall's corner i + 1 = nx not
        # stored: zero, as corner 0 of the left wall)
        cnt = np.zeros(nx)
        for i in prange(nx):
            ip = (i + 1) % nx
            for k in range(nz):
                m = mu[i, k]
                if m <= 0.0:
                    continue
                g1 = dudz_c[i, k] + dwdx_c[i, k]
                g2 = dudz_c[ip, k] + dwdx_c[ip, k]
                g3 = dudz_c[i, k + 1] + dwdx_c[i, k + 1]
                g4 = dudz_c[ip, k + 1] + dwdx_c[ip, k + 1]
                e = dudx[i, k] - dwdz[i, k]
                s2 = e * e + 0.25 * (g1 * g1 + g2 * g2 + g3 * g3 + g4 * g4)
                pb = STRESS_BOUND * (p[i, k] + pj[i, k])
                if m * m * s2 > pb * pb:
                    mu[i, k] = pb / math.sqrt(s2)
                    cnt[i] += 1.0
        for i in range(nx):
            info[INFO_STRESS_BOUND] += cnt[i]
        for i in prange(nx):
            im = (i - 1) % nx
            if xw and i == 0:
                continue
            for k in range(1, nz):
                mu_c[i, k] = _corner_viscosity(mu, i, im, k, has_x)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def x_face_densities(rho, u, par, rhx):
    """The MUSCL x-face densities, upwind by the signs of u [sqrt(g sigma)], into rhx
    (nxu, nz) [m/sigma^2]; zero at the side walls, nothing written with nx == 1. With u^n
    (once per step) they are the advection weights of ``x_momentum`` and the face
    densities of the implicit x-pressure (``x_implicit_u``); with the new u, those of the
    mass update's x-fluxes."""
    nx, nz = rho.shape
    if nx == 1:
        return
    xw = par[P_XWALL] >= 0.0
    rlim = _x_limiter(int(par[P_RLIM]))
    wallup = par[P_WALLUP] > 0.0
    # the neighbour indices once per face, not per cell (a helper per cell took 2.5x the
    # time, /tmp probe of 2026-12-22)
    for f in prange(rhx.shape[0]):
        if xw:
            if f == 0 or f == nx:
                for k in range(nz):
                    rhx[f, k] = 0.0
                continue
            for k in range(nz):
                rhx[f, k] = _muscl(rho[f - 2, k] if f >= 2 else 0.0, rho[f - 1, k], rho[f, k],
                                   rho[f + 1, k] if f + 1 < nx else 0.0, u[f, k],
                                   f >= 2, f + 1 < nx, rlim, wallup)
            continue
        i2 = _wrap(f - 2, nx)
        im = _wrap(f - 1, nx)
        i1 = _wrap(f + 1, nx)
        for k in range(nz):
            rhx[f, k] = _muscl(rho[i2, k], rho[im, k], rho[f, k], rho[i1, k], u[f, k],
                               True, True, rlim, wallup)


# ------------------------------------------------------------------------- 2. u momentum
@njit(cache=True, inline="always", fastmath=FASTMATH)
def x_momentum(rho, u, w, dt, gx, par, p, pj, lam, mu, dudx, dwdz, mu_c, dwdx_c,
               con_bot, con_top, u_n, info, rhx):
    """x-momentum: u^n [sqrt(g sigma)] -> u_n over dt [t0] under body force gx [g].

    Explicit x-stresses (P_xx at cells, shear at corners) and x-advection (its first-order
    part point-implicit where unstable, ``_x_upwind``); implicit
    z-viscous term and z-advection (one tridiagonal system per face column, solved
    batched, ``_solve_cols``); Jenkins wall friction mu_w p_w opposing slip in the wall
    cells, only where the wall is in contact in this step (con_bot / con_top from
    ``wall_projection_cols``, so z_momentum runs first), with p_w the wall cell's normal
    stress p + p_jam; the u-face between columns i-1 and i takes half from each column
    in contact. The traction is capped where it would reverse the slip in one step
    (Coulomb stick, counted). With nx == 1 there is no x-motion: u_n = 0. rhx (nxu, nz):
    the x-face densities of the mass update with the signs of u^n (``x_face_densities``).
    """
    nx, nz = rho.shape
    dx = par[P_DX]
    dz = par[P_DZ]
    rfl = par[P_RHOFLOOR]
    muw = par[P_MUW]
    has_x = nx > 1
    xw = par[P_XWALL] >= 0.0
    nxu = u.shape[0]  # nx, or nx + 1 between side walls
    if has_x:
        # explicit P_xx at cells
        # (with par[P_XIMP] the (lambda + mu) du/dx part is implicit: ``x_implicit_u``)
        vis = 0.0 if par[P_XIMP] > 0.0 else 1.0
        Pxx = np.empty((nx, nz))
        for i in prange(nx):
            for k in range(nz):
                Pxx[i, k] = p[i, k] + pj[i, k] - vis * (lam[i, k] + mu[i, k]) * dudx[i, k] \
                    - (lam[i, k] - mu[i, k]) * dwdz[i, k]
        # faces in parallel, each with its own work arrays and counters (summed serially)
        cnt = np.zeros((nxu, 4))  # inertia floor, friction cap, MUSCL dropped, implicit upwind
        # tridiagonal work rows, one per face (allocated once per step, not per face)
        wa = np.empty((nxu, nz))
        wb = np.empty((nxu, nz))
        wc = np.empty((nxu, nz))
        wd = np.empty((nxu, nz))
        wx = np.empty((nxu, nz))
        # each face's mass flux and each node's x-slope of u once (every face uses its own
        # and its neighbours' values: four and three evaluations per face before)
        Fu = np.empty((nxu, nz))  # x-face mass fluxes with u^n (zero at the side walls)
        Su = np.empty((nxu, nz))  # van Leer x-slopes of u^n at the u nodes
        for i in prange(nxu):
            wall_face = xw and (i == 0 or i == nx)
            for k in range(nz):
                Fu[i, k] = 0.0 if wall_face else rhx[i, k] * u[i, k]
        _x_slopes(u, Su, not xw)
        for i in prange(nxu):
            if xw and (i == 0 or i == nx):
                continue  # the side-wall faces: set by x_walls
            ta = wa[i]
            tb = wb[i]
            tc = wc[i]
            td = wd[i]
            sz = wx[i]  # z-slopes of this face's u column
            _z_slopes(u, i, sz)
            im = (i - 1) % nx  # cell left of face i (face i-1 with side walls: i >= 1)
            ip = i + 1 if xw else (i + 1) % nx  # next face
            il = i - 1 if xw else im  # previous face
            for k in range(nz):
                rf = 0.5 * (rho[im, k] + rho[i, k])
                if rf < rfl:
                    rf = rfl
                    cnt[i, 0] += 1.0
                # explicit shear part at corners (dw/dx), top corner k+1, bottom corner k
                sx_top = -mu_c[i, k + 1] * dwdx_c[i, k + 1]
                sx_bot = -mu_c[i, k] * dwdx_c[i, k]
                force = -(Pxx[i, k] - Pxx[im, k]) / dx - (sx_top - sx_bot) / dz + rf * gx
                # advection, mass-flux-weighted upwind (vacuum carries no momentum):
                # x explicit with the cell-centred x mass fluxes (zero through a side wall),
                # z implicit with corner fluxes; both with a deferred MUSCL correction of the
                # flux form d(F u)/dx - u dF/dx (van Leer slopes), as w in z: second order
                uu = u[i, k]
                fr_ = 0.5 * (Fu[ip, k] + Fu[i, k])
                fl_ = 0.5 * (Fu[i, k] + Fu[il, k])
                # first-order upwind x-advection (point-implicit where the explicit form
                # is unstable, ``_x_upwind``)
                advx, xin, xdiag, imp = _x_upwind(fr_, fl_, uu, u[ip, k], u[il, k], dx, dt, rf)
                if imp:
                    cnt[i, 3] += 1.0
                ft_ = 0.0
                fb_ = 0.0
                if k + 1 < nz:
                    ft_ = 0.25 * ((rho[im, k] + rho[im, k + 1]) * w[im, k + 1]
                                  + (rho[i, k] + rho[i, k + 1]) * w[i, k + 1])
                if k >= 1:
                    fb_ = 0.25 * ((rho[im, k - 1] + rho[im, k]) * w[im, k]
                                  + (rho[i, k - 1] + rho[i, k]) * w[i, k])
                # the explicit deferred correction is stable only where none of its mass
                # fluxes moves more than the face's own mass in the step (Courant number
                # dt |F| / (rf dx or dz) <= 1). The corner fluxes are means of the
                # neighbouring rows' and columns' fluxes: in a near-vacuum row under a dense
                # one (the floor row after take-off) they exceed rf dz / dt by 1e4-1e5 and
                # the correction gave |u| ~ 10 in one step (issue 15). There it is dropped
                # (first-order upwind, implicit in z; counted as muscl_drop_u, "fringe").
                keep = (dt * max(abs(fr_), abs(fl_)) <= rf * dx
                        and dt * max(abs(ft_), abs(fb_)) <= rf * dz)
                cax = 0.5 * Su[i, k] if fr_ > 0.0 else -0.5 * Su[ip, k]
                cbx = 0.5 * Su[il, k] if fl_ > 0.0 else -0.5 * Su[i, k]
                corr = (fr_ * cax - fl_ * cbx) / dx
                dropped = False  # counted only where the dropped correction is not zero
                if keep:
                    advx += corr
                else:
                    dropped = corr != 0.0
                # implicit z viscous + advection: rf/dt u' - d/dz(mu_c du'/dz) + upwind
                mt = mu_c[i, k + 1] if k + 1 < nz else 0.0
                mb = mu_c[i, k] if k >= 1 else 0.0
                at = -min(ft_, 0.0) / dz
                ab = max(fb_, 0.0) / dz
                if k + 1 < nz:
                    cz = 0.5 * sz[k] if ft_ > 0.0 else -0.5 * sz[k + 1]
                    corr = ft_ * cz / dz
                    if keep:
                        advx += corr
                    elif corr != 0.0:
                        dropped = True
                if k >= 1:
                    cz = 0.5 * sz[k - 1] if fb_ > 0.0 else -0.5 * sz[k]
                    corr = fb_ * cz / dz
                    if keep:
                        advx -= corr
                    elif corr != 0.0:
                        dropped = True
                if dropped:
                    cnt[i, 2] += 1.0
                ta[k] = -mb / (dz * dz) - ab
                tc[k] = -mt / (dz * dz) - at
                tb[k] = rf / dt + (mb + mt) / (dz * dz) + at + ab + xdiag
                td[k] = rf / dt * uu + force - advx + xin
                # wall friction (Jenkins, flat wall): |traction| = mu_w p_w opposing slip
                if muw > 0.0 and (k == 0 or k == nz - 1):
                    con = con_bot if k == 0 else con_top
                    pw = 0.5 * (con[im] * (p[im, k] + pj[im, k]) + con[i] * (p[i, k] + pj[i, k]))
                    fr = muw * pw / dz
                    cap = rf * abs(uu) / dt
                    if fr > cap:
                        fr = cap
                        cnt[i, 1] += 1.0
                    td[k] -= fr * (1.0 if uu > 0.0 else -1.0)
        # the face columns' systems, batched (the side-wall faces 0 and nx: x_walls)
        _solve_cols(wa, wb, wc, wd, u_n, nz, 1 if xw else 0, nx if xw else nxu)
        for i in range(nxu):
            info[INFO_INERTIA_FLOOR] += cnt[i, 0]
            info[INFO_FRICTION_CAP] += cnt[i, 1]
            info[INFO_MUSCL_DROP_U] += cnt[i, 2]
            info[INFO_X_UPWIND_IMPLICIT] += cnt[i, 3]
    else:
        for k in range(nz):
            u_n[0, k] = 0.0


@njit(cache=True, inline="always", fastmath=FASTMATH)
def x_walls(rho, u, dt, gx, par, p, pj, lam, mu, dudx, dwdz, side, u_n, info):
    """Side walls (par[P_XWALL] >= 0; nothing when x is periodic): the normal condition of
    each wall row k, decided before z_momentum so that the step's contact sets the side
    friction and energy loss, as the floor's does.

    The wall face's row is the x-momentum balance of the half cell next to the wall with
    zero wall stress, the mirror of the z wall rows: u' (rho/dt + 2 eta/dx^2) = rho/dt u
    + rho gx -+ 2 Q/dx, with P_xx = Q + eta (u_wall - u_next)/(+-dx) of the wall cell, eta =
    lambda + mu: the wall face's own part of the normal viscous stress implicit (as in z),
    the rest explicit at step n. NoPenetrationWall (mode 0): always
    clamped to u = 0. CavitationWall (1): kept (released) unless it moves fluid into the
    wall, then clamped. Writes u_n at faces 0 and nx [sqrt(g sigma)], and ``side`` (4, nz):
    S_left, S_right = the wall's force on the fluid along its inward normal per unit wall
    length [m g / sigma] (the residual of the free row times dx/2; 0 when released) and
    con_left, con_right (1 contact, 0 released).
    """
    mode = par[P_XWALL]
    if mode < 0.0:
        return
    nx, nz = rho.shape
    dx = par[P_DX]
    rfl = par[P_RHOFLOOR]
    cnt = np.zeros(nz)
    for k in prange(nz):
        for s in range(2):
            c = 0 if s == 0 else nx - 1   # wall cell
            f = 0 if s == 0 else nx       # wall face
            sgn = -1.0 if s == 0 else 1.0  # outward normal of the wall (x component)
            eta = lam[c, k] + mu[c, k]
            fn = 1 if s == 0 else nx - 1  # the next face inside
            # P_xx without the wall face's own velocity: P_xx = Q - sgn eta u_wall / dx
            Q = p[c, k] + pj[c, k] + sgn * eta * u[fn, k] / dx - (lam[c, k] - mu[c, k]) * dwdz[c, k]
            r = rho[c, k]
            if r <= rfl:
                r = rfl
                cnt[k] += 1.0
            d = r / dt * u[f, k] + r * gx + sgn * 2.0 * Q / dx
            uf = d / (r / dt + 2.0 * eta / (dx * dx))
            if mode == WALL_NO_PENETRATION or sgn * uf > 0.0:
                u_n[f, k] = 0.0
                side[SIDE_S_LEFT + s, k] = sgn * d * 0.5 * dx
                side[SIDE_CON_LEFT + s, k] = 1.0
            else:
                u_n[f, k] = uf
                side[SIDE_S_LEFT + s, k] = 0.0
                side[SIDE_CON_LEFT + s, k] = 0.0
    for k in range(nz):
        info[INFO_INERTIA_FLOOR] += cnt[k]


@njit(cache=True, inline="always", fastmath=FASTMATH)
def rest_empty_x_faces(rho, u_n, par, info):
    """x-faces with no mass on either side (rho_im + rho_i < 2 rho_floor) are set to rest,
    as ``z_momentum`` does for z-faces (counted in INFO_REST, group "vacuum").

    Without it such a face has the inertia floor rho_floor only, while its explicit
    x-advection is weighted by the mass fluxes of the neighbouring *rows'* cells: one step
    then gave u ~ 4e4 sqrt(g sigma) in vacuum and, through the shear heating of the
    adjacent dense cells, T ~ 1e6 (the seed-319 blow-up, issue 11).
    """
    nx, nz = rho.shape
    if nx == 1:
        return
    rfl = par[P_RHOFLOOR]
    walls = par[P_XWALL] >= 0.0  # side walls: faces 0 and nx belong to ``x_walls``
    for i in range(1 if walls else 0, nx):
        im = i - 1 if walls else (i - 1) % nx
        for k in range(nz):
            if rho[im, k] + rho[i, k] < 2.0 * rfl:
                if u_n[i, k] != 0.0:
                    info[INFO_REST] += 1.0
                u_n[i, k] = 0.0


@njit(cache=True, inline="always", fastmath=FASTMATH)
def free_fall_T(nz, dz):
    """2 g H [g sigma] (g = 1), H = nz dz the cell height [sigma]: the square of the free-fall
    speed over the cell, the scale of the near-vacuum bounds (VACUUM_BOUND) of the face speeds
    (its square root) and of T."""
    return 2.0 * nz * dz


@njit(cache=True, inline="always", fastmath=FASTMATH)
def bound_vacuum_speeds(rho, u_n, w_n, par, info):
    """Faces whose two cells are both below nu_vacuum (rho^n; the side-wall faces and the
    floor and lid faces excluded, they have one cell) get |u_n|, |w_n| bounded by
    VACUUM_BOUND max(the fastest face with mass, sqrt(2 g H)) of the same component, H the
    cell height [sigma]; counted in INFO_VACUUM_SPEED."""
    nx, nz = rho.shape
    rho_v = par[P_NUV] * 4.0 / PI
    walls = par[P_XWALL] >= 0.0
    vfree = math.sqrt(free_fall_T(nz, par[P_DZ]))  # free-fall speed over the cell height
    wm = np.zeros(nx)
    um = np.zeros(nx)
    for i in prange(nx):
        im = i - 1 if walls else (i - 1) % nx
        for k in range(1, nz):
            if (rho[i, k - 1] >= rho_v or rho[i, k] >= rho_v) and abs(w_n[i, k]) > wm[i]:
                wm[i] = abs(w_n[i, k])
        if nx > 1 and not (walls and i == 0):
            for k in range(nz):
                if (rho[im, k] >= rho_v or rho[i, k] >= rho_v) and abs(u_n[i, k]) > um[i]:
                    um[i] = abs(u_n[i, k])
    wb = vfree
    ub = vfree
    for i in range(nx):
        wb = max(wb, wm[i])
        ub = max(ub, um[i])
    wb *= VACUUM_BOUND
    ub *= VACUUM_BOUND
    cnt = np.zeros(nx)
    for i in prange(nx):
        im = i - 1 if walls else (i - 1) % nx
        for k in range(1, nz):
            if rho[i, k - 1] < rho_v and rho[i, k] < rho_v and abs(w_n[i, k]) > wb:
                w_n[i, k] = wb if w_n[i, k] > 0.0 else -wb
                cnt[i] += 1.0
        if nx > 1 and not (walls and i == 0):
            for k in range(nz):
                if rho[im, k] < rho_v and rho[i, k] < rho_v and abs(u_n[i, k]) > ub:
                    u_n[i, k] = ub if u_n[i, k] > 0.0 else -ub
                    cnt[i] += 1.0
    for i in range(nx):
        info[INFO_VACUUM_SPEED] += cnt[i]


@njit(cache=True, inline="always", fastmath=FASTMATH)
def x_implicit_u(rho, u, w_n, Rh, dt, par, c2, lam, mu, u_n, side, rhx):
    """Implicit x-pressure increment and x-normal viscous stress of u (par[P_XIMP] = 1,
    nx > 1), a tridiagonal system per row after the column solves of ``x_momentum``
    (splitting, first order in dt as the step): with u* = u_n on entry [sqrt(g sigma)],

        rf (u' - u*) / dt = -d/dx [ -c^2 dt d(rho_f u')/dx - (lambda + mu) du'/dx ],

    the x-part of the linearised pressure p^{n+1} = p^n + c^2 (rho^{n+1} - rho^n) of
    ``z_momentum`` (rho_f: the mass update's MUSCL face density with the signs of u^n,
    zero through a side wall) and the x-normal viscous stress (which ``x_momentum`` then
    leaves out of its explicit P_xx). Solved in delta form for u' - u*: an x-uniform u*
    gives a zero right-hand side and so the same bits (the x-uniform fast path). Periodic
    x: one cyclic system of nx faces; side walls: the nx - 1 interior faces, the wall
    faces as ``x_walls`` set them; in the rows in contact the side-wall force (``side``)
    then takes the wall cell's implicit P_xx (the residual of the free wall row with the
    new velocity of the next face, as ``wall_projection_cols`` gives the floor's). No
    x-acoustic or x-diffusive step limit is then needed. rhx: as ``x_momentum``'s.
    """
    nx, nz = rho.shape
    if nx == 1 or par[P_XIMP] <= 0.0:
        return
    dx = par[P_DX]
    rfl = par[P_RHOFLOOR]
    xw = par[P_XWALL] >= 0.0
    n = nx - 1 if xw else nx  # unknowns
    o = 1 if xw else 0  # the face of unknown 0
    idx2 = 1.0 / (dx * dx)
    dzi = 1.0 / par[P_DZ]
    # the density change the z-fluxes of this step make (w_n, Rh of z_momentum), c^2 dt
    # dF_z/dz per cell (pzc, pzm below): a known part of the pressure increment, so the row
    # sees the whole predicted compression of a cell, not its x part only. Computed where
    # used (a whole-grid array and parallel loop for it, or a per-row buffer, made the wide
    # step 30-45 % slower, benchmarks/wide.py); the difference of two equal cells is taken
    # as 0 explicitly, since fastmath's contraction (fma) made it 5e-19 and an x-uniform
    # state no longer kept u = 0
    # the systems of all rows at once, node j of row k at [j, k] (``thomas_rows``): the
    # assembly and the sweeps run along the rows' contiguous axis
    ta, tb, tc, td, tx, cp, zz = np.empty((7, n, nz))  # the systems' rows and work arrays
    for j in prange(n):
        f = j + o
        fm = f - 1 if xw else _wrap(f - 1, nx)  # previous face = the cell left of f
        fp = f + 1 if xw else _wrap(f + 1, nx)  # next face
        im = fm
        ic = f
        for k in range(nz):
            rf = 0.5 * (rho[im, k] + rho[ic, k])
            if rf < rfl:
                rf = rfl
            ec = lam[ic, k] + mu[ic, k]
            em = lam[im, k] + mu[im, k]
            ac = dt * c2[ic, k]
            am = dt * c2[im, k]
            ku = ac * rhx[fp, k] + ec
            kd = ac * rhx[f, k] + ec
            lu = am * rhx[f, k] + em
            ld = am * rhx[fm, k] + em
            ta[j, k] = -ld * idx2
            tc[j, k] = -ku * idx2
            tb[j, k] = rf / dt + (kd + lu) * idx2
            us = u_n[f, k]
            usp = u_n[fp, k]
            usm = u_n[fm, k]
            pzc = ac * (Rh[ic, k + 1] * w_n[ic, k + 1] - Rh[ic, k] * w_n[ic, k]) * dzi
            pzm = am * (Rh[im, k + 1] * w_n[im, k + 1] - Rh[im, k] * w_n[im, k]) * dzi
            dpz = 0.0 if pzc == pzm else pzc - pzm
            td[j, k] = ((ac * (rhx[fp, k] * usp - rhx[f, k] * us) + ec * (usp - us))
                        - (am * (rhx[f, k] * us - rhx[fm, k] * usm) + em * (us - usm))) * idx2 \
                + dpz / dx
    _solve_rows(ta, tb, tc, td, tx, n, not xw, cp, zz, 0, nz)
    for j in prange(n):
        for k in range(nz):
            u_n[j + o, k] += tx[j, k]
    if xw:
        # the wall rows' force with the implicit P_xx of the wall cell: x_walls took
        # Q = P_xx with eta u^n of the next face; now (eta + c^2 dt rho_f) u' of it
        for k in range(nz):
            for s in range(2):
                if side[SIDE_CON_LEFT + s, k] > 0.5:
                    c = 0 if s == 0 else nx - 1
                    fn = 1 if s == 0 else nx - 1
                    sgn = -1.0 if s == 0 else 1.0
                    eta = lam[c, k] + mu[c, k]
                    side[SIDE_S_LEFT + s, k] += sgn * ((eta + dt * c2[c, k] * rhx[fn, k]) * u_n[fn, k]
                                                       - eta * u[fn, k]) / dx \
                        - dt * c2[c, k] * (Rh[c, k + 1] * w_n[c, k + 1] - Rh[c, k] * w_n[c, k]) * dzi


@njit(cache=True, inline="always", fastmath=FASTMATH)
def x_implicit_w(rho, dt, par, mu_c, w_n):
    """Implicit x-shear viscous term d/dx(mu dw/dx) of w (par[P_XIMP] = 1, nx > 1), a
    tridiagonal system per interior z-face row after the column solves of ``z_momentum``
    (which then leaves it out of its explicit x-shear): rf (w' - w*) / dt =
    d/dx(mu_c dw'/dx), corner viscosities mu_c (zero at the side walls), in delta form
    (x-uniform w* unchanged to the bit). Faces with no mass on either side stay at rest;
    the wall faces (k = 0, nz) keep the wall projection's values.
    """
    nx, nz = rho.shape
    if nx == 1 or par[P_XIMP] <= 0.0:
        return
    dx = par[P_DX]
    rfl = par[P_RHOFLOOR]
    xw = par[P_XWALL] >= 0.0
    nf = nz + 1
    m = np.empty((nx, nf))
    kl = np.empty((nx, nf))
    kr = np.empty((nx, nf))
    dw = np.empty((nx, nf))
    for i in prange(nx):
        ir = _wrap(i + 1, nx)
        for k in range(1, nz):
            rf = 0.5 * (rho[i, k - 1] + rho[i, k])
            m[i, k] = rf if rf > rfl else rfl
            kl[i, k] = mu_c[i, k]  # corner (i, k): zero at the left side wall
            kr[i, k] = 0.0 if (xw and i == nx - 1) else mu_c[ir, k]
    _x_diffusion_rows(w_n, m, kl, kr, dt, dx, not xw, 1, nz, dw)
    for i in prange(nx):
        for k in range(1, nz):
            if rho[i, k - 1] + rho[i, k] >= 2.0 * rfl:
                w_n[i, k] += dw[i, k]


# ------------------------------------------------------------------------- 3. w momentum
@njit(cache=True, inline="always", fastmath=FASTMATH)
def _solve_cols_clamped(ta, tb, tc, td, tx, n, i0, i1, clamp, cb, ct, cw, dw):
    """``_solve_cols`` with ``thomas_cols_clamped`` (a..d left as they are, cw, dw the work
    arrays; the clamps of cb, ct when clamp > 0): blocks of COL_BLOCK columns in parallel."""
    nb = (i1 - i0 + COL_BLOCK - 1) // COL_BLOCK
    for bl in prange(nb):
        b0 = i0 + bl * COL_BLOCK
        b1 = min(b0 + COL_BLOCK, i1)
        thomas_cols_clamped(ta, tb, tc, td, tx, n, b0, b1, clamp, cb, ct, cw, dw)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def wall_projection_cols(a_, b_, c_, d_, x_, nz, dz, mode_bot, mode_top,
                         S_bot, S_top, con_bot, con_top, A, B):
    """The normal-velocity wall condition of every column: solve the w systems (rows
    0..nz of column i in row i of the (nx, nz+1) arrays, assembled with free wall rows,
    i.e. zero wall stress) into x_ [sqrt(g sigma)].

    NoPenetrationWall: the wall face is always clamped to w = 0. CavitationWall
    (unilateral contact): the free solution is kept (released) unless it moves fluid into
    the wall, then the face is clamped (contact). The wall force per unit wall length
    [m g / sigma] is the residual of the free wall row times dz/2, written to S_bot[i] /
    S_top[i] along the inward normal (0 when released); con_bot[i] / con_top[i] = 1 in
    contact, 0 released. a_..d_ are left as assembled; A, B (shaped as them) are work
    arrays. The free systems are solved in batches of COL_BLOCK columns
    (``thomas_cols_clamped``, the blocks in parallel), then, if any column is clamped, all
    systems again with their columns' clamps (a column without one gets the bits of its
    free solve again); the assembled systems are not copied (A, B: the eliminated
    coefficients)."""
    nx = a_.shape[0]
    nf = nz + 1
    fix_b = mode_bot == WALL_NO_PENETRATION
    fix_t = mode_top == WALL_NO_PENETRATION
    free = not (fix_b and fix_t)
    if free:
        _solve_cols_clamped(a_, b_, c_, d_, x_, nf, 0, nx, 0.0, con_bot, con_top, A, B)
    clamped = False
    for i in range(nx):
        fb = fix_b or x_[i, 0] < 0.0
        ft = fix_t or x_[i, nz] > 0.0
        con_bot[i] = 1.0 if fb else 0.0
        con_top[i] = 1.0 if ft else 0.0
        if fb or ft:
            clamped = True
    if clamped:
        _solve_cols_clamped(a_, b_, c_, d_, x_, nf, 0, nx, 1.0, con_bot, con_top, A, B)
    for i in range(nx):
        # wall forces: residual of the free wall rows (per-volume rows times dz/2)
        if con_bot[i] > 0.5:
            x_[i, 0] = 0.0
            S_bot[i] = (b_[i, 0] * x_[i, 0] + c_[i, 0] * x_[i, 1] - d_[i, 0]) * 0.5 * dz
        else:
            S_bot[i] = 0.0
        if con_top[i] > 0.5:
            x_[i, nz] = 0.0
            S_top[i] = -(b_[i, nz] * x_[i, nz] + a_[i, nz] * x_[i, nz - 1] - d_[i, nz]) * 0.5 * dz
        else:
            S_top[i] = 0.0


@njit(cache=True, inline="always", fastmath=FASTMATH)
def z_momentum(rho, u, w, dt, gz, par, mode_bot, mode_top, p, pj, c2, lam, mu, dudx,
               mu_c, dudz_c, dwdx_c, Rh, w_n, S_bot, S_top, con_bot, con_top, info, side):
    """z-momentum: w^n [sqrt(g sigma)] -> w_n over dt [t0] under body force gz [g].

    Explicit forces (gravity, shear, x-advection - point-implicit where unstable,
    ``_x_upwind`` - explicit part of P_zz); implicit
    (lambda+mu) normal viscous stress, z-advection and linearised pressure
    p^{n+1} = p^n + c^2 (rho^{n+1} - rho^n); the wall rows by ``wall_projection_cols``.
    Also fills Rh (nx, nz+1): the upwind-biased face densities [m/sigma^2] of the mass
    flux (zero at the walls), and the wall outputs S_*, con_* (see ``wall_projection_cols``).
    Faces with no mass on either side are set to
    rest. Between side walls (``x_walls`` first) the x-shear and the x mass flux vanish at
    the walls, and the walls' Jenkins friction mu_w p_w acts on w of the wall columns in
    the rows in contact (``side``). Returns max |w_n - w| / dt [g] over the faces with mass
    (nu >= nu_vacuum on either side) and over every face.
    """
    nx, nz = rho.shape
    dx = par[P_DX]
    dz = par[P_DZ]
    rfl = par[P_RHOFLOOR]
    muw = par[P_MUW]
    has_x = nx > 1
    xw = par[P_XWALL] >= 0.0
    nf = nz + 1
    rlim = int(par[P_RLIM])  # density face limiter (solver.density_limiter)
    wallup = par[P_WALLUP] > 0.0  # donor value at wall-adjacent faces (solver.wall_face_density)
    rho_v = par[P_NUV] * 4.0 / PI  # nu_vacuum as a density
    wvis = 0.0 if par[P_XIMP] > 0.0 else 1.0  # explicit x-shear of w (else ``x_implicit_w``)
    # columns in parallel, each with its own work arrays; counters and max |dw/dt| per
    # column, combined serially afterwards
    cnt = np.zeros((nx, 5))  # inertia floor, rest faces, friction cap, x MUSCL dropped, implicit upwind
    amx = np.zeros(nx)  # over the faces with mass
    # work rows, one per column (allocated once per step, not per column)
    wk = np.empty((9, nx, nf))  # a, b, c, d, x, P_zz explicit, eta, 2 for the wall projection
    sws = np.empty((nx, nf))  # written in full (faces 0..nz)
    swx = np.empty((nx, nf))  # van Leer x-slopes of w at the z-faces, once (four uses per face)
    if has_x:
        _x_slopes(w, swx, not xw)
    for i in prange(nx):
        ta = wk[0, i]
        tb = wk[1, i]
        tc = wk[2, i]
        td = wk[3, i]
        tx = wk[4, i]
        im = (i - 1) % nx
        ip = (i + 1) % nx
        right_wall = xw and i == nx - 1  # face/corner ip is the right side wall
        isl = max(i - 1, 0) if xw else im  # the slope nodes left and right (one-sided at
        isr = min(i + 1, nx - 1) if xw else ip  # a side wall, as ``_x_slopes``)
        # explicit part of P_zz at cells
        Pe = wk[5, i]
        eta = wk[6, i]
        for k in range(nz):
            Pe[k] = p[i, k] + pj[i, k] - (lam[i, k] - mu[i, k]) * dudx[i, k]
            eta[k] = lam[i, k] + mu[i, k]
        rh = Rh[i]  # face densities of the mass flux (upwind-biased), zero at walls
        rh[0] = 0.0
        rh[nz] = 0.0
        for k in range(1, nz):
            rh[k] = _muscl(rho[i, k - 2] if k >= 2 else 0.0, rho[i, k - 1], rho[i, k],
                           rho[i, k + 1] if k + 1 < nz else 0.0, w[i, k], k >= 2, k + 1 < nz,
                           rlim, wallup)
        # limited slopes of w (deferred second-order correction of the upwind advection)
        sw = sws[i]
        for k in range(1, nz):
            sw[k] = _vl(w[i, k] - w[i, k - 1], w[i, k + 1] - w[i, k])
        sw[0] = w[i, 1] - w[i, 0]  # one-sided at the walls
        sw[nz] = w[i, nz] - w[i, nz - 1]
        # interior rows
        for k in range(1, nz):
            rf = 0.5 * (rho[i, k - 1] + rho[i, k])  # face inertia (arithmetic)
            if rf < rfl:
                rf = rfl
                cnt[i, 0] += 1.0
            ww = w[i, k]
            force = rf * gz
            advx = 0.0
            xin = 0.0
            xdiag = 0.0
            if has_x:
                # -d/dx P_xz at face level k: corners (i, k) left and (ip, k) right
                # (zero at side-wall corners: mu_c = 0 at i = 0, the right one not stored)
                # (with par[P_XIMP] the dw/dx part is implicit: ``x_implicit_w``)
                sr = 0.0 if right_wall else -mu_c[ip, k] * (dudz_c[ip, k] + wvis * dwdx_c[ip, k])
                sl = -mu_c[i, k] * (dudz_c[i, k] + wvis * dwdx_c[i, k])
                force -= (sr - sl) / dx
                fr_ = 0.0
                fl_ = 0.0
                if not right_wall:
                    fr_ = 0.25 * ((rho[ip, k - 1] + rho[i, k - 1]) * u[ip, k - 1]
                                  + (rho[ip, k] + rho[i, k]) * u[ip, k])
                if not (xw and i == 0):
                    fl_ = 0.25 * ((rho[im, k - 1] + rho[i, k - 1]) * u[i, k - 1]
                                  + (rho[im, k] + rho[i, k]) * u[i, k])
                # first-order upwind x-advection (point-implicit where the explicit form
                # is unstable, ``_x_upwind``)
                advx, xin, xdiag, imp = _x_upwind(fr_, fl_, ww, w[ip, k], w[im, k], dx, dt, rf)
                if imp:
                    cnt[i, 4] += 1.0
                # deferred MUSCL correction in x (as in z below): second order; explicit,
                # so dropped where a corner mass flux moves more than the face's own mass
                # in the step (Courant number > 1; counted as muscl_drop_w, "fringe")
                cax = 0.5 * swx[i, k] if fr_ > 0.0 else -0.5 * swx[isr, k]
                cbx = 0.5 * swx[isl, k] if fl_ > 0.0 else -0.5 * swx[i, k]
                corr = (fr_ * cax - fl_ * cbx) / dx
                if dt * max(abs(fr_), abs(fl_)) <= rf * dx:
                    advx += corr
                elif corr != 0.0:
                    cnt[i, 3] += 1.0
                # side-wall friction (Jenkins): |traction| = mu_w p_w against the slip w,
                # in the rows in contact (half of each cell next to the face), capped (stick)
                if muw > 0.0 and xw and (i == 0 or right_wall):
                    con = side[SIDE_CON_LEFT] if i == 0 else side[SIDE_CON_RIGHT]
                    pw = 0.5 * (con[k - 1] * (p[i, k - 1] + pj[i, k - 1]) + con[k] * (p[i, k] + pj[i, k]))
                    frc = muw * pw / dx
                    cap = rf * abs(ww) / dt
                    if frc > cap:
                        frc = cap
                        cnt[i, 2] += 1.0
                    force -= frc * (1.0 if ww > 0.0 else -1.0)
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
            ta[k] = -ld / (dz * dz) - ab
            tc[k] = -ku / (dz * dz) - at
            tb[k] = rf / dt + (kd + lu) / (dz * dz) + at + ab + xdiag
            td[k] = rf / dt * ww + force - advx + xin - (Pe[k] - Pe[k - 1]) / dz
        # wall rows, free (zero wall stress)
        r0 = rho[i, 0] if rho[i, 0] > rfl else rfl
        if rho[i, 0] <= rfl:
            cnt[i, 0] += 1.0
        tb[0] = r0 / dt + 2.0 * eta[0] / (dz * dz)
        tc[0] = -2.0 * (dt * c2[i, 0] * rh[1] + eta[0]) / (dz * dz)
        ta[0] = 0.0
        td[0] = r0 / dt * w[i, 0] + r0 * gz - 2.0 * Pe[0] / dz
        rN = rho[i, nz - 1] if rho[i, nz - 1] > rfl else rfl
        if rho[i, nz - 1] <= rfl:
            cnt[i, 0] += 1.0
        tb[nz] = rN / dt + 2.0 * eta[nz - 1] / (dz * dz)
        ta[nz] = -2.0 * (dt * c2[i, nz - 1] * rh[nz - 1] + eta[nz - 1]) / (dz * dz)
        tc[nz] = 0.0
        td[nz] = rN / dt * w[i, nz] + rN * gz + 2.0 * Pe[nz - 1] / dz
    # the wall condition of every column, its systems solved in batches
    wall_projection_cols(wk[0], wk[1], wk[2], wk[3], wk[4], nz, dz, mode_bot, mode_top,
                         S_bot, S_top, con_bot, con_top, wk[7], wk[8])
    for i in prange(nx):
        tx = wk[4, i]
        for k in range(nf):
            # empty faces (no mass on either side) carry no momentum: vacuum is at rest
            if k >= 1 and k < nz and rho[i, k - 1] + rho[i, k] < 2.0 * rfl:
                if tx[k] != 0.0:
                    cnt[i, 1] += 1.0
                tx[k] = 0.0
            w_n[i, k] = tx[k]
            # the acceleration limit of the step counts the faces with mass (nu >= nu_vacuum
            # on either side), as the CFL limit does: the vacuum fringe's faces are not
            # the layer's motion
            rfa = rho[i, k - 1] if k >= 1 else 0.0
            rfb = rho[i, k] if k < nz else 0.0
            acc = abs(tx[k] - w[i, k]) / dt
            if (rfa >= rho_v or rfb >= rho_v) and acc > amx[i]:
                amx[i] = acc
    amax = 0.0
    for i in range(nx):
        info[INFO_INERTIA_FLOOR] += cnt[i, 0]
        info[INFO_REST] += cnt[i, 1]
        info[INFO_FRICTION_CAP] += cnt[i, 2]
        info[INFO_MUSCL_DROP_W] += cnt[i, 3]
        info[INFO_X_UPWIND_IMPLICIT] += cnt[i, 4]
        if amx[i] > amax:
            amax = amx[i]
    return amax


# ------------------------------------------------------------------------- 4. mass
@njit(cache=True, inline="always", fastmath=FASTMATH)
def mass_update(rho, u_n, w_n, dt, par, Rh, Fz, Fx, sc, rho_n, info):
    """Mass: rho [m/sigma^2] -> rho_n over dt [t0] with the new velocities.

    Face mass fluxes [m/(sigma t0)] Fz = Rh w_n (z-faces, zero at the walls; Fz, zeros
    on entry, shape (nx, nz+1)) and Fx = MUSCL rho_face u_n (x-faces; Fx zeros, (nx, nz));
    then a conservative positivity limiter (donor-based: rho_n >= 0) and dense cap
    (receiver-based: nu <= nu_max) scale them in place (sc: work (nx, nz), ones on
    entry). Exactly conservative. On a negative density writes status, i, k to info.
    Returns (status, limiter activations, dense-cap activations).
    """
    nx, nz = rho.shape
    dx = par[P_DX]
    dz = par[P_DZ]
    rho_max = par[P_NUMAX] * 4.0 / PI
    rho_dilute = 0.01 * 4.0 / PI  # the positivity limiter is expected only below nu = 0.01
    has_x = nx > 1
    xw = par[P_XWALL] >= 0.0
    # x faces: the MUSCL face densities with the signs of the new u (z faces: Rh from
    # z_momentum)
    rxn = np.empty((u_n.shape[0], nz))
    x_face_densities(rho, u_n, par, rxn)
    for i in prange(nx):
        for k in range(1, nz):
            Fz[i, k] = Rh[i, k] * w_n[i, k]
        # side walls: face 0 is the left wall and stands for the right one too (the face
        # after cell nx-1 is read as face (nx-1+1) % nx = 0): identically zero
        if has_x and not (xw and i == 0):
            for k in range(nz):
                Fx[i, k] = rxn[i, k] * u_n[i, k]
    # positivity: scale each cell's outgoing fluxes so it keeps >= 0 (donor-based)
    lim_count = 0.0
    cap_count = 0.0
    # per-column counters (columns in parallel), combined serially below
    cnt = np.zeros((nx, 4))  # limiter, limiter_dense, limiter nu max / cap active, neg. density
    for i in prange(nx):
        for k in range(nz):
            inn, out = _cell_in_out(Fz, Fx, i, k, dt, dz, dx, has_x)
            if out > rho[i, k]:
                # (1 - 1e-12): round-off in the update cannot make rho_n negative
                sc[i, k] = rho[i, k] / out * (1.0 - 1e-12)
                cnt[i, 0] += 1.0
                if rho[i, k] >= rho_dilute:
                    cnt[i, 1] += 1.0
                if 0.25 * PI * rho[i, k] > cnt[i, 2]:
                    cnt[i, 2] = 0.25 * PI * rho[i, k]
    for i in range(nx):
        lim_count += cnt[i, 0]
        info[INFO_LIMITER_DENSE] += cnt[i, 1]
        if cnt[i, 2] > info[INFO_LIMITER_NU]:
            info[INFO_LIMITER_NU] = cnt[i, 2]
    _scale_faces(Fz, Fx, sc, True, has_x)
    # dense cap: scale each cell's incoming fluxes so nu <= nu_max (receiver-based),
    # repeated to a fixed point: capping a receiver leaves the mass in its donors, which
    # may then overfill and are capped in the next pass. Fluxes only shrink (so the
    # positivity above still holds and the passes converge); at the end no cell exceeds
    # nu_max and no mass has left the domain (one flux per shared face).
    passes = 0
    max_passes = 4 * (nx + nz) + 8
    while True:
        active = 0.0
        for i in prange(nx):
            cnt[i, 3] = 0.0
            for k in range(nz):
                inn, out = _cell_in_out(Fz, Fx, i, k, dt, dz, dx, has_x)
                sc[i, k] = 1.0
                room = rho_max - rho[i, k] + out
                if inn > room * (1.0 + 1e-13) and inn > 0.0:
                    sc[i, k] = max(room, 0.0) / inn
                    cnt[i, 3] += 1.0
        for i in range(nx):
            active += cnt[i, 3]
        passes += 1
        if active == 0.0:
            break
        cap_count += active
        if passes >= max_passes:
            info[INFO_STATUS] = CAP_NOT_CONVERGED
            info[INFO_COLUMN] = 0
            info[INFO_CELL] = 0
            info[INFO_CAP_PASSES] = passes
            return CAP_NOT_CONVERGED, lim_count, cap_count
        _scale_faces(Fz, Fx, sc, False, has_x)
    info[INFO_CAP_PASSES] = passes
    bad = np.full(nx, -1, dtype=np.int64)  # first bad cell of each column
    for i in prange(nx):
        ip = (i + 1) % nx
        cnt[i, 0] = 0.0  # largest new rho of the column
        cnt[i, 3] = 0.0  # round-off negative densities
        for k in range(nz):
            r = rho[i, k] - dt * (Fz[i, k + 1] - Fz[i, k]) / dz
            if has_x:
                r -= dt * (Fx[ip, k] - Fx[i, k]) / dx
            if r < 0.0:
                if r < -1e-12 * (rho[i, k] + 1e-300) - 1e-300:
                    bad[i] = k
                    break
                r = 0.0
                cnt[i, 3] += 1.0
            if r > cnt[i, 0]:
                cnt[i, 0] = r
            rho_n[i, k] = r
    rmax = 0.0
    for i in range(nx):
        if bad[i] >= 0:
            info[INFO_STATUS] = BAD_DENSITY
            info[INFO_COLUMN] = i
            info[INFO_CELL] = bad[i]
            return BAD_DENSITY, lim_count, cap_count
        info[INFO_NEG_DENSITY] += cnt[i, 3]
        if cnt[i, 0] > rmax:
            rmax = cnt[i, 0]
    info[INFO_NU_MAX] = 0.25 * PI * rmax
    return OK, lim_count, cap_count


# ------------------------------------------------------------------------- 5. temperature
@njit(cache=True, inline="always", fastmath=FASTMATH)
def energy_update(rho_n, u_n, w_n, T, dt, par, p, lam, mu, kap, gamT, Fz, Fx,
                  con_bot, con_top, T_n, info, side, rho):
    """Granular temperature: T [g sigma] -> T_n over dt [t0].

    Implicit: z-conduction (harmonic face conductivities, no flux through the walls),
    collisional cooling gamma_T, expansion cooling, z-advection with the step's limited
    mass fluxes Fz, and the Jenkins wall energy loss C (1-e_w) sqrt(T) p_w while in
    contact (con_* > 0.5). Explicit: viscous heating at n+1, compression heating, x-
    conduction and x-advection with Fx (first-order part point-implicit where unstable,
    ``_x_upwind``; a deferred MUSCL correction in x and z, dropped where it would make the
    right-hand side negative and, in a cell that drains more mass than it keeps, capped so
    it makes no new maximum of T; counted as muscl_drop).
    Between side walls: no x-conduction through them, and their Jenkins energy loss in the
    rows in contact (``side``). Values below T_floor are raised to it; in cells below
    nu_vacuum, values above VACUUM_BOUND^2 max(the hottest cell with mass, 2 g H) are
    lowered to it (counted in INFO_VACUUM_T).
    The explicit heating (viscous, compression) is computed from the state at n and acts
    on the mass that had it: per unit mass it is divided by max(rho^n, rho^{n+1}) (``rho``
    = rho^n), not by the mass a draining cell keeps (docs/continuum.md, "The dilute
    fringe").
    On a negative or non-finite T writes status, i, k to info.
    Returns (status, floor activations, energy added by the floor [m g sigma]).
    """
    nx, nz = rho_n.shape
    dx = par[P_DX]
    dz = par[P_DZ]
    rfl = par[P_RHOFLOOR]
    Tfl = par[P_TFLOOR]
    Cw = par[P_CW] * (1.0 - par[P_EW])
    has_x = nx > 1
    xw = par[P_XWALL] >= 0.0
    ximp = has_x and par[P_XIMP] > 0.0  # x conduction implicit per row
    floor_count = 0.0
    floor_energy = 0.0
    # columns in parallel with their own work arrays; per-column counters, the floor's
    # energy and the first failing cell, combined serially afterwards
    cnt = np.zeros((nx, 7))  # T rhs clip, MUSCL drop, MUSCL nu max, floor count, floor energy, implicit upwind, vacuum T
    bad = np.full(nx, -1, dtype=np.int64)
    why = np.zeros(nx, dtype=np.int64)
    # work rows, one per column (allocated once per step, not per column)
    wk = np.empty((4, nx, nz))
    sTs = np.empty((nx, nz))  # written in full (cells 0..nz-1)
    sTx = np.empty((nx, nz))  # van Leer x-slopes of T at the cells, once (four uses per cell)
    if has_x:
        _x_slopes(T, sTx, not xw)
    # squared shear rate (du/dz + dw/dx)^2 at n+1 at the corners (ci - 1/2, ck - 1/2), once
    # (each corner serves four cells): zero at the floor and lid (free slip) and, between
    # side walls, at the wall corners ci = 0 (the right wall's corners are not stored)
    shc = np.zeros((nx, nz + 1))
    # the hottest cell with mass at step n per column (the bound of T in the near-vacuum
    # cells, VACUUM_BOUND, below), found in the cell pass
    rho_v = par[P_NUV] * 4.0 / PI
    tm = np.zeros(nx)
    for ci in prange(nx):
        if xw and ci == 0:
            continue
        for ck in range(1, nz):
            s_ = (u_n[ci, ck] - u_n[ci, ck - 1]) / dz
            if has_x:
                s_ += (w_n[ci, ck] - w_n[_wrap(ci - 1, nx), ck]) / dx
            shc[ci, ck] = s_ * s_
    for i in prange(nx):
        sT = sTs[i]
        ta = wk[0, i]
        tb = wk[1, i]
        tc = wk[2, i]
        td = wk[3, i]
        im = (i - 1) % nx
        ip = (i + 1) % nx
        ipf = i + 1 if xw else ip  # the x-face right of cell i
        isl = max(i - 1, 0) if xw else im  # the slope nodes left and right (one-sided at
        isr = min(i + 1, nx - 1) if xw else ip  # a side wall, as ``_x_slopes``)
        left_wall = xw and i == 0
        right_wall = xw and i == nx - 1
        for k in range(1, nz - 1):
            sT[k] = _vl(T[i, k] - T[i, k - 1], T[i, k + 1] - T[i, k])
        sT[0] = _vl(T[i, 1] - T[i, 0], T[i, 1] - T[i, 0])
        sT[nz - 1] = _vl(T[i, nz - 1] - T[i, nz - 2], T[i, nz - 1] - T[i, nz - 2])
        for k in range(nz):
            rn = rho_n[i, k] if rho_n[i, k] > rfl else rfl
            TT = T[i, k]
            if rho[i, k] >= rho_v and TT > tm[i]:
                tm[i] = TT
            # velocity gradients at n+1
            exx = (u_n[ipf, k] - u_n[i, k]) / dx if has_x else 0.0
            ezz = (w_n[i, k + 1] - w_n[i, k]) / dz
            div = exx + ezz
            # shear rate at the four corners (n+1), free-slip walls give zero
            # (a side-wall corner: ci = 0, zero in shc; the right wall's ip is 0)
            sh = 0.25 * (shc[i, k] + shc[ip, k] + shc[i, k + 1] + shc[ip, k + 1])
            # the heating of the step's mass: in a cell that loses mass (rho^n > rn) the
            # part of the departed mass is not given to the mass that stays
            hw = rn / rho[i, k] if rho[i, k] > rn else 1.0
            phi = hw * (lam[i, k] * div * div + mu[i, k] * ((exx - ezz) * (exx - ezz) + sh))
            # advection with the step's own (limited) mass fluxes, upwind: implicit in z
            # (M-matrix, keeps T > 0), in x explicit donor cell, point-implicit where unstable
            rhs = rn / dt * TT + phi
            xdiag = 0.0
            if has_x:  # first-order upwind x-advection (``_x_upwind``)
                adv, xin, xdiag, imp = _x_upwind(Fx[ip, k], Fx[i, k], TT, T[ip, k], T[im, k], dx, dt, rn)
                rhs += xin - adv
                if imp:
                    cnt[i, 5] += 1.0
                if rhs < 0.0:
                    rhs = 0.0
                    cnt[i, 0] += 1.0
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
            if has_x:  # the same in x (Fx is zero through side walls)
                fxr = Fx[ip, k]
                fxl = Fx[i, k]
                corr += fxr * (0.5 * sTx[i, k] if fxr > 0.0 else -0.5 * sTx[isr, k]) / dx
                corr -= fxl * (0.5 * sTx[isl, k] if fxl > 0.0 else -0.5 * sTx[i, k]) / dx
            # kept where it leaves rhs >= 0. In a draining cell (more mass out in the step
            # than it keeps, dt F_out > dz rn) its heating is capped: divided by the small
            # remaining mass it heated the vacuum fringe without bound (T ~10x per step at
            # nu ~ 1e-8 in wide euler runs, 2026-12-22). The cap is the rise to the largest
            # T of the cell and its neighbours (no new maximum), reached continuously:
            # full heating at dt F_out <= dz rn, the cap alone from dt F_out >= 2 dz rn
            # (round-off cannot flip a branch). Cells that keep their mass: unchanged.
            keep = rhs - corr >= 0.0
            if keep and corr < 0.0:
                out = (max(fzt, 0.0) - min(fzb, 0.0)) / dz
                if has_x:
                    out += (max(Fx[ip, k], 0.0) - min(Fx[i, k], 0.0)) / dx
                if out * dt > rn:
                    tmx = TT
                    if k >= 1:
                        tmx = max(tmx, T[i, k - 1])
                    if k + 1 < nz:
                        tmx = max(tmx, T[i, k + 1])
                    if has_x:
                        if not left_wall:
                            tmx = max(tmx, T[im, k])
                        if not right_wall:
                            tmx = max(tmx, T[ip, k])
                    wgt = min(max(2.0 - out * dt / rn, 0.0), 1.0)
                    cap = rn / dt * (tmx - TT) - corr * wgt  # allowed heating (-corr) [rhs units]
                    if -corr > cap:
                        corr = -cap
                        cnt[i, 1] += 1.0
                        if 0.25 * PI * rho_n[i, k] > cnt[i, 2]:
                            cnt[i, 2] = 0.25 * PI * rho_n[i, k]
            if keep:
                rhs -= corr
            else:
                cnt[i, 1] += 1.0
                if 0.25 * PI * rho_n[i, k] > cnt[i, 2]:
                    cnt[i, 2] = 0.25 * PI * rho_n[i, k]
            diag = rn / dt + gamT[i, k] + xdiag
            if div < 0.0:
                rhs += -hw * p[i, k] * div
            else:
                diag += p[i, k] / TT * div if TT > 0.0 else 0.0
            # explicit x conduction (implicit per row below with par[P_XIMP])
            if has_x and not ximp:
                kr = 0.0 if right_wall else _harm(kap[i, k], kap[ip, k])
                kl = 0.0 if left_wall else _harm(kap[im, k], kap[i, k])
                rhs += (kr * (T[ip, k] - TT) - kl * (TT - T[im, k])) / (dx * dx)
            # implicit z conduction (harmonic face conductivities, no flux through walls)
            kt = _harm(kap[i, k], kap[i, k + 1]) if k + 1 < nz else 0.0
            kb = _harm(kap[i, k - 1], kap[i, k]) if k >= 1 else 0.0
            ta[k] = -kb / (dz * dz) - ab
            tc[k] = -kt / (dz * dz) - at
            diag += (kb + kt) / (dz * dz) + at + ab
            # Jenkins wall energy loss C(1-e_w) sqrt(T) p_w, only while in contact
            if k == 0 and con_bot[i] > 0.5 and TT > 0.0:
                diag += Cw * math.sqrt(TT) * p[i, k] / TT / dz
            if k == nz - 1 and con_top[i] > 0.5 and TT > 0.0:
                diag += Cw * math.sqrt(TT) * p[i, k] / TT / dz
            if left_wall and side[SIDE_CON_LEFT, k] > 0.5 and TT > 0.0:
                diag += Cw * math.sqrt(TT) * p[i, k] / TT / dx
            if right_wall and side[SIDE_CON_RIGHT, k] > 0.5 and TT > 0.0:
                diag += Cw * math.sqrt(TT) * p[i, k] / TT / dx
            tb[k] = diag
            td[k] = rhs
    _solve_cols(wk[0], wk[1], wk[2], wk[3], T_n, nz, 0, nx)  # the column systems, batched
    if ximp:
        # implicit x conduction, a tridiagonal per row after the column solves (splitting):
        # rn (T' - T*) / dt = d/dx(kappa_f dT'/dx), harmonic face conductivities (zero
        # through side walls), in delta form (x-uniform T* unchanged to the bit); an
        # M-matrix, so T' >= 0 where T* >= 0
        mT = np.empty((nx, nz))
        kl = np.empty((nx, nz))
        kr = np.empty((nx, nz))
        dT = np.empty((nx, nz))
        for i in prange(nx):
            il = _wrap(i - 1, nx)
            ir = _wrap(i + 1, nx)
            for k in range(nz):
                mT[i, k] = rho_n[i, k] if rho_n[i, k] > rfl else rfl
                kl[i, k] = 0.0 if (xw and i == 0) else _harm(kap[il, k], kap[i, k])
                kr[i, k] = 0.0 if (xw and i == nx - 1) else _harm(kap[i, k], kap[ir, k])
        _x_diffusion_rows(T_n, mT, kl, kr, dt, dx, not xw, 0, nz, dT)
        for i in prange(nx):
            for k in range(nz):
                T_n[i, k] += dT[i, k]
    # the bound of T in the near-vacuum cells (VACUUM_BOUND): the hottest cell with mass
    # at step n over the columns (serial: no thread-dependent result)
    Tvac = free_fall_T(nz, dz)
    for i in range(nx):
        Tvac = max(Tvac, tm[i])
    Tvac *= VACUUM_BOUND * VACUUM_BOUND
    for i in prange(nx):
        for k in range(nz):
            t = T_n[i, k]
            if rho_n[i, k] < rho_v and t > Tvac:
                t = Tvac
                cnt[i, 6] += 1.0
            if not (t == t) or abs(t) > 1e300:
                bad[i] = k
                why[i] = NOT_FINITE
                break
            if t < Tfl:
                if t < -1e-9:
                    bad[i] = k
                    why[i] = BAD_TEMPERATURE
                    break
                cnt[i, 3] += 1.0
                cnt[i, 4] += (Tfl - t) * rho_n[i, k] * dx * dz
                t = Tfl
            T_n[i, k] = t
    for i in range(nx):
        if bad[i] >= 0:
            info[INFO_STATUS] = why[i]
            info[INFO_COLUMN] = i
            info[INFO_CELL] = bad[i]
            return why[i], floor_count, floor_energy
        info[INFO_T_RHS_CLIP] += cnt[i, 0]
        info[INFO_X_UPWIND_IMPLICIT] += cnt[i, 5]
        info[INFO_VACUUM_T] += cnt[i, 6]
        info[INFO_MUSCL_DROP] += cnt[i, 1]
        if cnt[i, 2] > info[INFO_MUSCL_NU]:
            info[INFO_MUSCL_NU] = cnt[i, 2]
        floor_count += cnt[i, 3]
        floor_energy += cnt[i, 4]
    return OK, floor_count, floor_energy


@njit(cache=True, inline="always", fastmath=FASTMATH)
def check_velocity(w_n, info):
    """NOT_FINITE (with i, k in info) if a z-face velocity is NaN or above 1e12
    [sqrt(g sigma)], else OK."""
    nx, nf = w_n.shape
    for i in range(nx):
        for k in range(nf):
            v = w_n[i, k]
            if not (v == v) or abs(v) > 1e12:
                info[INFO_STATUS] = NOT_FINITE
                info[INFO_COLUMN] = i
                info[INFO_CELL] = k
                return NOT_FINITE
    return OK


# ------------------------------------------------------------------------- 6. time step
@njit(cache=True, inline="always", fastmath=FASTMATH)
def step_limit(rho, u, w, c2, lam, mu, kap, par):
    """Stability limit of the next step [t0]: advective CFL on the z-faces with mass
    (nu >= nu_vacuum on either side), and with nx > 1 the advective CFL on the x-faces with
    mass (par[P_XIMP]: x-pressure and x-diffusion implicit) or else the explicit
    x-acoustic (|u| + c) and x-diffusive (max(lambda + 2 mu, kappa) at cells denser than
    nu_vacuum) limits.

    rho [m/sigma^2], u, w [sqrt(g sigma)]; c2 [g sigma] and the transport coefficients
    lam, mu, kap [m/t0] at cells. Courant number par[P_CFL]. 1e300 if nothing limits.
    """
    nx, nz = rho.shape
    dx = par[P_DX]
    dz = par[P_DZ]
    has_x = nx > 1
    ximp = par[P_XIMP] > 0.0
    xw = par[P_XWALL] >= 0.0
    nf = nz + 1
    cfl = par[P_CFL]
    rho_v = par[P_NUV] * 4.0 / PI
    dcol = np.full(nx, 1e300)  # per-column limits (columns in parallel), min taken serially
    for i in prange(nx):
        dl = 1e300
        for k in range(nf):
            v = abs(w[i, k])
            rfa = rho[i, k - 1] if k >= 1 else 0.0
            rfb = rho[i, k] if k < nz else 0.0
            if v > 0.0 and (rfa >= rho_v or rfb >= rho_v):
                d = cfl * dz / v
                if d < dl:
                    dl = d
        if has_x and ximp:
            # implicit x-pressure and x-diffusion: the advective CFL on the x-faces with
            # mass, as in z (face i left of cell i; the right side wall face with the last)
            im = _wrap(i - 1, nx)
            for k in range(nz):
                v = abs(u[i, k])
                if xw and i == nx - 1:
                    v = max(v, abs(u[nx, k]))
                if v > 0.0 and (rho[i, k] >= rho_v or rho[im, k] >= rho_v):
                    d = cfl * dx / v
                    if d < dl:
                        dl = d
        elif has_x:
            for k in range(nz):
                v = abs(u[i, k]) + math.sqrt(max(c2[i, k], 0.0))
                if v > 0.0:
                    d = cfl * dx / v
                    if d < dl:
                        dl = d
                dif = max(lam[i, k] + 2.0 * mu[i, k], kap[i, k])
                r = rho[i, k]
                if dif > 0.0 and r > rho_v:
                    d = 0.4 * r * dx * dx / dif
                    if d < dl:
                        dl = d
        dcol[i] = dl
    dtn = 1e300
    for i in range(nx):
        if dcol[i] < dtn:
            dtn = dcol[i]
    return dtn


@njit(cache=True, inline="always", fastmath=FASTMATH)
def wall_totals(S_bot, S_top, con_bot, con_top, dx, info, side, dz):
    """Total wall forces sum(S dx) [m g] and contact fractions [1] into info; the side
    walls' sum(S dz) and fractions of rows from ``side`` (zeros when x is periodic)."""
    nx = S_bot.shape[0]
    sb = 0.0
    st = 0.0
    cb = 0.0
    ct = 0.0
    for i in range(nx):
        sb += S_bot[i]
        st += S_top[i]
        cb += con_bot[i]
        ct += con_top[i]
    info[INFO_FORCE_BOT] = sb * dx
    info[INFO_FORCE_TOP] = st * dx
    info[INFO_FRAC_BOT] = cb / nx
    info[INFO_FRAC_TOP] = ct / nx
    nz = side.shape[1]
    sl = 0.0
    sr = 0.0
    cl = 0.0
    cr = 0.0
    for k in range(nz):
        sl += side[SIDE_S_LEFT, k]
        sr += side[SIDE_S_RIGHT, k]
        cl += side[SIDE_CON_LEFT, k]
        cr += side[SIDE_CON_RIGHT, k]
    info[INFO_FORCE_LEFT] = sl * dz
    info[INFO_FORCE_RIGHT] = sr * dz
    info[INFO_FRAC_LEFT] = cl / nz
    info[INFO_FRAC_RIGHT] = cr / nz


# ------------------------------------------------------------------------- the step
@njit(cache=True, inline="always", fastmath=FASTMATH)
def _state_terms(rho, u, w, T, par, info):
    """The terms of a step that depend on the state (rho, u, w, T) alone, not on dt or the
    body force: the closures, the velocity gradients (with the optional stress bound) and the
    x-face densities. ``extrap_step``'s full and first half steps start from the same state
    and share them. info: its counters (INFO_EMPTY on) are zeroed, then the closures' DENSE
    failure (status, i, k, nu) is written to it. Returns (status, empty cells, stress-bound
    cells, cl (8, nx, nz) as ``closure_fields``, gc (2, nx, nz): du/dx, dw/dz, gf (3, nx,
    nz+1): mu_c, du/dz, dw/dx at the corners, rhx (nx or nx+1, nz): the x-face densities)."""
    nx, nz = rho.shape
    for q in range(INFO_EMPTY, INFO_SIZE):  # counters accumulate over the phases
        info[q] = 0.0
    cl = np.empty((8, nx, nz))
    gc = np.zeros((2, nx, nz))
    gf = np.zeros((3, nx, nz + 1))
    rhx = np.empty((u.shape[0], nz))
    status, n_empty = closure_fields(rho, T, par, cl, info)
    if status != OK:
        return status, n_empty, 0.0, cl, gc, gf, rhx
    velocity_gradients(u, w, cl[4], cl[0], cl[1], par, gc[0], gc[1], gf[0], gf[1], gf[2], info)
    x_face_densities(rho, u, par, rhx)
    return OK, n_empty, info[INFO_STRESS_BOUND], cl, gc, gf, rhx


@njit(cache=True, fastmath=FASTMATH)
def state_terms(rho, u, w, T, par, info):
    """``_state_terms`` on one thread."""
    return _state_terms(rho, u, w, T, par, info)


@njit(cache=True, parallel=True, fastmath=FASTMATH)
def state_terms_parallel(rho, u, w, T, par, info):
    """``_state_terms`` with its column loops on numba's threads (same bits)."""
    return _state_terms(rho, u, w, T, par, info)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _step(rho, u, w, T, dt, gx, gz, par, mode_bot, mode_top,
          rho_n, u_n, w_n, T_n, S_bot, S_top, con_bot, con_top, info, side, Fz_acc, Fx_acc, acc,
          n_empty, n_sbound, cl, gc, gf, rhx, limit):
    """Advance (rho, u, w, T) by dt [t0] into (rho_n, u_n, w_n, T_n), from the state's terms
    (n_empty ... rhx: ``_state_terms`` of the same state).

    gx, gz: body force per unit mass [g]. mode_bot/top: WALL_NO_PENETRATION or
    WALL_CAVITATION. Outputs per column i: S_bot/S_top = normal force of each wall on the
    fluid along its inward normal, per unit wall length [m g / sigma]; con_bot/top = 1 in
    contact, 0 released. info (float64[INFO_SIZE]) receives the slots INFO_* (status and
    failing cell, max |dw/dt|, limiter / floor / cap activations, floor energy, the next
    stable dt, wall force totals and contact fractions). side (4, nz): per row the side
    walls' forces and contact (rows SIDE_*; x_boundary "walls", par[P_XWALL] >= 0; left
    as given, zeros, when x is periodic). Fz_acc (nx, nz+1), Fx_acc (nx, nz): when acc != 0,
    acc dt times the step's final face mass fluxes (z and x faces, as ``mass_update``'s Fz,
    Fx) is added to them, the time-integrated fluxes [m/sigma] with which ``extrap_step``
    limits its correction (any shape, e.g. (0, 0), when acc == 0). limit > 0: compute the
    stable dt of the next step (INFO_DT_STABLE; +inf without: ``extrap_step``'s first half
    step, whose limit is not used). limit is a float, not a bool: numba compiles a function
    once per literal bool it is called with (the whole step twice, cold compile 261 -> 459 s). Returns the status code.

    Phases (after ``_state_terms``: closure_fields, velocity_gradients, x_face_densities):
    x_walls, z_momentum (with wall_projection_cols), x_implicit_w, x_momentum (friction
    where in contact), x_implicit_u, mass_update, energy_update, check_velocity,
    step_limit, wall_totals.
    """
    nx, nz = rho.shape
    nf = nz + 1
    for q in range(INFO_EMPTY, INFO_SIZE):  # counters accumulate over the phases
        info[q] = 0.0
    info[INFO_EMPTY] = n_empty
    info[INFO_STRESS_BOUND] = n_sbound
    p = cl[0]
    pj = cl[1]
    c2 = cl[2]
    lam = cl[3]
    mu = cl[4]
    kap = cl[5]
    gamT = cl[6]
    dudx = gc[0]
    dwdz = gc[1]
    mu_c = gf[0]
    dudz_c = gf[1]
    dwdx_c = gf[2]
    # the step's own cell and face arrays in two blocks (few allocations per step), not
    # zeroed: Rh and sc are written in full; Fz and Fx are zero where mass_update does not
    # write them (the floor and lid faces; the left side-wall face, all of Fx when nx == 1)
    cells = np.empty((2, nx, nz))  # Fx, sc
    faces = np.empty((2, nx, nf))  # Rh, Fz
    for i in range(nx):
        faces[1, i, 0] = 0.0
        faces[1, i, nz] = 0.0
    if nx == 1 or par[P_XWALL] >= 0.0:
        for k in range(nz):
            cells[0, 0, k] = 0.0
    # side walls (x_boundary "walls"): contact per row, wall faces of u_n
    x_walls(rho, u, dt, gx, par, p, pj, lam, mu, dudx, dwdz, side, u_n, info)
    # 2. w and the walls (first: the contact state of this step decides the friction)
    Rh = faces[0]
    amax = z_momentum(rho, u, w, dt, gz, par, mode_bot, mode_top, p, pj, c2, lam, mu, dudx,
                      mu_c, dudz_c, dwdx_c, Rh, w_n, S_bot, S_top, con_bot, con_top,
                      info, side)
    x_implicit_w(rho, dt, par, mu_c, w_n)  # x-shear of w, implicit per row (par[P_XIMP])
    # 3. u (wall friction only where in contact)
    x_momentum(rho, u, w, dt, gx, par, p, pj, lam, mu, dudx, dwdz, mu_c, dwdx_c,
               con_bot, con_top, u_n, info, rhx)
    x_implicit_u(rho, u, w_n, Rh, dt, par, c2, lam, mu, u_n, side, rhx)  # x-pressure, x-viscous (par[P_XIMP])
    rest_empty_x_faces(rho, u_n, par, info)  # vacuum x-faces at rest (as z_momentum's)
    bound_vacuum_speeds(rho, u_n, w_n, par, info)  # near-vacuum faces: no run-away speeds
    # 4. mass
    Fz = faces[1]
    Fx = cells[0]
    sc = cells[1]
    sc[:] = 1.0
    status, lim_count, cap_count = mass_update(rho, u_n, w_n, dt, par, Rh, Fz, Fx, sc,
                                               rho_n, info)
    if status != OK:
        return status
    if acc != 0.0:  # time-integrated face fluxes for extrap_step's limited correction
        ad = acc * dt
        for i in prange(nx):
            for k in range(nf):
                Fz_acc[i, k] += ad * Fz[i, k]
            for k in range(nz):
                Fx_acc[i, k] += ad * Fx[i, k]
    # 5. temperature
    status, floor_count, floor_energy = energy_update(rho_n, u_n, w_n, T, dt, par, p, lam, mu,
                                                      kap, gamT, Fz, Fx, con_bot, con_top,
                                                      T_n, info, side, rho)
    if status != OK:
        return status
    status = check_velocity(w_n, info)
    if status != OK:
        return status
    info[INFO_STATUS] = OK
    info[INFO_AMAX] = amax
    info[INFO_LIMITER] = lim_count
    info[INFO_FLOOR_COUNT] = floor_count
    info[INFO_FLOOR_ENERGY] = floor_energy
    # 6. step limit for the next step: on the new velocities, closures at n
    info[INFO_DT_STABLE] = step_limit(rho_n, u_n, w_n, c2, lam, mu, kap, par) if limit > 0.0 else math.inf
    wall_totals(S_bot, S_top, con_bot, con_top, par[P_DX], info, side, par[P_DZ])
    info[INFO_CAP] = cap_count
    return OK


@njit(cache=True, fastmath=FASTMATH)
def imex_core(rho, u, w, T, dt, gx, gz, par, mode_bot, mode_top,
              rho_n, u_n, w_n, T_n, S_bot, S_top, con_bot, con_top, info, side,
              Fz_acc, Fx_acc, acc, n_empty, n_sbound, cl, gc, gf, rhx, limit):
    """``_step`` on one thread (the phases' prange loops run as plain loops)."""
    return _step(rho, u, w, T, dt, gx, gz, par, mode_bot, mode_top,
                 rho_n, u_n, w_n, T_n, S_bot, S_top, con_bot, con_top, info, side,
                 Fz_acc, Fx_acc, acc, n_empty, n_sbound, cl, gc, gf, rhx, limit)


@njit(cache=True, parallel=True, fastmath=FASTMATH)
def imex_core_parallel(rho, u, w, T, dt, gx, gz, par, mode_bot, mode_top,
                       rho_n, u_n, w_n, T_n, S_bot, S_top, con_bot, con_top, info, side,
                       Fz_acc, Fx_acc, acc, n_empty, n_sbound, cl, gc, gf, rhx, limit):
    """The same step with the phases' column (row) loops on numba's threads
    (``numba.set_num_threads``). No floating-point reduction crosses columns: per-column
    partial results are combined serially, so any thread count gives the same bits."""
    return _step(rho, u, w, T, dt, gx, gz, par, mode_bot, mode_top,
                 rho_n, u_n, w_n, T_n, S_bot, S_top, con_bot, con_top, info, side,
                 Fz_acc, Fx_acc, acc, n_empty, n_sbound, cl, gc, gf, rhx, limit)


@njit(cache=True, fastmath=FASTMATH)
def imex_step(rho, u, w, T, dt, gx, gz, par, mode_bot, mode_top,
              rho_n, u_n, w_n, T_n, S_bot, S_top, con_bot, con_top, info, side,
              Fz_acc, Fx_acc, acc):
    """One IMEX Euler step on one thread: ``state_terms``, then ``imex_core`` (arguments and
    outputs as ``_step``). Returns the status code."""
    status, n_e, n_sb, cl, gc, gf, rhx = state_terms(rho, u, w, T, par, info)
    if status != OK:
        return status
    return imex_core(rho, u, w, T, dt, gx, gz, par, mode_bot, mode_top,
                     rho_n, u_n, w_n, T_n, S_bot, S_top, con_bot, con_top, info, side,
                     Fz_acc, Fx_acc, acc, n_e, n_sb, cl, gc, gf, rhx, 1.0)


@njit(cache=True, fastmath=FASTMATH)
def imex_step_parallel(rho, u, w, T, dt, gx, gz, par, mode_bot, mode_top,
                       rho_n, u_n, w_n, T_n, S_bot, S_top, con_bot, con_top, info, side,
                       Fz_acc, Fx_acc, acc):
    """``imex_step`` on numba's threads (``state_terms_parallel``, ``imex_core_parallel``):
    the same bits for any thread count."""
    status, n_e, n_sb, cl, gc, gf, rhx = state_terms_parallel(rho, u, w, T, par, info)
    if status != OK:
        return status
    return imex_core_parallel(rho, u, w, T, dt, gx, gz, par, mode_bot, mode_top,
                              rho_n, u_n, w_n, T_n, S_bot, S_top, con_bot, con_top, info, side,
                              Fz_acc, Fx_acc, acc, n_e, n_sb, cl, gc, gf, rhx, 1.0)


@njit(cache=True, fastmath=FASTMATH)
def stable_dt(rho, u, w, T, par):
    """Stability limit [t0] of a step from (rho, u, w, T): ``step_limit`` with the closures
    of this state (the limit ``imex_step`` reports for the step after it; used before the
    first step). A state the closures reject (nu >= nu_c) gives -DENSE."""
    nx, nz = rho.shape
    cl = np.empty((8, nx, nz))
    info = np.zeros(INFO_SIZE)
    status, _ = closure_fields(rho, T, par, cl, info)
    if status != OK:
        return -float(status)
    return step_limit(rho, u, w, cl[2], cl[3], cl[4], cl[5], par)


# ------------------------------------------------------------------------- second order
# counters summed over the sub-steps of ``extrap_step`` (the others: max or final)
_SUM_SLOTS = (INFO_LIMITER, INFO_FLOOR_COUNT, INFO_FLOOR_ENERGY, INFO_CAP, INFO_EMPTY,
              INFO_INERTIA_FLOOR, INFO_REST, INFO_FRICTION_CAP, INFO_LIMITER_DENSE,
              INFO_NEG_DENSITY, INFO_T_RHS_CLIP, INFO_MUSCL_DROP, INFO_MUSCL_DROP_U,
              INFO_MUSCL_DROP_W, INFO_X_UPWIND_IMPLICIT, INFO_VACUUM_SPEED, INFO_STRESS_BOUND,
              INFO_VACUUM_T)
_MAX_SLOTS = (INFO_AMAX, INFO_LIMITER_NU, INFO_MUSCL_NU, INFO_CAP_PASSES)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _extrap_scratch(rho, u, w, T, side):
    """The sub-step outputs of ``extrap_step`` (c: the full step, h: the first half step):
    rho, u, w, T like the inputs, the wall outputs (nx), an info vector and a copy of
    ``side`` each; then the correction's time-integrated face fluxes Dz (nx, nz+1) and
    Dx (nx, nz), zeros."""
    nx, nz = rho.shape
    return (np.empty_like(rho), np.empty_like(u), np.empty_like(w), np.empty_like(T),
            np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nx), np.zeros(INFO_SIZE),
            side.copy(),
            np.empty_like(rho), np.empty_like(u), np.empty_like(w), np.empty_like(T),
            np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nx), np.zeros(INFO_SIZE),
            side.copy(), np.zeros((nx, nz + 1)), np.zeros((nx, nz)))


@njit(cache=True, fastmath=FASTMATH)
def extrap_step(rho, u, w, T, dt, gx, gz, gx_h, gz_h, par, mode_bot, mode_top,
                rho_n, u_n, w_n, T_n, S_bot, S_top, con_bot, con_top, info, side):
    """Second-order step: Richardson extrapolation of the IMEX Euler step ``imex_step``
    (the linearly implicit Euler extrapolation of Deuflhard's LIMEX, order 2 with one
    level): y^{n+1} = 2 Phi_{dt/2}(Phi_{dt/2}(y^n)) - Phi_dt(y^n), kept where it is valid
    and the two half-step (first-order) result elsewhere, cell by cell (``_extrap_combine``).

    Each of the three Euler sub-steps runs every phase, the unilateral wall projection
    included. Arguments as ``imex_step``; gx, gz is the body force at t + dt (coarse step,
    second half step), gx_h, gz_h at t + dt/2 (first half step). The correction of the
    density is applied as the divergence of face fluxes (the half steps' time-integrated
    fluxes minus the full step's), each limited so that 0 <= rho <= rho_max: exact in mass.
    The cells that keep (part of) their first-order result are counted as
    INFO_ORDER_FALLBACK. Its sub-steps are ``imex_core`` after ``state_terms`` (the full
    step and the first half step start from the same state and share its terms: one
    closure pass less per step, the same bits); ``extrap_step_parallel`` is the same with
    ``state_terms_parallel`` and ``imex_core_parallel``.
    """
    (rho_c, u_c, w_c, T_c, Sb_c, St_c, cb_c, ct_c, info_c, side_c,
     rho_h, u_h, w_h, T_h, Sb_h, St_h, cb_h, ct_h, info_h, side_h,
     Dz, Dx) = _extrap_scratch(rho, u, w, T, side)
    # the full step and the first half step start from the same state: its terms once
    status, n_e, n_sb, cl, gc, gf, rhx = state_terms(rho, u, w, T, par, info_c)
    if status != OK:
        info[:] = info_c
        return status
    status = imex_core(rho, u, w, T, dt, gx, gz, par, mode_bot, mode_top,
                       rho_c, u_c, w_c, T_c, Sb_c, St_c, cb_c, ct_c, info_c, side_c,
                       Dz, Dx, -1.0, n_e, n_sb, cl, gc, gf, rhx, 1.0)
    if status != OK:
        info[:] = info_c
        return status
    h = 0.5 * dt
    status = imex_core(rho, u, w, T, h, gx_h, gz_h, par, mode_bot, mode_top,
                       rho_h, u_h, w_h, T_h, Sb_h, St_h, cb_h, ct_h, info_h, side_h,
                       Dz, Dx, 1.0, n_e, n_sb, cl, gc, gf, rhx, 0.0)
    if status != OK:
        info[:] = info_h
        return status
    status, n_e, n_sb, cl, gc, gf, rhx = state_terms(rho_h, u_h, w_h, T_h, par, info)
    if status != OK:
        return status
    status = imex_core(rho_h, u_h, w_h, T_h, h, gx, gz, par, mode_bot, mode_top,
                       rho_n, u_n, w_n, T_n, S_bot, S_top, con_bot, con_top, info, side,
                       Dz, Dx, 1.0, n_e, n_sb, cl, gc, gf, rhx, 1.0)
    if status != OK:
        return status
    return _extrap_combine(u_c, w_c, T_c, Sb_c, St_c, cb_c, ct_c, info_c, side_c,
                           Sb_h, St_h, cb_h, ct_h, info_h, side_h, Dz, Dx, par,
                           rho_n, u_n, w_n, T_n, S_bot, S_top, con_bot, con_top, info, side)


@njit(cache=True, parallel=True, fastmath=FASTMATH)
def extrap_step_parallel(rho, u, w, T, dt, gx, gz, gx_h, gz_h, par, mode_bot, mode_top,
                         rho_n, u_n, w_n, T_n, S_bot, S_top, con_bot, con_top, info, side):
    """``extrap_step`` with its sub-steps on numba's threads (``imex_core_parallel``) and its
    combination's column loops too (``parallel=True``; serial until 2026-12-25); the
    combination works column by column with no reduction across columns, so any thread
    count gives the same bits. Two functions, not one with a flag: with a flag the
    one-column default run also compiled the parallel build (cold compile of the default
    run ~60 s -> ~140 s).
    """
    (rho_c, u_c, w_c, T_c, Sb_c, St_c, cb_c, ct_c, info_c, side_c,
     rho_h, u_h, w_h, T_h, Sb_h, St_h, cb_h, ct_h, info_h, side_h,
     Dz, Dx) = _extrap_scratch(rho, u, w, T, side)
    # the full step and the first half step start from the same state: its terms once
    status, n_e, n_sb, cl, gc, gf, rhx = state_terms_parallel(rho, u, w, T, par, info_c)
    if status != OK:
        info[:] = info_c
        return status
    status = imex_core_parallel(rho, u, w, T, dt, gx, gz, par, mode_bot, mode_top,
                                rho_c, u_c, w_c, T_c, Sb_c, St_c, cb_c, ct_c, info_c, side_c,
                                Dz, Dx, -1.0, n_e, n_sb, cl, gc, gf, rhx, 1.0)
    if status != OK:
        info[:] = info_c
        return status
    h = 0.5 * dt
    status = imex_core_parallel(rho, u, w, T, h, gx_h, gz_h, par, mode_bot, mode_top,
                                rho_h, u_h, w_h, T_h, Sb_h, St_h, cb_h, ct_h, info_h, side_h,
                                Dz, Dx, 1.0, n_e, n_sb, cl, gc, gf, rhx, 0.0)
    if status != OK:
        info[:] = info_h
        return status
    status, n_e, n_sb, cl, gc, gf, rhx = state_terms_parallel(rho_h, u_h, w_h, T_h, par, info)
    if status != OK:
        return status
    status = imex_core_parallel(rho_h, u_h, w_h, T_h, h, gx, gz, par, mode_bot, mode_top,
                                rho_n, u_n, w_n, T_n, S_bot, S_top, con_bot, con_top, info, side,
                                Dz, Dx, 1.0, n_e, n_sb, cl, gc, gf, rhx, 1.0)
    if status != OK:
        return status
    return _extrap_combine(u_c, w_c, T_c, Sb_c, St_c, cb_c, ct_c, info_c, side_c,
                           Sb_h, St_h, cb_h, ct_h, info_h, side_h, Dz, Dx, par,
                           rho_n, u_n, w_n, T_n, S_bot, S_top, con_bot, con_top, info, side)


RHO_FCT_TINY = 1e-200  # [m/sigma^2] below it a cell's density correction is not taken


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _extrap_combine(u_c, w_c, T_c, Sb_c, St_c, cb_c, ct_c, info_c, side_c,
                    Sb_h, St_h, cb_h, ct_h, info_h, side_h, Dz, Dx, par,
                    rho_n, u_n, w_n, T_n, S_bot, S_top, con_bot, con_top, info, side):
    """The combination of ``extrap_step``'s sub-steps (c: the full step, h: the first half
    step, the outputs: the second half step, i.e. the first-order result) into the
    outputs, in place, cell by cell.

    1. A wall column whose contact differs between the sub-steps (the error expansion in
       dt is not smooth there), or whose released cavitation wall would get a velocity
       into the fluid, keeps the first-order result in all its cells and faces and its
       wall force; so does a side-wall row whose contact switched ("frozen").
    2. Density: rho = rho_fine - div(alpha D), D = the half steps' time-integrated face
       fluxes minus the full step's (so alpha = 1 everywhere is 2 rho_fine - rho_coarse);
       alpha per face is Zalesak's flux-corrected-transport limiter for the bounds
       0 <= rho <= rho_max (each cell's outgoing corrections at most its mass, incoming
       at most its room; a cell below RHO_FCT_TINY gives none), and 0 at the faces of
       frozen cells. Exact in mass.
    3. T: 2 T_fine - T_coarse where it is >= T_floor, else T_fine. T_fine too in a cell that
       is frozen, empty (rho <= RHO_FCT_TINY) or whose density correction was limited: the
       expansion is not smooth there. From a state of a 256 x 161 run at t = 90 t0 the hot
       vacuum gas beside a side wall went non-finite at 91.15 t0 when T and the velocities
       were extrapolated there (in full, or weighted by the FCT factor), and stayed finite
       without. u, w: extrapolated unless a cell beside the face keeps its T.
    INFO_ORDER_FALLBACK: the cells that kept (part of) their first-order result (frozen,
    a limited correction face, or T) in this step.
    """
    nx, nz = rho_n.shape
    for q in _SUM_SLOTS:
        info[q] += info_c[q] + info_h[q]
    for q in _MAX_SLOTS:
        info[q] = max(info[q], info_c[q], info_h[q])
    info[INFO_DT_STABLE] = min(info[INFO_DT_STABLE], info_c[INFO_DT_STABLE])
    dx = par[P_DX]
    dz = par[P_DZ]
    has_x = nx > 1
    xw = par[P_XWALL] >= 0.0
    rho_max = par[P_NUMAX] * 4.0 / PI
    Tfl = par[P_TFLOOR]
    # 1. frozen columns and rows
    col = np.zeros(nx, dtype=np.bool_)
    for i in range(nx):
        if cb_c[i] != cb_h[i] or cb_c[i] != con_bot[i] or ct_c[i] != ct_h[i] or ct_c[i] != con_top[i]:
            col[i] = True
        if con_bot[i] < 0.5 and 2.0 * w_n[i, 0] - w_c[i, 0] < 0.0:
            col[i] = True
        if con_top[i] < 0.5 and 2.0 * w_n[i, nz] - w_c[i, nz] > 0.0:
            col[i] = True
    row = np.zeros(nz, dtype=np.bool_)
    for k in range(side.shape[1]):  # side walls: a contact switch of a wall row
        for r in (SIDE_CON_LEFT, SIDE_CON_RIGHT):
            if side_c[r, k] != side_h[r, k] or side_c[r, k] != side[r, k]:
                row[k] = True
    # 2. the density correction's FCT factors: r_out (of a donor), r_in (of a receiver)
    r_out = np.empty((nx, nz))
    r_in = np.empty((nx, nz))
    fb = np.zeros((nx, nz))  # 1: the cell keeps (part of) its first-order result
    first = np.zeros((nx, nz), dtype=np.bool_)  # T and the faces beside keep first order
    for i in prange(nx):
        ip = (i + 1) % nx
        for k in range(nz):
            if col[i] or row[k]:
                r_out[i, k] = 0.0
                r_in[i, k] = 0.0
                fb[i, k] = 1.0
                first[i, k] = True
                continue
            p_out = (max(Dz[i, k + 1], 0.0) + max(-Dz[i, k], 0.0)) / dz
            p_in = (max(-Dz[i, k + 1], 0.0) + max(Dz[i, k], 0.0)) / dz
            if has_x:
                p_out += (max(Dx[ip, k], 0.0) + max(-Dx[i, k], 0.0)) / dx
                p_in += (max(-Dx[ip, k], 0.0) + max(Dx[i, k], 0.0)) / dx
            # a cell below RHO_FCT_TINY gives no correction: at denormal densities the
            # 1e-12 margin is lost to round-off (the nx columns and the x-uniform fast path
            # then zeroed different round-off negatives)
            empty = rho_n[i, k] <= RHO_FCT_TINY
            have = 0.0 if empty else rho_n[i, k] * (1.0 - 1e-12)
            room = (rho_max - rho_n[i, k]) * (1.0 - 1e-12)
            r_out[i, k] = 1.0
            r_in[i, k] = 1.0
            if p_out > have:
                r_out[i, k] = max(have, 0.0) / p_out
                fb[i, k] = 1.0
            if p_in > room:
                r_in[i, k] = max(room, 0.0) / p_in
                fb[i, k] = 1.0
            # limited, or empty whatever its (round-off) corrections, so round-off cannot flip it
            first[i, k] = fb[i, k] != 0.0 or empty
    # limited correction fluxes, in place (each column its own faces)
    for i in prange(nx):
        im = (i - 1) % nx
        for k in range(1, nz):
            d = Dz[i, k]
            if d > 0.0:  # from cell k-1 up to cell k
                Dz[i, k] = d * min(r_out[i, k - 1], r_in[i, k])
            else:
                Dz[i, k] = d * min(r_out[i, k], r_in[i, k - 1])
        if has_x and not (xw and i == 0):
            for k in range(nz):
                d = Dx[i, k]
                if d > 0.0:  # from cell i-1 (left) to cell i
                    Dx[i, k] = d * min(r_out[im, k], r_in[i, k])
                else:
                    Dx[i, k] = d * min(r_out[i, k], r_in[im, k])
    # 2b, 3. the new state
    cnt = np.zeros((nx, 3))  # largest rho, fallback cells, round-off negative densities
    for i in prange(nx):
        ip = (i + 1) % nx
        for k in range(nz):
            r = rho_n[i, k] - (Dz[i, k + 1] - Dz[i, k]) / dz
            if has_x:
                r -= (Dx[ip, k] - Dx[i, k]) / dx
            if r < 0.0:  # round-off only (the limiter keeps a 1e-12 margin)
                r = 0.0
                cnt[i, 2] += 1.0
            rho_n[i, k] = r
            if r > cnt[i, 0]:
                cnt[i, 0] = r
            # T: extrapolated unless the cell is frozen, empty or its density limited
            if not first[i, k]:
                t = T_n[i, k] + (T_n[i, k] - T_c[i, k])
                if t >= Tfl:
                    T_n[i, k] = t
                else:
                    fb[i, k] = 1.0
            cnt[i, 1] += fb[i, k]
        if not col[i]:
            for k in range(nz + 1):  # w: extrapolated unless a cell beside it is not
                if not ((k > 0 and first[i, k - 1]) or (k < nz and first[i, k])):
                    w_n[i, k] += w_n[i, k] - w_c[i, k]
            S_bot[i] = (S_bot[i] + Sb_h[i]) - Sb_c[i]
            S_top[i] = (S_top[i] + St_h[i]) - St_c[i]
        else:
            S_bot[i] = 0.5 * (S_bot[i] + Sb_h[i])
            S_top[i] = 0.5 * (S_top[i] + St_h[i])
    nu_faces = u_n.shape[0]  # nx faces (periodic) or nx + 1 (side walls)
    for j in prange(nu_faces):
        # the cells beside x-face j: j - 1 and j (periodic wrap; a side wall has one)
        has_left = j > 0 or not xw
        has_right = j < nx
        jl = (j - 1) % nx
        for k in range(nz):  # u: extrapolated unless a cell beside it is not
            if not ((has_left and first[jl, k]) or (has_right and first[j, k])):
                u_n[j, k] += u_n[j, k] - u_c[j, k]
    for k in range(side.shape[1]):
        for r in (SIDE_S_LEFT, SIDE_S_RIGHT):
            if row[k]:
                side[r, k] = 0.5 * (side[r, k] + side_h[r, k])
            else:
                side[r, k] = (side[r, k] + side_h[r, k]) - side_c[r, k]
    rmax = 0.0
    n_fb = 0.0
    for i in range(nx):
        if cnt[i, 0] > rmax:
            rmax = cnt[i, 0]
        n_fb += cnt[i, 1]
        info[INFO_NEG_DENSITY] += cnt[i, 2]
    info[INFO_ORDER_FALLBACK] = n_fb
    info[INFO_NU_MAX] = 0.25 * PI * rmax
    wall_totals(S_bot, S_top, con_bot, con_top, par[P_DX], info, side, par[P_DZ])
    return OK
