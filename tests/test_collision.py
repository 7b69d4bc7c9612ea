"""Two-disk head-on collisions against Eqs. 5-6 (t_c and e), for S-S, L-S and L-L at rho = 1.4."""

import numpy as np
import pytest

from jamsweep import units
from jamsweep.kernel.integrate import VX
from jamsweep.protocol import State

RHO = 1.4
DIAM = {"ss": (1 / RHO, 1 / RHO), "ls": (1.0, 1 / RHO), "ll": (1.0, 1.0)}


def collide(pair: str, dt_fraction: float, k_n=1e4, eta_n=1.0, v0=1.0):
    """Contact duration and restitution of a head-on collision at h = dt_fraction * t_c(pair).

    The contact's start and end are interpolated linearly between steps from the gap
    |x_1 - x_2| - (r_1 + r_2); the restitution is the ratio of relative velocities long after and
    long before the contact (no force acts outside it)."""
    d1, d2 = DIAM[pair]
    m_ij = units.pair_mass(RHO, pair)
    tc = units.contact_time(k_n, eta_n, m_ij)
    h = dt_fraction * tc
    L = 20.0
    gap0 = 10 * h * v0  # start 10 steps before contact
    pos = np.array([[5.0, 5.0], [5.0 + 0.5 * (d1 + d2) + gap0, 5.0]])
    vel = np.array([[0.5 * v0, 0.0], [-0.5 * v0, 0.0]])
    st = State.from_arrays(pos, np.array([d1, d2]), L, vel, skin=0.3)
    st.compute_forces(1.0, k_n, eta_n)
    n_steps = int(2 * tc / h) + 20
    gaps = np.empty(n_steps + 1)
    gaps[0] = gap0
    for k in range(1, n_steps + 1):
        st.advance(1, h, k_n, eta_n, skin=0.3, step0=k - 1)
        x = st.by_id(st.x)
        gaps[k] = abs(x[1] - x[0]) - 0.5 * (d1 + d2)
    inside = np.flatnonzero(gaps < 0)
    a, b = inside[0], inside[-1]
    t_start = (a - 1 + gaps[a - 1] / (gaps[a - 1] - gaps[a])) * h
    t_end = (b + gaps[b] / (gaps[b] - gaps[b + 1])) * h
    v = st.by_id(st.P[VX])
    e = (v[1] - v[0]) / v0
    return t_end - t_start, e, tc, units.restitution(k_n, eta_n, m_ij)


@pytest.mark.parametrize("pair", ["ss", "ls", "ll"])
def test_contact_time_and_restitution_at_report_step(pair):
    duration, e, tc, e_exact = collide(pair, 0.01)
    assert duration == pytest.approx(tc, rel=1e-3)
    assert e == pytest.approx(e_exact, rel=1e-3)


def _orders(errs):
    return [errs[k] / errs[k + 1] for k in range(len(errs) - 1)]


def test_elastic_collision_converges_at_second_order():
    """eta_n = 0: velocity Verlet; halving h divides the t_c error by ~4, the e error by more."""
    errs_t, errs_e = [], []
    for frac in (0.04, 0.02, 0.01):
        duration, e, tc, _ = collide("ss", frac, eta_n=0.0)
        errs_t.append(abs(duration - tc) / tc)
        errs_e.append(abs(e - 1.0))
    assert all(3.5 < r < 4.5 for r in _orders(errs_t)), errs_t
    assert all(r > 3.5 for r in _orders(errs_e)), errs_e


def test_damped_collision_converges_at_second_order():
    """With the dashpot the predicted velocity v + h/2 a keeps the scheme second order. (Measured:
    feeding the dashpot the half-step velocity, as plain velocity Verlet does, makes the t_c error
    first order, 2e-4 instead of 4e-5 at h = t_c/100.)"""
    errs_t, errs_e = [], []
    for frac in (0.02, 0.01, 0.005):
        duration, e, tc, e_exact = collide("ss", frac)
        errs_t.append(abs(duration - tc) / tc)
        errs_e.append(abs(e - e_exact) / e_exact)
    assert all(3.5 < r < 4.5 for r in _orders(errs_t)), errs_t
    assert all(r > 3.0 for r in _orders(errs_e)), errs_e
