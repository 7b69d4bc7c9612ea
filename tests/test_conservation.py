"""Momentum conservation once growth stops; energy conservation without damping (drift ~ h^2)."""

import numpy as np
from conftest import make_spec, random_disks

from jamsweep.sim import units
from jamsweep.sim.kernel.integrate import MASS, VX, VY
from jamsweep.sim.kernel.records import MDNumerics
from jamsweep.sim.run import run_scene
from jamsweep.sim.scene import Scene
from jamsweep.sim.state import State


def momentum(st: State, s: float = 1.0) -> np.ndarray:
    m = s * s * st.P[MASS]
    return np.array([np.sum(m * st.P[VX]), np.sum(m * st.P[VY])])


def test_momentum_conserved_after_growth():
    spec = make_spec(system={"n_particles": 128}, grid={"phi": [0.88]})
    scene = Scene(spec)
    st = scene._make_state()
    scene._grow(st)
    p0 = momentum(st)
    scale = np.sum(st.P[MASS] * np.hypot(st.P[VX], st.P[VY]))
    assert scale > 1e-3  # there is momentum to lose: the particles move
    for _ in range(20):
        scene._md(st, 500)
    assert np.max(np.abs(momentum(st) - p0)) < 1e-13 * scale


def energy(st: State, k_n: float) -> float:
    stats = st.stats(1.0, k_n)
    return (stats.kinetic_energy + stats.elastic_energy) * st.n


def energy_error(dt_fraction: float, t_total: float = 2.0, n: int = 64) -> float:
    """Max |E(t) - E(0)| / E(0), undamped, at h = dt_fraction * t_c, from a jammed packing
    (N = n, phi = 0.9, FIRE-relaxed) given random velocities: contacts open and close, but
    the packing stays jammed."""
    k_n, rho = 1e4, 1.4
    spec = make_spec(system={"n_particles": n}, grid={"phi": [0.9]}, relax={"method": "fire"})
    res = run_scene(spec)
    assert res.stop_reason == "force_tolerance"
    rng = np.random.default_rng(4)
    st = State.from_arrays(
        res.final_positions, res.diameters, res.box_length, rng.normal(0, 0.2, (n, 2))
    )
    st.compute_forces(1.0, k_n, 0.0)
    h = units.time_step(k_n, 0.0, rho, dt_fraction)
    e0 = energy(st, k_n)
    n_steps = int(t_total / h)
    every = max(1, n_steps // 400)
    worst = 0.0
    step = 0
    while step < n_steps:
        st.advance(MDNumerics.of(k_n, 0.0, h, 0.2), every, step0=step)
        step += every
        worst = max(worst, abs(energy(st, k_n) - e0) / e0)
    return worst


def test_energy_conserved_without_damping_error_scales_as_h2():
    errs = [energy_error(f) for f in (0.02, 0.01, 0.005)]
    assert errs[-1] < 1e-5
    ratios = [errs[k] / errs[k + 1] for k in range(2)]
    assert all(3.0 < r < 5.0 for r in ratios), errs


def test_damping_only_removes_energy():
    """Without growth, the dashpot can only dissipate: E(t) never rises (beyond 1e-6 relative:
    the discrete energy of velocity Verlet fluctuates by O(h^2) around the true one)."""
    k_n, rho = 1e4, 1.4
    pos, diam, L = random_disks(64, 0.9, rho, seed=5)
    st = State.from_arrays(pos, diam, L)
    st.compute_forces(1.0, k_n, 1.0)
    h = units.time_step(k_n, 1.0, rho, 0.01)
    e_start = e_prev = energy(st, k_n)
    for k in range(50):
        st.advance(MDNumerics.of(k_n, 1.0, h, 0.2), 100, step0=100 * k)
        e = energy(st, k_n)
        assert e <= e_prev * (1 + 1e-6)
        e_prev = e
    assert e_prev < 0.9 * e_start
