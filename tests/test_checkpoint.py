"""Checkpoints: a resumed run ends bitwise where the uninterrupted run ends."""

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import make_spec

from jamsweep.campaign.config import load_config
from jamsweep.campaign.grid import expand_grid
from jamsweep.campaign.store import read_run, run_path
from jamsweep.sim.checkpoint import Checkpointer, checkpoint_path
from jamsweep.sim.errors import Interrupted
from jamsweep.sim.run import run_scene
from jamsweep.sim.scene import Scene


class StopAfter(Checkpointer):
    """Checkpoint and stop at the n-th chunk end of a given phase."""

    def __init__(self, path, phase, n):
        super().__init__(path, every=float("inf"))
        self.phase, self.n, self.seen = phase, n, 0

    def at_chunk_end(self, spec, progress, st, wall):
        if progress.phase == self.phase:
            self.seen += 1
            self.stop_requested = self.seen >= self.n
        super().at_chunk_end(spec, progress, st, wall)


def finish(spec, path, fire_chunk=10_000, expect_resume=True):
    scene = Scene(spec)
    scene.fire_chunk = fire_chunk
    scene.checkpointer = Checkpointer(path, every=float("inf"))
    res = scene.run()
    assert (scene.resumed_at is not None) == expect_resume  # it really continued, or not
    return res


def assert_same(a, b):
    assert a.stop_reason == b.stop_reason
    for key in ("final_positions", "final_velocities", "growth_positions"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    assert (a.steps_growth, a.steps_relax, a.steps_fire) == (
        b.steps_growth,
        b.steps_relax,
        b.steps_fire,
    )
    for key, values in a.series.arrays().items():
        assert np.array_equal(values, b.series.arrays()[key]), key
    assert a.final == b.final


@pytest.mark.parametrize("phase,n", [("growth", 100), ("damped", 30), ("fire", 1)])
def test_resume_in_every_phase_is_bitwise(tmp_path, phase, n):
    spec = make_spec(grid={"phi": [0.86]}, relax={"method": "hybrid", "damped_time": 8.0})
    ref = Scene(spec)
    ref.fire_chunk = 50
    ref = ref.run()
    path = tmp_path / "cp.npz"
    scene = Scene(spec)
    scene.fire_chunk = 50
    scene.checkpointer = StopAfter(path, phase, n)
    with pytest.raises(Interrupted):
        scene.run()
    assert path.exists()
    assert_same(finish(spec, path, fire_chunk=50), ref)


class StopWhenWatching(Checkpointer):
    """Checkpoint and stop a few chunks after the unjammed watch has started its window."""

    def __init__(self, path):
        super().__init__(path, every=float("inf"))
        self.chunks_watching = 0

    def at_chunk_end(self, spec, progress, st, wall):
        if progress.damped.unjammed_since is not None:
            self.chunks_watching += 1
            self.stop_requested = self.chunks_watching >= 5
        super().at_chunk_end(spec, progress, st, wall)


def test_damped_resume_keeps_the_unjammed_watch(tmp_path):
    relax = {
        "method": "damped",
        "unjammed_ke": 1.0,
        "unjammed_min_time": 0.5,
        "unjammed_window": 1.0,
    }
    spec = make_spec(grid={"phi": [0.8]}, relax=relax)
    ref = run_scene(spec)
    assert ref.stop_reason == "unjammed"
    path = tmp_path / "cp.npz"
    scene = Scene(spec)
    scene.checkpointer = StopWhenWatching(path)
    with pytest.raises(Interrupted):
        scene.run()
    assert scene.progress.damped.unjammed_since is not None
    assert_same(finish(spec, path), ref)


def test_foreign_or_broken_checkpoint_is_ignored(tmp_path):
    spec = make_spec(relax={"method": "damped", "max_time": 1.0})
    path = tmp_path / "cp.npz"
    path.write_bytes(b"garbage")
    assert_same(finish(spec, path, expect_resume=False), run_scene(spec))
    # a truncated real checkpoint (killed node): ignored too, never a failed run
    scene = Scene(spec)
    scene.checkpointer = StopAfter(path, "growth", 50)
    with pytest.raises(Interrupted):
        scene.run()
    path.write_bytes(path.read_bytes()[:1000])
    res = finish(spec, path, expect_resume=False)
    assert res.status == "complete"
    # a checkpoint of another spec (a recording option differs) is not resumed
    scene = Scene(spec)
    scene.checkpointer = StopAfter(path, "growth", 50)
    with pytest.raises(Interrupted):
        scene.run()
    other = make_spec(relax={"method": "damped", "max_time": 1.0}, record={"series_interval": 2.0})
    assert other.run_id == spec.run_id
    finish(other, path, expect_resume=False)


def test_failed_checkpoint_write_does_not_fail_the_run(tmp_path, monkeypatch):
    import errno

    import jamsweep.sim.checkpoint as ckpt

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(ckpt.np, "savez", full)
    spec = make_spec(relax={"method": "damped", "max_time": 1.0})
    scene = Scene(spec)
    scene.checkpointer = Checkpointer(tmp_path / "cp.npz", every=0.0)
    res = scene.run()
    assert res.status == "complete" and not (tmp_path / "cp.npz").exists()
    assert not list(tmp_path.iterdir())  # no temporary left either


def _campaign(tmp_path: Path, max_time: float = 60.0) -> Path:
    cfg = {
        "name": "kill",
        "output": str(tmp_path / "out"),
        "system": {"n_particles": 512},
        "grid": {"phi": [0.86], "seeds": [1]},
        "relax": {"method": "damped", "max_time": max_time, "ke_threshold": 1e-30},
    }
    path = tmp_path / "kill.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def _run_cmd(cfg: Path, jobs: int) -> list[str]:
    """`jamsweep run` with frequent restart points, as a subprocess command."""
    return [
        sys.executable,
        "-m",
        "jamsweep.cli",
        "run",
        str(cfg),
        "-j",
        str(jobs),
        "--checkpoint-every",
        "0.5s",
    ]


def _start(cfg: Path) -> subprocess.Popen:
    cmd = _run_cmd(cfg, 1)
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    return subprocess.Popen(
        cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )


def _wait_for(path: Path, proc: subprocess.Popen, timeout: float = 120) -> None:
    t0 = time.monotonic()
    while not path.exists():
        assert proc.poll() is None, proc.stdout.read()
        assert time.monotonic() - t0 < timeout, "no checkpoint appeared"
        time.sleep(0.05)
    time.sleep(0.6)  # let it get further than the first checkpoint


@pytest.mark.parametrize("how", ["SIGKILL", "SIGTERM"])
def test_killed_run_resumes_bitwise(tmp_path, how):
    """A real `jamsweep run` subprocess is killed mid-run (SIGKILL: no chance to save; SIGTERM:
    what SLURM sends, it checkpoints and exits 0); re-running finishes the same final state."""
    cfg = _campaign(tmp_path)
    spec = expand_grid(load_config(cfg))[0]
    out = tmp_path / "out"
    cp = checkpoint_path(out, spec.run_id)
    proc = _start(cfg)
    _wait_for(cp, proc)
    proc.send_signal(getattr(signal, how))
    text = proc.communicate(timeout=120)[0]
    if how == "SIGTERM":
        assert proc.returncode == 0 and "checkpointed" in text, text
    assert not run_path(out, spec.run_id).exists() and cp.exists()
    proc = _start(cfg)
    text = proc.communicate(timeout=300)[0]
    assert proc.returncode == 0 and "1 complete" in text, text
    assert "resumed at step" in text, text
    assert not cp.exists()
    ref = run_scene(spec)
    data = read_run(run_path(out, spec.run_id))
    assert np.array_equal(data["final/positions"], ref.final_positions)
    assert np.array_equal(data["final/velocities"], ref.final_velocities)
    assert data["attrs"]["steps"] == ref.steps_growth + ref.steps_relax + ref.steps_fire


def test_max_wall_checkpoints_and_exits_zero(tmp_path):
    """The budget counts from the command's start, so it must outlast the start-up (imports,
    the numba cache) on a loaded machine: 8 s against a run of minutes."""
    cfg = _campaign(tmp_path, max_time=600.0)
    cmd = [sys.executable, "-m", "jamsweep.cli", "run", str(cfg), "-j", "1", "--max-wall", "8s"]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0 and "1 checkpointed" in res.stdout, res.stdout + res.stderr
    spec = expand_grid(load_config(cfg))[0]
    assert checkpoint_path(tmp_path / "out", spec.run_id).exists()


def test_snapshots_survive_a_resume_and_reach_the_file(tmp_path):
    from jamsweep.campaign.store import read_run
    from jamsweep.campaign.task import execute

    spec = make_spec(relax={"method": "damped", "max_time": 4.0}, record={"snapshot_interval": 2.0})
    ref = run_scene(spec)
    assert len(ref.snapshots) >= 5
    path = checkpoint_path(tmp_path, spec.run_id)
    scene = Scene(spec)
    scene.checkpointer = StopAfter(path, "damped", 10)
    with pytest.raises(Interrupted):
        scene.run()
    row = execute(spec, tmp_path)
    assert row.status == "complete" and row.resumed_at is not None
    data = read_run(run_path(tmp_path, spec.run_id))
    for k, (t, pos, _) in enumerate(ref.snapshots):
        assert data[f"snapshots/{k}@attrs"]["time"] == t
        assert np.array_equal(data[f"snapshots/{k}/positions"], pos)


def test_a_killed_shared_growth_task_resumes_its_path_bitwise(tmp_path):
    """A real `jamsweep run` of one shared growth path is SIGKILLed while the path grows, before
    any branch exists; the re-run resumes the path from its restart point (it says so) and
    writes the branches an uninterrupted run writes, bitwise. Before, the path regrew from 0."""
    from jamsweep.sim.checkpoint import path_checkpoint_path

    cfg = tmp_path / "sg.yaml"
    cfg.write_text(
        yaml.safe_dump(
            {
                "name": "sg",
                "output": str(tmp_path / "out"),
                "protocol": "shared-growth",
                "system": {"n_particles": 1024},
                "grid": {"phi": [0.82, 0.86], "seeds": [1]},
                "relax": {"method": "hybrid", "damped_time": 1.0},
            }
        )
    )
    specs = expand_grid(load_config(cfg))
    out = tmp_path / "out"
    cp = path_checkpoint_path(out, specs[0].path_spec().run_id)
    cmd = _run_cmd(cfg, 1)
    cmd[-1] = "0.2s"  # the first restart point long before the first branch ends
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    t0 = time.monotonic()
    while not cp.exists():
        assert proc.poll() is None, proc.stdout.read()
        assert time.monotonic() - t0 < 120, "no path checkpoint appeared"
        time.sleep(0.02)
    proc.kill()
    proc.communicate(timeout=60)
    assert cp.exists() and not list((out / "runs").glob("*.h5"))
    proc = _start(cfg)
    text = proc.communicate(timeout=600)[0]
    assert proc.returncode == 0 and "2 complete" in text, text
    resumed = re.search(r"resumed its growth at step (\d+)", text)
    assert resumed and int(resumed[1]) > 0, text
    assert not cp.exists()  # every branch written: the path's restart point is gone
    for spec in specs:
        ref = run_scene(spec)  # its own path, grown uninterrupted
        data = read_run(run_path(out, spec.run_id))
        assert np.array_equal(data["final/positions"], ref.final_positions)
        assert np.array_equal(data["snapshots/growth_end/positions"], ref.growth_positions)
