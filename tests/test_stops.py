"""Every stop honoured at every moment: a sample of the fault sweep (tests/stress/, `make
stress`), each signal sent at a moment chosen by what the campaign is doing, never by a sleep, so
that it holds on a loaded machine. A real `jamsweep run` of each task type (independent runs,
shared growth paths, quasistatic chains) is stopped by SIGTERM to its process group (what SLURM
does at a time limit), to the command alone (`kill PID`, `timeout`), by SIGINT (Ctrl-C) and
SIGUSR1 (SLURM's --signal warning), before its workers exist, while they start and while they
work, or by --max-wall. It must exit 0 with its summary and no traceback, keep what it made, and
a re-run must finish the campaign with run files bitwise those of an uninterrupted campaign
(volatile provenance excepted). A worker killed by SIGKILL fails the command cleanly."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest
import yaml
from stop_trials import (
    CAMPAIGNS,
    RUNS,
    STOPPED,
    busy,
    children,
    kill_a_worker,
    numbers,
    reference,
    rerun_completes_bitwise,
    start,
    stop_trial,
    wait_for,
    write_config,
)

from jamsweep.cli.pool import exit_signals
from jamsweep.sim.stopping import LOOK_EVERY, PROCESS, StopWatch


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    """Each campaign run once without a stop: its files' stored numbers, by kind."""
    return {k: reference(tmp_path_factory.mktemp(f"ref-{k}"), k)[0] for k in CAMPAIGNS}


def when_busy(kind: str, jobs: int):
    return lambda proc, out: wait_for(proc, lambda: busy(out, kind, jobs), "busy")


@pytest.mark.parametrize("kind", list(CAMPAIGNS))
def test_a_group_sigterm_while_the_workers_work_stops_every_task_type(tmp_path, stored, kind):
    trial = stop_trial(tmp_path, kind, 2, signal.SIGTERM, stored[kind], when_busy(kind, 2))
    assert trial.ending == STOPPED


def test_a_group_sigterm_while_the_workers_start_is_a_stop_not_a_crash(tmp_path, stored):
    """The workers exist but none has a task yet (importing, loading the kernels): they used to
    die of the signal, and the command with a TerminatedWorkerError."""

    def starting(proc, out):
        wait_for(proc, lambda: children(proc.pid), "workers started")

    ending, _ = stop_trial(tmp_path, "chain", 2, signal.SIGTERM, stored["chain"], starting)
    assert ending == STOPPED


def test_a_stop_before_the_workers_exist_starts_nothing(tmp_path, stored):
    """Once the config is parsed (campaign.yaml written) and before any worker: exit 0, every
    run 'not started'."""

    def parsed(proc, out):
        wait_for(proc, lambda: (out / "campaign.yaml").exists(), "parsed")

    ending, text = stop_trial(tmp_path, "single", 2, signal.SIGTERM, stored["single"], parsed)
    assert ending == STOPPED and "0 complete, 0 failed, 2 not started" in text, text


def test_sigterm_to_the_command_alone_reaches_its_workers(tmp_path, stored):
    """`kill PID` or `timeout`: the workers, deaf to signals, hear of it through the stop file."""
    when = when_busy("path", 2)
    trial = stop_trial(tmp_path, "path", 2, signal.SIGTERM, stored["path"], when, "parent")
    assert trial.ending == STOPPED


@pytest.mark.parametrize("jobs, sig", [(1, signal.SIGINT), (2, signal.SIGUSR1)])
def test_ctrl_c_and_sigusr1_stop_a_quasistatic_campaign_as_sigterm_does(
    tmp_path, stored, jobs, sig
):
    trial = stop_trial(tmp_path, "chain", jobs, sig, stored["chain"], when_busy("chain", jobs))
    assert trial.ending == STOPPED


def test_the_wall_time_budget_checkpoints_and_exits_0(tmp_path, stored):
    cfg, out = write_config(tmp_path, "path"), tmp_path / "out"
    proc = start(cfg, 2, "--max-wall", "2s")
    text = proc.communicate(timeout=600)[0]
    assert proc.returncode == 0 and "Traceback" not in text, text
    assert "run the same command again to continue" in text, text
    assert len(numbers(out)) < RUNS["path"]
    rerun_completes_bitwise(cfg, 2, out, stored["path"])


def test_sigkill_of_a_worker_fails_the_command_cleanly_and_a_rerun_resumes(tmp_path, stored):
    text = kill_a_worker(tmp_path, "chain", stored["chain"])
    assert "error" in text and "the next invocation resumes it" in text, text


def test_a_worker_idle_between_tasks_survives_the_group_signal(tmp_path):
    """Two tasks, one short (a gas at phi = 0.5 stops early as unjammed), one long, -j 2: once
    the short one is written its worker is idle; SIGTERM to the process group must not kill it,
    so the command still exits 0 with its summary."""
    cfg = tmp_path / "uneven.yaml"
    cfg.write_text(
        yaml.safe_dump(
            {
                "name": "uneven",
                "output": str(tmp_path / "out"),
                "system": {"n_particles": 256},
                "grid": {"phi": [0.5, 0.86], "seeds": [1]},
                "relax": {"method": "damped", "max_time": 30.0, "ke_threshold": 1e-30},
            }
        )
    )
    out = tmp_path / "out"
    proc = start(cfg, 2)
    wait_for(
        proc,
        lambda: list(out.glob("runs/*.h5")) and list(out.glob("checkpoints/*.npz")),
        "the short run finished",
    )
    os.killpg(proc.pid, signal.SIGTERM)
    text = proc.communicate(timeout=600)[0]
    assert proc.returncode == 0 and "Traceback" not in text, text
    assert "1 complete" in text and "1 checkpointed" in text, text


def test_a_stop_belongs_to_its_invocation(tmp_path):
    """After a stop, the next invocation in the same process (a notebook, a reused worker) runs;
    a task of the stopped invocation does not start."""
    from conftest import make_spec

    from jamsweep.campaign.task import Options, make_tasks

    (task,) = make_tasks([make_spec(system={"n_particles": 16}, relax={"method": "fire"})])
    PROCESS.begin("stopped")
    PROCESS.request()  # what a stop signal did during "stopped"
    try:
        (row,) = task.execute(tmp_path, Options(invocation="stopped"))
        assert row.status == "not started"
        (row,) = task.execute(tmp_path, Options(invocation="next"))
        assert row.status == "complete"
    finally:
        PROCESS.begin(None)


def test_a_task_sees_its_stop_file_and_nothing_else(tmp_path):
    """A worker's view of the stop: its invocation's file, looked at every LOOK_EVERY seconds,
    seen for good once there; another invocation's file is not its stop."""
    mine, other = tmp_path / "locks" / "a.stop", tmp_path / "locks" / "b.stop"
    watch = StopWatch(mine)
    assert not watch()
    other.parent.mkdir()
    other.touch()
    time.sleep(2 * LOOK_EVERY)  # past its next look
    assert not watch()
    mine.touch()
    mine_seen = time.monotonic()
    while not watch():
        assert time.monotonic() - mine_seen < 10 * LOOK_EVERY + 5
        time.sleep(LOOK_EVERY / 4)
    mine.unlink()
    assert watch()  # a stop, once seen, stays


def test_the_signals_that_killed_workers_are_read_from_lokys_error():
    from joblib.externals.loky.process_executor import TerminatedWorkerError

    err = TerminatedWorkerError("... The exit codes of the workers are {SIGKILL(-9), SIGTERM(-15)}")
    assert exit_signals(err) == {signal.SIGKILL, signal.SIGTERM}
    assert exit_signals(TerminatedWorkerError("no codes")) is None


def test_workers_whose_command_is_killed_checkpoint_and_end(tmp_path, stored):
    """SIGKILL of the command itself (the OOM killer, `kill -9`): its workers, deaf to signals,
    see they were re-parented, checkpoint their runs and exit; the re-run resumes bitwise."""
    cfg, out = write_config(tmp_path, "single"), tmp_path / "out"
    proc = start(cfg, 2)
    wait_for(proc, lambda: busy(out, "single", 2) and len(children(proc.pid)) == 2, "busy")
    workers = children(proc.pid)
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate()

    def running(pid: int) -> bool:
        try:
            return b"State:\tZ" not in (Path("/proc") / str(pid) / "status").read_bytes()
        except OSError:
            return False

    t0 = time.monotonic()
    while any(map(running, workers)):
        assert time.monotonic() - t0 < 120, "orphaned workers kept running"
        time.sleep(0.05)
    assert len(list(out.glob("checkpoints/*.npz"))) == 2
    rerun_completes_bitwise(cfg, 2, out, stored["single"])
