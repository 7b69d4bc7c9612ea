"""Two-disk head-on collisions against Eqs. 5-6 (t_c and e), for S-S, L-S and L-L at rho = 1.4."""

import numpy as np
import pytest

from jamsweep.sim import units
from jamsweep.sim.kernel.integrate import VX
from jamsweep.sim.kernel.records import MDNumerics
from jamsweep.sim.state import State

RHO = 1.4
DIAM = {"ss": (1 / RHO, 1 / RHO), "ls": (1.0, 1 / RHO), "ll": (1.0, 1.0)}


def collide(pair: str, dt_fraction: float, k_n=1e4, eta_n=1.0, v0=1.0, phase=0.37):
    """Contact duration and restitution of a head-on collision.

    h = dt_fraction * t_c(S-S), as in a run, whatever the pair; the contact starts `phase` of a
    step after a time step (not on one). Start and end are interpolated linearly between steps
    from the gap |x_1 - x_2| - (r_1 + r_2); the restitution is the ratio of relative velocities
    long after and long before the contact (no force acts outside it)."""
    d1, d2 = DIAM[pair]
    m_ij = units.pair_mass(RHO, pair)
    tc = units.contact_time(k_n, eta_n, m_ij)
    h = dt_fraction * units.contact_time(k_n, eta_n, units.pair_mass(RHO, "ss"))
    L = 20.0
    gap0 = (10 + phase) * h * v0
    pos = np.array([[5.0, 5.0], [5.0 + 0.5 * (d1 + d2) + gap0, 5.0]])
    vel = np.array([[0.5 * v0, 0.0], [-0.5 * v0, 0.0]])
    st = State.from_arrays(pos, np.array([d1, d2]), L, vel, skin=0.3)
    st.compute_forces(1.0, k_n, eta_n)
    n_steps = int(2 * tc / h) + 20
    gaps = np.empty(n_steps + 1)
    gaps[0] = gap0
    for k in range(1, n_steps + 1):
        st.advance(MDNumerics.of(k_n, eta_n, h, 0.3), 1, step0=k - 1)
        x = st.by_id(st.x)
        gaps[k] = abs(x[1] - x[0]) - 0.5 * (d1 + d2)
    inside = np.flatnonzero(gaps < 0)
    a, b = inside[0], inside[-1]
    t_start = (a - 1 + gaps[a - 1] / (gaps[a - 1] - gaps[a])) * h
    t_end = (b + gaps[b] / (gaps[b] - gaps[b + 1])) * h
    v = st.by_id(st.P[VX])
    e = (v[1] - v[0]) / v0
    return t_end - t_start, e, tc, units.restitution(k_n, eta_n, m_ij)


PHASES = (0.0, 0.13, 0.37, 0.5, 0.71, 0.93)


def worst_errors(pair: str, dt_fraction: float, eta_n: float = 1.0) -> tuple[float, float]:
    """Largest relative errors of t_c and e over contact entry phases."""
    errs = []
    for phase in PHASES:
        duration, e, tc, e_exact = collide(pair, dt_fraction, eta_n=eta_n, phase=phase)
        errs.append((abs(duration - tc) / tc, abs(e - e_exact) / e_exact))
    return max(t for t, _ in errs), max(e for _, e in errs)


@pytest.mark.parametrize("pair", ["ss", "ls", "ll"])
def test_contact_time_and_restitution_at_report_step(pair):
    """h = t_c(S-S)/100: t_c and e within 1e-3 of Eqs. 5-6 for every pair and entry phase."""
    err_t, err_e = worst_errors(pair, 0.01)
    assert err_t < 1e-3 and err_e < 1e-3, (err_t, err_e)


def test_elastic_collision_converges_at_second_order():
    """eta_n = 0: velocity Verlet, the force is continuous at contact: second order in t_c and e."""
    errs = [worst_errors("ss", f, eta_n=0.0) for f in (0.04, 0.02, 0.01)]
    for k in range(2):
        assert 3.5 < errs[k][0] / errs[k + 1][0] < 4.5, errs
        assert errs[k][1] / errs[k + 1][1] > 3.5, errs


def test_damped_collision_orders():
    """With the dashpot, t_c stays second order (the dashpot sees the predicted velocity
    v + h/2 a; measured: fed the half-step velocity, as plain velocity Verlet does, the t_c error
    is first order, 2e-4 instead of 4e-5 at h = t_c/100). The unclipped dashpot makes the force
    jump by eta_n v_n at entry and exit, which a step does not resolve: the e error is first order
    (~ eta_0 h). L-S shows it; for S-S, t_c/h = 1/dt_fraction is a whole number of steps, so exit
    and entry phases coincide and the two jumps' errors cancel to second order."""
    errs = [worst_errors("ls", f) for f in (0.02, 0.01, 0.005)]
    for k in range(2):
        assert 3.5 < errs[k][0] / errs[k + 1][0] < 4.5, errs
        assert errs[k][1] / errs[k + 1][1] > 1.6, errs
    ss = [worst_errors("ss", f) for f in (0.02, 0.01)]
    assert ss[0][1] / ss[1][1] > 3.5, ss
