"""Shared growth: branches land exactly on their phi in their own units, are bitwise independent
of the other branches taken, and the bisection keeps its bracket."""

import math

import numpy as np
import pytest
import yaml
from conftest import make_spec
from typer.testing import CliRunner

from jamsweep import shared
from jamsweep.cli import app
from jamsweep.protocol import final_phi

RELAX = {"method": "hybrid", "damped_time": 2.0, "force_tolerance": 1e-8}


def sample(n=64, seed=1):
    return make_spec(system={"n_particles": n}, grid={"phi": [0.8], "seeds": [seed]}, relax=RELAX)


def test_crossing_step_is_the_first_step_past_phi():
    path = shared.SharedPath(sample(), 0.9)
    for phi in (0.5, 0.8, 0.8437, 0.9):
        n = path.crossing_step(phi)
        assert 0.9 * path.scene.scale(n) ** 2 >= phi - 1e-12
        assert n == 0 or 0.9 * path.scene.scale(n - 1) ** 2 < phi
    assert path.crossing_step(0.9) == path.scene.n_growth


def test_branch_is_at_its_phi_in_its_own_units():
    path = shared.SharedPath(sample(), 0.9)
    scene = path.branch(0.84)
    st_path = path.state_at(path.crossing_step(0.84))
    ratio = scene.spec.box_length / path.spec_end.box_length
    s = path.scene.scale(path.crossing_step(0.84))
    assert ratio == pytest.approx(1.0 / s, rel=1e-4)  # = 1/s up to one step's growth
    np.testing.assert_array_equal(scene.start[1], st_path.positions() * ratio)
    np.testing.assert_array_equal(scene.start[2], st_path.velocities())  # numbers unchanged
    res = scene.run()
    assert res.status == "complete"
    assert final_phi(res) == pytest.approx(0.84, abs=1e-12)
    assert res.h == path.spec_end.h  # the branch's own time step: the same number
    assert scene.spec.shared_phi_end == 0.9 and scene.spec.run_id != sample().run_id


def test_a_branch_is_bitwise_the_same_whatever_was_branched_before():
    busy = shared.SharedPath(sample(), 0.9)
    for phi in (0.82, 0.86, 0.88):  # grow past 0.84, then come back to it from a saved copy
        busy.branch(phi)
    alone = shared.SharedPath(sample(), 0.9)
    a, b = busy.branch(0.84), alone.branch(0.84)
    for x, y in zip(a.start, b.start, strict=True):
        np.testing.assert_array_equal(x, y)
    ra, rb = a.run(), b.run()
    np.testing.assert_array_equal(ra.final_positions, rb.final_positions)


def test_bisection_keeps_an_unjammed_lo_and_a_jammed_hi():
    spec = sample(n=128, seed=2)
    b = shared.bisect(spec, 0.80, 0.88, 1e-3, phi_end=0.9)
    assert not b.note, b.note
    assert 0.80 < b.phi_lo < b.phi_hi < 0.88 and b.phi_hi - b.phi_lo <= 1e-3
    assert b.stderr == pytest.approx((b.phi_hi - b.phi_lo) / math.sqrt(12))
    fresh = shared.SharedPath(spec, 0.9)  # the verdicts are reproducible from a fresh path
    assert not shared.jammed(fresh.branch(b.phi_lo).run())
    assert shared.jammed(fresh.branch(b.phi_hi).run())
    assert len(b.evaluations) == 2 + math.ceil(math.log2(0.08 / 1e-3))


def test_bisection_reports_a_bracket_that_does_not_hold():
    b = shared.bisect(sample(), 0.86, 0.88, 1e-3, phi_end=0.9)  # jammed at both ends
    assert "bracket does not hold" in b.note and math.isnan(b.phi_c)


def test_bisect_command(tmp_path):
    cfg = {
        "name": "bis",
        "output": str(tmp_path / "out"),
        "system": {"n_particles": 64},
        "grid": {"rho": [1.4], "phi": [0.78, 0.9], "seeds": [1, 2]},
        "relax": RELAX,
    }
    path = tmp_path / "bis.yaml"
    path.write_text(yaml.safe_dump(cfg))
    res = CliRunner().invoke(app, ["bisect", str(path), "--resolution", "0.005", "-j", "1"])
    assert res.exit_code == 0, res.output
    assert "rho = 1.4: phi_c =" in res.output
    assert (tmp_path / "out" / "bisect.csv").read_text().count("\n") == 3
    bad = CliRunner().invoke(app, ["bisect", str(path), "--lo", "0.9", "--hi", "0.8"])
    assert bad.exit_code == 2
