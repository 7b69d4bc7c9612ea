"""The scene protocol: exact landing on the target, reproducibility, stop rules, failures."""

import numpy as np
import pytest
from conftest import brute_force_pairs, make_spec

from jamsweep.sim import units
from jamsweep.sim.result import final_phi
from jamsweep.sim.run import run_scene
from jamsweep.sim.scene import Scene


def test_growth_lands_exactly_on_target():
    """The growth scale reaches exactly 1 at n_growth = ceil(t_0 / h), the series' phi reaches the
    target, and the kernel's contacts at the end of growth are those of the final radii."""
    spec = make_spec(grid={"phi": [0.84]}, relax={"method": "damped", "max_time": 1.0})
    scene = Scene(spec)
    assert scene.scale(scene.n_growth) == 1.0 > scene.scale(scene.n_growth - 1)
    t0 = units.growth_time(0.04, 0.7)
    assert (scene.n_growth - 1) * spec.h < t0 <= scene.n_growth * spec.h
    st = scene._make_state()
    scene._grow(st)
    assert scene.step == scene.n_growth
    m = st.stats(1.0, spec.k_n)
    ref = brute_force_pairs(st.x, st.y, st.R, st.L)  # R: the final radii (s = 1)
    assert m.contacts == len(ref)
    assert final_phi(run_scene(spec)) == pytest.approx(0.84, abs=1e-12)


def test_bitwise_reproducible_from_seed():
    spec = make_spec(grid={"phi": [0.88]}, relax={"method": "hybrid", "damped_time": 2.0})
    a, b = run_scene(spec), run_scene(spec)
    assert np.array_equal(a.final_positions, b.final_positions)
    assert np.array_equal(a.growth_velocities, b.growth_velocities)
    other = run_scene(
        make_spec(
            grid={"phi": [0.88], "seeds": [2]}, relax={"method": "hybrid", "damped_time": 2.0}
        )
    )
    assert not np.array_equal(a.initial_positions, other.initial_positions)


def test_chunking_does_not_change_the_trajectory():
    """Checks between chunks are read-only: cutting the run differently gives the same bits."""
    a = run_scene(
        make_spec(integration={"check_interval": 100}, relax={"method": "damped", "max_time": 0.5})
    )
    b = run_scene(
        make_spec(integration={"check_interval": 37}, relax={"method": "damped", "max_time": 0.5})
    )
    assert np.array_equal(a.growth_positions, b.growth_positions)
    assert np.array_equal(a.growth_velocities, b.growth_velocities)


def test_sample_shares_random_numbers_across_phi():
    """One sample (rho, seed, N) draws the same random numbers, in units of L, at every phi."""
    sa, sb = make_spec(grid={"phi": [0.84]}), make_spec(grid={"phi": [0.86]})
    assert sa.sample_entropy == sb.sample_entropy and sa.run_id != sb.run_id
    assert make_spec(grid={"seeds": [2]}).sample_entropy != sa.sample_entropy
    from jamsweep.sim.placement import initial_configuration

    pa, pb = (initial_configuration(s)[0] / s.box_length for s in (sa, sb))
    same = np.all(np.abs(pa - pb) < 1e-12, axis=1)
    # RSA rejections differ with the disks' size relative to L, the first disks coincide
    assert 1 <= same.sum() < len(same)


def test_random_init_is_not_mistaken_for_an_instability():
    res = run_scene(
        make_spec(growth={"init": "random"}, relax={"method": "damped", "max_time": 5.0})
    )
    assert res.status == "complete", res.message


def test_too_large_time_step_fails_cleanly():
    res = run_scene(make_spec(grid={"phi": [0.9]}, integration={"dt_fraction": 0.5}))
    assert res.status == "failed"
    assert res.stop_reason.startswith("failed:")
    assert "dt_fraction" in res.message and "t =" in res.message


@pytest.mark.parametrize("method", ["damped", "hybrid", "fire"])
def test_dilute_packing_is_classified_unjammed(method):
    res = run_scene(make_spec(grid={"phi": [0.6]}, relax={"method": method, "max_time": 50.0}))
    assert res.stop_reason == "unjammed"


def test_dense_packing_is_not_classified_unjammed():
    res = run_scene(make_spec(grid={"phi": [0.9]}, relax={"method": "damped", "max_time": 30.0}))
    assert res.stop_reason in ("ke_threshold", "max_time")
    assert res.final.contacts > 64


def test_fire_reaches_a_tight_force_tolerance():
    """x = x_ref + u keeps force round-off ~eps |x_ij|: at N = 1024 (L ~ 30, where plain
    positions would leave k_n eps L ~ 1e-11 of force noise) FIRE reaches max|F_i| < 1e-12 <f>."""
    res = run_scene(
        make_spec(
            system={"n_particles": 1024},
            grid={"phi": [0.86]},
            relax={"method": "fire", "force_tolerance": 1e-12},
        )
    )
    assert res.stop_reason == "force_tolerance"
    assert res.final.fire_max_force < 1e-12 * res.final.fire_mean_contact_force
    # from the stored (rounded) positions the residual is the eps L round-off, far below 1e-9
    assert res.final.residual_force < 1e-9


def test_fire_step_cap_is_a_stop_reason():
    res = run_scene(make_spec(relax={"method": "fire", "fire_max_steps": 10}))
    assert res.status == "complete" and res.stop_reason == "fire_max_steps"
    assert res.steps_fire == 10


def test_hybrid_lands_in_the_long_damped_runs_basin():
    """A damped phase, then FIRE, gives the state of the long damped run (physics.md section 5)."""
    long = run_scene(
        make_spec(
            grid={"phi": [0.9]},
            relax={"method": "damped", "max_time": 400.0, "ke_threshold": 1e-14},
        )
    )
    assert long.stop_reason == "ke_threshold"
    hyb = run_scene(make_spec(grid={"phi": [0.9]}, relax={"method": "hybrid"}))
    assert hyb.stop_reason == "force_tolerance"
    assert hyb.final.pressure == pytest.approx(long.final.pressure, rel=1e-6)
    d = hyb.final_positions - long.final_positions
    d -= hyb.box_length * np.rint(d / hyb.box_length)
    d -= d.mean(axis=0)  # FIRE's velocity mixing does not conserve momentum: a rigid shift
    assert np.sqrt(np.mean(np.sum(d**2, axis=1))) < 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_hybrid_matches_long_damped_near_phi_c(seed):
    """N = 256 at phi = 0.86 (~0.02 above phi_c), where soft modes are slow: same basin."""
    grid = {"phi": [0.86], "seeds": [seed]}
    long = run_scene(
        make_spec(
            system={"n_particles": 256},
            grid=grid,
            relax={"method": "damped", "max_time": 3000.0, "ke_threshold": 1e-13},
        )
    )
    hyb = run_scene(make_spec(system={"n_particles": 256}, grid=grid, relax={"method": "hybrid"}))
    assert long.stop_reason == "ke_threshold" and hyb.stop_reason == "force_tolerance"
    assert hyb.final.pressure == pytest.approx(long.final.pressure, rel=1e-5)


def test_nonfinite_state_fails_cleanly(monkeypatch):
    """A NaN that appears mid-run stops it with failed:nonfinite, never a crash or a NaN table."""
    from jamsweep.sim.kernel.integrate import VX

    orig = Scene._grow

    def poisoned(self, st):
        st.P[VX][3] = np.nan
        orig(self, st)

    monkeypatch.setattr(Scene, "_grow", poisoned)
    res = run_scene(make_spec())
    assert res.status == "failed" and res.stop_reason == "failed:nonfinite"
    assert "t =" in res.message and "step" in res.message


def test_impossible_rsa_fails_cleanly():
    """phi(0) = 0.9 * 0.99^2 is far above the RSA limit: a clear init failure, no hang."""
    res = run_scene(
        make_spec(
            system={"n_particles": 16}, grid={"phi": [0.9]}, growth={"initial_fraction": 0.99}
        )
    )
    assert res.stop_reason == "failed:init" and "RSA" in res.message


@pytest.mark.parametrize("measure", ["all", "network"])
def test_damped_stops_on_kinetic_threshold(measure):
    res = run_scene(
        make_spec(
            system={"n_particles": 32},
            grid={"phi": [0.9]},
            relax={"method": "damped", "ke_threshold": 1e-8, "ke_measure": measure},
        )
    )
    assert res.stop_reason == "ke_threshold"
    key = "kinetic_energy" if measure == "all" else "kinetic_energy_network"
    assert getattr(res.final, key) < 1e-8


def test_network_kinetic_energy_ignores_free_particles():
    from jamsweep.sim.kernel.integrate import MASS, VX, kinetic_energy, new_particle_array

    P = new_particle_array(3)
    P[MASS] = 1.0
    P[VX] = [1.0, 2.0, 3.0]
    k_all, k_net = kinetic_energy(P, 1.0, np.array([2, 0, 1]))
    assert k_all == pytest.approx(0.5 * 14) and k_net == pytest.approx(0.5 * 10)


def test_unjammed_watch():
    from jamsweep.sim.stops import UnjammedWatch

    def verdicts(watch, checks):
        """The watch's verdict at each (t, U, K) in turn, its open window carried along."""
        since, out = None, []
        for t_relax, elastic, kinetic in checks:
            unjammed, since = watch.verdict(since, t_relax, elastic, kinetic)
            out.append(unjammed)
        return out

    t = np.arange(0, 200, 0.1)
    # jammed: static U = 1e-6 while K decays exponentially: never unjammed
    w = UnjammedWatch(16, 1.0, 1e-7, 5.0)
    k = 1e-3 * np.exp(-t / 5)
    assert not any(verdicts(w, zip(t, 1e-6 + 0.5 * k, k, strict=True)))
    # cooling gas: U = K / 2, K ~ t^-2: unjammed once K < 1e-7 has held for 5 t_u
    k = 1e-3 / (1 + t) ** 2
    hits = t[verdicts(w, zip(t, 0.5 * k, k, strict=True))]
    t_cold = t[np.argmax(k < 1e-7)]
    assert len(hits) and hits[0] == pytest.approx(t_cold + 5.0, abs=0.11)
    # a single jammed-looking check resets the window
    w = UnjammedWatch(0, 1.0, 1.0, 1.0)
    checks = [(0.0, 0.1, 0.5), (0.9, 0.1, 0.5), (1.0, 1.0, 0.5), (1.5, 0.1, 0.5), (2.5, 0.1, 0.5)]
    assert verdicts(w, checks) == [False, False, False, False, True]


def test_energy_relative_threshold_stops_damped_relaxation_when_k_is_a_fraction_of_u():
    relax = {"method": "damped", "ke_threshold": 1e-30, "max_time": 400.0}
    base = make_spec(grid={"phi": [0.9]}, relax=relax)
    rel = make_spec(grid={"phi": [0.9]}, relax=relax | {"ke_relative": 1e-4})
    assert rel.run_id != base.run_id
    damped = {"method": "damped"}
    off = make_spec(relax=damped | {"ke_relative": 0.0})
    assert off.run_id == make_spec(relax=damped).run_id  # off: not in the id
    res = run_scene(rel)
    assert res.stop_reason == "ke_threshold"
    k, u = res.final.kinetic_energy_network, res.final.elastic_energy
    assert 0 < k < 1e-4 * u
    assert run_scene(base).stop_reason == "max_time"  # 1e-30 alone is never reached
