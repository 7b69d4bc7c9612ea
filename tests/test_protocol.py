"""The scene protocol: exact landing on the target, reproducibility, stop rules, failures."""

import numpy as np
import pytest
from conftest import make_spec

from jamsweep import units
from jamsweep.protocol import Scene, final_phi, run_scene


def test_growth_lands_exactly_on_target():
    spec = make_spec(grid={"phi": [0.84]}, relax={"max_time": 1.0})
    res = run_scene(spec)
    assert res.status == "complete"
    assert final_phi(res) == pytest.approx(0.84, abs=1e-12)
    assert res.diameters.max() == 1.0 and res.diameters.min() == 1.0 / 1.4
    scene = Scene(spec)
    assert scene.scale(scene.n_growth) == 1.0
    assert scene.scale(scene.n_growth - 1) < 1.0
    t0 = units.growth_time(0.04, 0.7)
    assert (scene.n_growth - 1) * spec.h < t0 <= scene.n_growth * spec.h
    assert res.series["phi"][-1] == pytest.approx(0.84, abs=1e-12)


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
    a = run_scene(make_spec(integration={"check_interval": 100}, relax={"max_time": 0.5}))
    b = run_scene(make_spec(integration={"check_interval": 37}, relax={"max_time": 0.5}))
    assert np.array_equal(a.growth_positions, b.growth_positions)
    assert np.array_equal(a.growth_velocities, b.growth_velocities)


def test_sample_shares_random_numbers_across_phi():
    """One sample (rho, seed, N) draws the same random numbers, in units of L, at every phi."""
    sa, sb = make_spec(grid={"phi": [0.84]}), make_spec(grid={"phi": [0.86]})
    assert sa.sample_entropy == sb.sample_entropy and sa.run_id != sb.run_id
    assert make_spec(grid={"seeds": [2]}).sample_entropy != sa.sample_entropy
    from jamsweep.protocol import initial_configuration

    pa, pb = (initial_configuration(s)[0] / s.box_length for s in (sa, sb))
    same = np.all(np.abs(pa - pb) < 1e-12, axis=1)
    # RSA rejections differ with the disks' size relative to L, the first disks coincide
    assert 1 <= same.sum() < len(same)


def test_random_init_is_not_mistaken_for_an_instability():
    res = run_scene(make_spec(growth={"init": "random"}, relax={"max_time": 5.0}))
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
    res = run_scene(make_spec(grid={"phi": [0.9]}, relax={"max_time": 30.0}))
    assert res.stop_reason in ("ke_threshold", "max_time")
    assert res.final["contacts"] > 64


def test_fire_reaches_a_tight_force_tolerance():
    """x = x_ref + u keeps force round-off ~eps |x_ij|: max|F_i| < 1e-12 <f> at N = 256."""
    res = run_scene(
        make_spec(
            system={"n_particles": 256},
            grid={"phi": [0.86]},
            relax={"method": "fire", "force_tolerance": 1e-12},
        )
    )
    assert res.stop_reason == "force_tolerance"
    assert res.final["fire_max_force"] < 1e-12 * res.final["fire_mean_contact_force"]


def test_hybrid_lands_in_the_long_damped_runs_basin():
    """PHYSICS.md section 5: a damped phase, then FIRE, gives the state of the long damped run."""
    long = run_scene(
        make_spec(grid={"phi": [0.9]}, relax={"max_time": 400.0, "ke_threshold": 1e-14})
    )
    hyb = run_scene(make_spec(grid={"phi": [0.9]}, relax={"method": "hybrid"}))
    assert hyb.stop_reason == "force_tolerance"
    assert hyb.final["pressure"] == pytest.approx(long.final["pressure"], rel=1e-4)
    d = hyb.final_positions - long.final_positions
    d -= hyb.box_length * np.rint(d / hyb.box_length)
    assert np.sqrt(np.mean(np.sum(d**2, axis=1))) < 1e-4
