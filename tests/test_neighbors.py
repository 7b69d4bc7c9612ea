"""Verlet-list forces against brute force over all periodic images, and no contact ever missed."""

import numpy as np
from conftest import brute_force_pairs, make_spec
from hypothesis import given, settings
from hypothesis import strategies as st

from jamsweep.sim.kernel import contact
from jamsweep.sim.scene import Scene
from jamsweep.sim.state import State
from jamsweep.sim.units import box_length

K_N, ETA_N = 1e4, 1.0


def brute_force_forces(pos, vel, diam, L, s):
    """Eq. 1 over every overlapping image pair (numpy, O(N^2 images))."""
    r = 0.5 * s * diam
    pairs = brute_force_pairs(pos[:, 0].copy(), pos[:, 1].copy(), r, L)
    f = np.zeros_like(pos)
    for i, j, sx, sy in pairs:
        d = pos[i] - pos[j] + np.array([sx, sy]) * L
        dist = np.hypot(*d)
        n = d / dist
        fn = K_N * (r[i] + r[j] - dist) - ETA_N * np.dot(vel[i] - vel[j], n)
        f[i] += fn * n
        f[j] -= fn * n
    return f, len(pairs)


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(2, 48).map(lambda k: 2 * (k // 2) if k > 2 else 2),
    phi=st.floats(0.3, 0.95),
    rho=st.floats(1.0, 4.0),
    s=st.floats(0.6, 1.0),
    seed=st.integers(0, 2**31 - 1),
)
def test_list_forces_equal_brute_force(n, phi, rho, s, seed):
    """Random overlapping configurations, including tiny boxes (N = 2: a disk sees its own
    images and several images of its neighbour)."""
    rng = np.random.default_rng(seed)
    L = box_length(n, phi, rho)
    diam = np.where(np.arange(n) < n // 2, 1.0, 1.0 / rho)
    pos = rng.random((n, 2)) * L
    vel = rng.normal(size=(n, 2))
    state = State.from_arrays(pos, diam, L, vel, s=s)
    state.compute_forces(s, K_N, ETA_N)
    f_ref, n_pairs = brute_force_forces(pos, vel, diam, L, s)
    scale = max(1.0, np.abs(f_ref).max())
    assert np.allclose(state.forces_by_id(), f_ref, rtol=0, atol=1e-12 * scale)
    stats = state.stats(s, K_N)
    assert stats.contacts == n_pairs


def test_self_image_bond_in_a_tiny_box():
    """N = 2 at phi = 0.9, rho = 4: L < sigma_L, so the large disk overlaps its own images."""
    L = box_length(2, 0.9, 4.0)
    assert L < 1.0
    pos = np.array([[0.1, 0.2], [0.5, 0.6]])
    diam = np.array([1.0, 0.25])
    state = State.from_arrays(pos, diam, L)
    stats = state.stats(1.0, K_N)
    _, n_pairs = brute_force_forces(pos, np.zeros((2, 2)), diam, L, 1.0)
    assert stats.contacts == n_pairs >= 2  # two self-image bonds at least
    assert stats.pressure > 0


def test_no_contact_missed_along_a_growth_run():
    """Compare the list's contacts with brute force along a whole growth (N = 128, a small skin
    that forces many rebuilds; the rebuild test must account for growing radii): after every
    step through the last 2000 steps of growth and the first 1000 of relaxation, after every 10
    steps before."""
    spec = make_spec(
        system={"n_particles": 128},
        grid={"phi": [0.88]},
        integration={"check_interval": 10, "skin": 0.05},
    )
    scene = Scene(spec)
    state = scene._make_state()
    checks = 0
    while scene.step < scene.n_growth + 1000:
        every_step = scene.step >= scene.n_growth - 2000
        m = scene._md(state, 1 if every_step else 10)
        r = state.R * scene.scale(scene.step)
        pairs = brute_force_pairs(state.x, state.y, r, state.L)
        assert m.contacts == len(pairs), f"step {scene.step}"
        checks += 1
    assert checks > 9000 and state.rebuilds[0] > 100


def test_reference_separations_match_positions():
    L = 6.0
    pos = np.random.default_rng(1).random((40, 2)) * L
    state = State.from_arrays(pos, np.full(40, 0.8), L)
    m = state.nb_start[-1]
    dx0, dy0 = np.empty(m), np.empty(m)
    contact.reference_separations(
        state.x, state.y, state.L, state.nb_start, state.pairs, state.shift, dx0, dy0
    )
    i, j = state.pairs[:, :m].astype(np.int64)
    assert np.array_equal(i, np.repeat(np.arange(40), np.diff(state.nb_start)))  # CSR order
    d = np.stack([state.x[i] - state.x[j], state.y[i] - state.y[j]])
    d -= L * np.rint(d / L)  # minimum image: unique in this box
    assert m > 0 and np.allclose(np.stack([dx0, dy0]), d, rtol=0, atol=1e-12)
