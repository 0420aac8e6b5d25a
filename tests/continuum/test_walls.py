"""The cavitation (new) and no-penetration (old) normal wall conditions (SPEC §4)."""
import numpy as np
import pytest

from .conftest import layer, make_solver


def settle(s, st, t=20.0):
    s.advance(st, t, lambda t_: (0.0, -1.0))


def test_cavitation_wall_releases_instead_of_pulling():
    """Gravity flips upward: holding the layer on the floor would need a pull."""
    s = make_solver(nz=81, bc="new")
    st = layer(s)
    settle(s, st)
    assert s.report.contact_bot.min() == 1.0 and s.report.S_bot.min() > 0.0
    m0 = s.mass(st)
    forces, w0, contact = [], [], []
    s.advance(st, st.t + 2.0, lambda t: (0.0, +1.0),
              lambda st_, dt, r: (forces.append(r.S_bot.copy()), w0.append(st_.w[:, 0].copy()),
                                  contact.append(r.contact_bot.copy())))
    forces, w0, contact = map(np.array, (forces, w0, contact))
    released = contact[:, 0] == 0.0
    assert released[-len(released) // 2:].all()  # released for good
    assert np.all(forces[released] == 0.0)  # zero wall stress while released
    assert w0[released].max() > 0.1  # the fluid leaves the wall: w_n free and positive
    assert abs(s.mass(st) / m0 - 1) < 1e-13  # yet no mass flows through the wall
    assert forces.min() >= 0.0  # the wall never pulls


def test_no_penetration_wall_pulls():
    """The old condition holds w = 0 and needs tension when gravity points away."""
    s = make_solver(nz=81, bc="old")
    st = layer(s)
    settle(s, st)
    forces = []
    s.advance(st, st.t + 0.5, lambda t: (0.0, +1.0), lambda st_, dt, r: forces.append(r.S_bot[0]))
    assert min(forces) < -0.05 * s.mass(st) / s.grid.width  # tension
    assert np.all(st.w[:, 0] == 0.0)


def test_recontact_when_fluid_moves_into_wall():
    s = make_solver(nz=81, bc="new")
    st = layer(s)
    settle(s, st)
    s.advance(st, st.t + 1.5, lambda t: (0.0, +1.0))
    assert s.report.contact_bot[0] == 0.0
    states = []
    s.advance(st, st.t + 8.0, lambda t: (0.0, -1.0),
              lambda st_, dt, r: states.append((r.contact_bot[0], r.S_bot[0])))
    contact = np.array([c for c, _ in states])
    first = int(np.argmax(contact == 1.0))
    assert contact[first] == 1.0 and first > 0  # released first, then contact again
    assert max(S for _, S in states[first:]) > 0.0  # the wall pushes again
    assert s.report.contact_bot[0] == 1.0


def test_wall_force_balances_weight_at_rest():
    s = make_solver(nz=81, bc="new")
    st = layer(s)
    settle(s, st, 40.0)
    M = s.mass(st)
    assert s.report.S_bot.sum() * s.grid.dx / M == pytest.approx(1.0, abs=2e-3)
