"""The vibrated preset between "new" side walls (issue 15).

Before the fix the run stopped at t = 1.54 t0 (0.028 s, the first take-off) with a
non-finite value at dt_min: the floor row under the lifted layer is near-vacuum
(rho ~ 1e-7), and the explicit deferred MUSCL correction of the z-advection of u there is
weighted by corner mass fluxes (means over the dense row above) of 0.155 m/(sigma t0)
against a face inertia of 3.1e-7: a mass-flux Courant number of 4e4, one step gave
u = -10.4 sqrt(g sigma) (computed by hand from that state: 10.40). The correction is now
dropped where its Courant number exceeds 1 (counted, muscl_drop_u).
"""
import numpy as np

from granflow.config.loading import load_config
from granflow.continuum.solver import NET_NAMES
from granflow.scenarios.runner import prepare


def test_vibrated_preset_between_new_side_walls_runs_one_cycle_mirror_symmetric():
    cfg = load_config("vibrated", ["grid.x_boundary=walls", "grid.nx=4", "vibration.cycles=1"],
                      bc="new")
    s, setup = prepare(cfg)
    st = setup.initial.copy()
    m0 = s.mass(st)
    worst = 0.0
    scale = 0.0
    released = 0.0
    drops = 0.0
    j = NET_NAMES.index("muscl_drop_u")
    while st.t < setup.period - 1e-12:  # one drive cycle, through the take-off at 1.54 t0
        s.step(st, setup.body_force, dt_cap=setup.period - st.t)
        r = s.report
        # mirror symmetry: the two side walls carry the same force, row by row
        # (to round-off: the kernel's loops are not mirrored, so the sums differ in order)
        worst = max(worst, np.abs(r.side[0] - r.side[1]).max())
        scale = max(scale, np.abs(r.side[0]).max())
        released = max(released, 1.0 - r.frac_left)
        drops += r.nets[j]
        assert r.frac_left == r.frac_right
    assert st.t > 1.6  # past the old failure
    assert abs(s.mass(st) / m0 - 1.0) <= 1e-12
    assert worst <= 1e-10 * scale  # measured 1.3e-12 (scale ~ 2)
    assert released > 0.0   # the "new" side walls did release somewhere
    assert drops > 0.0      # the counted net acted (the floor row after take-off)
    for a in (st.rho, st.T, st.w):  # the state is mirror-symmetric in x
        assert np.abs(a - a[::-1]).max() <= 1e-9 * np.abs(a).max()
    assert np.abs(st.u + st.u[::-1]).max() <= 1e-9 * max(np.abs(st.u).max(), 1.0)
