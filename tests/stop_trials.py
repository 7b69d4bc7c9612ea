"""One stop of a real `jamsweep run`, and what it must leave: the machinery of tests/test_stops.py
(a sample, in `make test`) and tests/stress/test_stop_sweep.py (the fault sweep, `make stress`).

A trial starts the command in its own process group (as a SLURM job step is), sends a signal at
a moment (a delay, or a condition on what the campaign is doing), and checks the outcome:
- stopped: exit 0, no traceback, the stop announced, what was stored equal to an uninterrupted
  run (and "run the same command again to continue" when something is left);
- finished first: the signal came after the last run was stored;
- while it loads, before its config is parsed: ended by the signal (its status -sig, or
  typer's 130 for a Ctrl-C; in CPython's own start-up a Ctrl-C is its KeyboardInterrupt), with
  nothing written;
then runs the same command again, which must complete the campaign bitwise.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import yaml

from jamsweep.campaign.store import stored_numbers

# two tasks of each type, each long enough (seconds) to be stopped in the middle
CAMPAIGNS = {
    "single": {
        "system": {"n_particles": 256},
        "grid": {"phi": [0.86], "seeds": [1, 2]},
        "relax": {"method": "damped", "max_time": 30.0, "ke_threshold": 1e-30},
    },
    "path": {
        "protocol": "shared-growth",
        "system": {"n_particles": 512},
        "grid": {"phi": [0.84, 0.86], "seeds": [1, 2]},
        "relax": {"method": "hybrid", "damped_time": 2.0},
    },
    "chain": {
        "protocol": "quasistatic",
        "system": {"n_particles": 128},
        "grid": {"seeds": [1, 2], "delta_phi": [1e-4, 1e-2]},
    },
}
RUNS = {"single": 2, "path": 4, "chain": 4}

STOPPED, FINISHED, UNPARSED = "stopped", "finished first", "before its config"
# a Ctrl-C in the first milliseconds: CPython's own handler, while it starts (site, .pth files)
PYTHON_STARTING = "KeyboardInterrupt"


class Trial(NamedTuple):
    ending: str
    text: str  # the command's output


def write_config(directory: Path, kind: str) -> Path:
    cfg = {"name": f"stop-{kind}", "output": str(directory / "out"), **CAMPAIGNS[kind]}
    path = directory / f"{kind}.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def command(cfg: Path, jobs: int, *extra: str) -> list[str]:
    args = ["run", str(cfg), "-j", str(jobs), "--checkpoint-every", "0.2s", *extra]
    return [sys.executable, "-m", "jamsweep.cli", *args]


def numbers(out: Path) -> dict[str, dict[str, str]]:
    return {p.name: stored_numbers(p) for p in sorted((out / "runs").glob("*.h5"))}


def reference(directory: Path, kind: str, jobs: int = 2) -> tuple[dict, float]:
    """The stored numbers of an uninterrupted campaign of `kind`, and its wall time (s)."""
    t0 = time.monotonic()
    res = subprocess.run(command(write_config(directory, kind), jobs), capture_output=True)
    seconds = time.monotonic() - t0
    assert res.returncode == 0, res.stderr
    found = numbers(directory / "out")
    assert len(found) == RUNS[kind]
    return found, seconds


def children(pid: int, marker: bytes = b"popen_loky_posix") -> list[int]:
    """Pids of `pid`'s child processes whose command line contains `marker` (its loky workers)."""
    out = []
    for d in Path("/proc").glob("[0-9]*"):
        try:
            if int((d / "stat").read_text().rsplit(")", 1)[1].split()[1]) != pid:
                continue
            if marker in (d / "cmdline").read_bytes():
                out.append(int(d.name))
        except (OSError, ValueError, IndexError):
            continue
    return out


def busy(out: Path, kind: str, jobs: int) -> bool:
    """Each worker is inside a task: a run's restart point (independent), a path's restart
    point (shared growth) per worker, or as many chain states begun (their lock files, which
    stay) as stored and `jobs` more (chains finding their origins or making a state)."""
    pattern = {"single": "checkpoints/*.npz", "path": "checkpoints/path-*.npz"}.get(kind)
    if pattern:
        return len(list(out.glob(pattern))) >= jobs
    begun = len(list(out.glob("locks/*.lock")))
    return begun - len(list(out.glob("runs/*.h5"))) >= jobs


def wait_for(proc: subprocess.Popen, condition: Callable[[], bool], what: str) -> None:
    """Wait until `condition` holds (the command still running), or fail saying `what`."""
    t0 = time.monotonic()
    while not condition():
        assert proc.poll() is None, f"ended before {what}: {proc.stdout.read()}"
        assert time.monotonic() - t0 < 300, f"never {what}"
        time.sleep(0.01)


def start(cfg: Path, jobs: int, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        command(cfg, jobs, *extra),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,  # its own process group, as a SLURM job step
    )


def send(proc: subprocess.Popen, sig: int, to: str = "group") -> bool:
    """The signal to the command's group or to the command alone; False when it had ended."""
    try:
        (os.killpg if to == "group" else os.kill)(proc.pid, sig)
    except ProcessLookupError:
        return False
    return True


def nothing_written(out: Path) -> bool:
    return not list(out.glob("runs/*.h5")) and not list(out.glob("checkpoints/*"))


def outcome(proc: subprocess.Popen, text: str, out: Path, sig: int, ref: dict) -> str:
    """Which ending the trial had; fails if it had none of the allowed ones."""
    parsed = " runs: " in text  # the line printed once the config is parsed
    if not parsed:  # killed by the signal (143 for SIGTERM in a shell), or typer's 130
        assert nothing_written(out), text
        if sig == signal.SIGINT and PYTHON_STARTING in text:
            assert "/jamsweep/" not in text, text  # Python's own start-up, none of our code yet
            return UNPARSED
        assert proc.returncode in (-sig, 128 + sig) and "Traceback" not in text, text
        return UNPARSED
    assert proc.returncode == 0 and "Traceback" not in text, text
    stored = numbers(out)
    for name, contents in stored.items():  # what was stored before the stop is final
        assert contents == ref[name], name
    announced = f"{signal.Signals(sig).name}: checkpointing the running runs" in text
    left = "run the same command again to continue" in text
    assert left == (len(stored) < len(ref)), text
    if announced:
        return STOPPED
    assert not left, text
    return FINISHED


def rerun_completes_bitwise(cfg: Path, jobs: int, out: Path, ref: dict) -> None:
    res = subprocess.run(command(cfg, jobs), capture_output=True, text=True, timeout=600)
    assert res.returncode == 0 and "Traceback" not in res.stderr, res.stdout + res.stderr
    assert numbers(out) == ref
    assert not list(out.glob("checkpoints/*.npz"))  # nothing left to resume
    assert not list(out.glob("locks/*.stop"))  # the stop file goes with its command


def stop_trial(
    directory: Path,
    kind: str,
    jobs: int,
    sig: int,
    ref: dict,
    when: float | Callable[[subprocess.Popen, Path], None],
    to: str = "group",
) -> Trial:
    """One stop of a `kind` campaign with `jobs` workers, `when` seconds after its start or
    once `when(proc, out)` returns; its outcome, after its checks and the re-run's."""
    cfg = write_config(directory, kind)
    out = directory / "out"
    proc = start(cfg, jobs)
    if callable(when):
        when(proc, out)
    else:
        time.sleep(when)
    send(proc, sig, to)
    text = proc.communicate(timeout=600)[0]
    ending = outcome(proc, text, out, sig, ref)
    rerun_completes_bitwise(cfg, jobs, out, ref)
    return Trial(ending, text)


def kill_a_worker(directory: Path, kind: str, ref: dict) -> str:
    """SIGKILL of one loky worker of a -j 2 campaign once both are busy: the command must fail
    cleanly (exit 1, the worker's death said, no traceback, what was stored final) and the
    re-run complete it bitwise. Returns the command's output."""
    cfg = write_config(directory, kind)
    out = directory / "out"
    proc = start(cfg, 2)
    wait_for(proc, lambda: busy(out, kind, 2) and len(children(proc.pid)) == 2, "busy")
    os.kill(children(proc.pid)[0], signal.SIGKILL)
    text = proc.communicate(timeout=600)[0]
    assert proc.returncode == 1 and "Traceback" not in text, text
    assert "a worker process of the pool died (SIGKILL)" in text, text
    for name, contents in numbers(out).items():
        assert contents == ref[name], name
    rerun_completes_bitwise(cfg, 2, out, ref)
    return text
