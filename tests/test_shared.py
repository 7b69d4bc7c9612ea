"""Shared growth: branches land exactly on their phi in their own units, are bitwise independent
of the other branches taken, and the bisection keeps its bracket."""

import math

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import make_spec
from test_checkpoint import StopAfter
from typer.testing import CliRunner

from jamsweep.analysis import fit
from jamsweep.campaign import runner
from jamsweep.campaign.config import load_config
from jamsweep.campaign.grid import expand_grid
from jamsweep.campaign.store import read_run, run_path
from jamsweep.campaign.task import make_tasks
from jamsweep.cli import app
from jamsweep.sim import shared
from jamsweep.sim.checkpoint import Checkpointer
from jamsweep.sim.errors import Interrupted
from jamsweep.sim.result import final_phi
from jamsweep.sim.run import run_scene
from jamsweep.sim.scene import Scene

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
    np.testing.assert_array_equal(scene.start.positions, st_path.positions() * ratio)
    np.testing.assert_array_equal(scene.start.velocities, st_path.velocities())  # unchanged
    assert scene.start.growth_steps == path.crossing_step(0.84)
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
    for key in ("initial_positions", "positions", "velocities"):
        np.testing.assert_array_equal(getattr(a.start, key), getattr(b.start, key))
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


def test_a_path_that_cannot_start_is_a_note_not_a_crash(tmp_path):
    """f = 0.9 puts RSA at 0.81 phi_end, above its limit: the sample's row says so, in a worker
    process too (the failure must survive pickling), and the other samples are unaffected."""
    import pickle

    from jamsweep.sim.errors import SimulationFailure

    err = pickle.loads(pickle.dumps(SimulationFailure("failed:init", "RSA placed 10 of 64")))
    assert (err.reason, err.detail) == ("failed:init", "RSA placed 10 of 64")
    cfg = {
        "name": "nostart",
        "output": str(tmp_path / "out"),
        "system": {"n_particles": 64},
        "grid": {"rho": [1.4], "phi": [0.78, 0.9], "seeds": [1, 2]},
        "growth": {"initial_fraction": 0.9},
        "relax": RELAX,
    }
    path = tmp_path / "nostart.yaml"
    path.write_text(yaml.safe_dump(cfg))
    res = CliRunner().invoke(app, ["bisect", str(path), "--resolution", "0.01", "-j", "2"])
    assert res.exit_code == 0, res.output
    table = pd.read_csv(tmp_path / "out" / "bisect.csv")
    assert len(table) == 2 and table["phi_c"].isna().all()
    assert table["note"].str.startswith("path failed: init: RSA could not place").all()


def bisect_config(tmp_path):
    """Two samples at N = 64 bracketed by [0.78, 0.9]; their output in tmp_path/out."""
    cfg = {
        "name": "bis",
        "output": str(tmp_path / "out"),
        "system": {"n_particles": 64},
        "grid": {"rho": [1.4], "phi": [0.78, 0.9], "seeds": [1, 2]},
        "relax": RELAX,
    }
    path = tmp_path / "bis.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def test_bisect_command(tmp_path):
    path = bisect_config(tmp_path)
    res = CliRunner().invoke(app, ["bisect", str(path), "--resolution", "0.005", "-j", "1"])
    assert res.exit_code == 0, res.output
    assert "rho = 1.4: phi_c =" in res.output
    assert (tmp_path / "out" / "bisect.csv").read_text().count("\n") == 3
    bad = CliRunner().invoke(app, ["bisect", str(path), "--lo", "0.9", "--hi", "0.8"])
    assert bad.exit_code == 2


def test_a_killed_bisection_redoes_only_the_samples_it_had_not_finished(tmp_path):
    """Each sample is kept as soon as it is found: with one sample's file gone (killed before
    it finished) and no tables, a re-run redoes that sample alone and gives the same tables;
    another resolution reuses nothing."""
    path, out = bisect_config(tmp_path), tmp_path / "out"
    bisect = ["bisect", str(path), "--resolution", "0.005", "-j", "1"]
    assert CliRunner().invoke(app, bisect).exit_code == 0

    def tables():  # what the bisection found: all but the wall times
        return {n: pd.read_csv(out / n).drop(columns="wall_seconds").to_csv() for n in names}

    names = ("bisect.csv", "bisect-evaluations.csv")
    first = tables()
    kept = sorted((out / "bisect-samples").glob("*.json"))
    assert [k.name.split("-")[5] for k in kept] == ["1", "2"]
    kept_one = kept[0].read_text()
    kept[1].unlink()
    for name in names:
        (out / name).unlink()
    again = CliRunner().invoke(app, bisect)
    assert again.exit_code == 0 and "1 samples found before" in again.output
    assert tables() == first
    assert kept[0].read_text() == kept_one and kept[1].exists()
    other = CliRunner().invoke(app, bisect[:3] + ["0.01", "-j", "1"])
    assert other.exit_code == 0 and "found before" not in other.output
    assert len(list((out / "bisect-samples").glob("*.json"))) == 4


# -- protocol: shared-growth campaigns ---------------------------------------------------------

PHIS = [0.80, 0.84, 0.88]


def shared_campaign(tmp_path, name="sg", seeds=(1, 2)):
    cfg = {
        "name": name,
        "output": str(tmp_path / name),
        "protocol": "shared-growth",
        "system": {"n_particles": 64},
        "grid": {"rho": [1.4], "phi": PHIS, "seeds": list(seeds)},
        "relax": RELAX,
    }
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def run_cli(cfg, *args):
    res = CliRunner().invoke(app, ["run", str(cfg), *args])
    assert res.exit_code == 0, res.output
    return res.output


def test_shared_growth_campaign_writes_each_branch_as_its_run(tmp_path):
    """Each run file of a shared-growth campaign is the branch of its sample's path, bitwise
    (the runner's one path per task, a fresh path per branch, or the spec run alone), and
    -j 1 and -j 2 write the same files."""
    cfg = shared_campaign(tmp_path)
    specs = expand_grid(load_config(cfg))
    assert {s.shared_phi_end for s in specs} == {max(PHIS)}
    assert len(make_tasks(specs)) == 2  # one path per seed
    run_cli(cfg, "-j", "1")
    cfg2 = shared_campaign(tmp_path, name="sg2")
    run_cli(cfg2, "-j", "2")
    for spec in specs:
        data = read_run(run_path(tmp_path / "sg", spec.run_id))
        other = read_run(run_path(tmp_path / "sg2", spec.run_id))
        np.testing.assert_array_equal(data["final/positions"], other["final/positions"])
        path = shared.SharedPath(spec, max(PHIS))
        branch = path.branch(spec.phi).run()
        alone = run_scene(spec)
        for res in (branch, alone):
            np.testing.assert_array_equal(data["final/positions"], res.final_positions)
            np.testing.assert_array_equal(
                data["snapshots/growth_end/positions"], res.growth_positions
            )
        a = data["attrs"]
        assert a["protocol"] == "shared-growth" and a["shared_phi_end"] == max(PHIS)
        assert a["steps_growth"] == path.crossing_step(spec.phi) == branch.steps_growth


def test_shared_growth_resumes_a_campaign_and_a_branch_checkpoint(tmp_path):
    cfg = shared_campaign(tmp_path, seeds=(1,))
    low, mid, high = expand_grid(load_config(cfg))
    run_cli(cfg, "-j", "1")
    want = read_run(run_path(tmp_path / "sg", mid.run_id))["final/positions"]
    run_path(tmp_path / "sg", mid.run_id).unlink()  # a lost run: only it is redone
    out = run_cli(cfg, "-j", "1")
    assert "2 complete" in out and "1 to run" in out, out
    np.testing.assert_array_equal(
        read_run(run_path(tmp_path / "sg", mid.run_id))["final/positions"], want
    )

    # a branch checkpointed mid-relaxation resumes without its path (start is never called)
    cp = tmp_path / "cp.npz"
    scene = Scene(mid, start=shared.lazy_start(mid, {}))
    scene.checkpointer = StopAfter(cp, "damped", 3)
    with pytest.raises(Interrupted):
        scene.run()

    def no_path():
        raise AssertionError("a resumed branch must not regrow its path")

    again = Scene(mid, start=no_path)
    again.checkpointer = Checkpointer(cp, every=float("inf"))
    res = again.run()
    assert again.resumed_at is not None
    np.testing.assert_array_equal(res.final_positions, want)
    assert res.steps_growth == shared.SharedPath(mid, max(PHIS)).crossing_step(mid.phi)


def test_a_stopped_path_resumes_from_its_checkpoint_bitwise(tmp_path):
    """A path stopped mid-growth (as on SIGTERM) leaves a restart point; a new path resumes
    there, not from placement, and its branches above and below that step equal an
    uninterrupted path's, bitwise."""
    low, mid, _ = expand_grid(load_config(shared_campaign(tmp_path, seeds=(1,))))
    cp = tmp_path / "path.npz"
    first = shared.SharedPath(mid, max(PHIS), max_saved=0, checkpointer=StopAfter(cp, "growth", 40))
    with pytest.raises(Interrupted):
        first.start(mid.phi)
    assert cp.exists()
    again = shared.SharedPath(mid, max(PHIS), max_saved=0, checkpointer=Checkpointer(cp, 1e9))
    every = mid.integration.check_interval
    assert again.resumed_at == again.scene.step == 40 * every
    assert again.scene.step < again.crossing_step(low.phi) < again.crossing_step(mid.phi)
    reference = shared.SharedPath(mid, max(PHIS))
    for spec in (mid, low):  # low after mid: below the live step, regrown from placement
        got = Scene(again.branch_spec(spec.phi), start=again.start(spec.phi)).run()
        want = reference.branch(spec.phi).run()
        np.testing.assert_array_equal(got.final_positions, want.final_positions)
        np.testing.assert_array_equal(got.growth_positions, want.growth_positions)
        np.testing.assert_array_equal(again.initial, reference.initial)


def test_a_path_checkpoint_goes_once_every_branch_is_written(tmp_path):
    """Also when the path was never rebuilt (its last branch resumed from its own checkpoint)."""
    from jamsweep.sim.checkpoint import path_checkpoint_path

    cfg = shared_campaign(tmp_path, seeds=(1,))
    run_cli(cfg, "-j", "1")
    (task,) = make_tasks(expand_grid(load_config(cfg)))
    left = path_checkpoint_path(tmp_path / "sg", task.specs[0].path_spec().run_id)
    left.parent.mkdir(exist_ok=True)
    left.write_bytes(b"a restart point no run will ask for")
    rows = task.execute(tmp_path / "sg")
    assert {r.status for r in rows} == {"complete"} and not left.exists()


def test_shards_keep_a_shared_path_whole_and_count_its_growth_once(tmp_path):
    specs = expand_grid(load_config(shared_campaign(tmp_path, seeds=(1, 2, 3))))
    parts = [runner.shard(specs, k, 2) for k in range(2)]
    assert sorted(s.run_id for p in parts for s in p) == sorted(s.run_id for s in specs)
    for p in parts:  # every path's runs in one shard
        assert len({s.seed for s in p}) * len(PHIS) == len(p)
    task = make_tasks(specs)[0]
    first = task.specs[0]
    growth = first.n_particles * first.path_spec().n_growth_steps
    relax = sum(s.estimated_particle_steps(growth=False) for s in task.specs)
    assert task.cost() == growth + relax
    assert sum(s.estimated_particle_steps() for s in task.specs) == 3 * growth + relax


def test_a_sample_mixing_protocols_is_flagged():
    runs = pd.DataFrame(
        dict(rho=1.4, seed=1, n_particles=64, protocol=["independent", "shared-growth"])
    )
    assert "protocol" in fit.mixed_protocols(runs)[0]


def test_protocols_benchmark_compares_campaigns(tmp_path):
    """benchmarks/protocols.py on an independent and a shared-growth twin: the shared one
    integrates each path's growth once, and phi_c per rho is printed for both."""
    import subprocess
    import sys
    from pathlib import Path

    shared_cfg = shared_campaign(tmp_path)
    data = yaml.safe_load(shared_cfg.read_text())
    data |= {"name": "ind", "output": str(tmp_path / "ind"), "protocol": "independent"}
    ind_cfg = tmp_path / "ind.yaml"
    ind_cfg.write_text(yaml.safe_dump(data))
    run_cli(shared_cfg, "-j", "1")
    run_cli(ind_cfg, "-j", "1")
    script = Path(__file__).parents[1] / "benchmarks" / "protocols.py"
    res = subprocess.run(
        [sys.executable, str(script), str(tmp_path / "ind"), str(tmp_path / "sg")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr
    assert "common points: 6" in res.stdout and "| 1.4 |" in res.stdout, res.stdout

    sys.path.insert(0, str(script.parent))
    import protocols

    sg = protocols.read_campaign(tmp_path / "sg")
    ind = protocols.read_campaign(tmp_path / "ind")
    relax = ((sg["steps"] - sg["steps_growth"]) * 64).sum()
    growth = sg.groupby("seed")["steps_growth"].max().sum() * 64  # one path per seed
    assert protocols.particle_steps(sg) == relax + growth
    assert protocols.particle_steps(ind) == (ind["steps"] * 64).sum()


def test_a_shared_growth_scene_needs_its_start():
    """A branch relaxes from its path's state; without one the scene refuses (run_scene and the
    runner give it), rather than silently growing the report's protocol instead."""
    spec = sample().model_copy(update={"phi": 0.82, "shared_phi_end": 0.86})
    with pytest.raises(ValueError, match="shared growth path"):
        Scene(spec)
    assert Scene(spec, start=shared.lazy_start(spec, {})).spec is spec
