"""Restart points of a running scene: DIR/checkpoints/<run_id>.npz.

A checkpoint is written between chunks (protocol.Scene._report), at a wall-time interval and when a
signal (SIGTERM, SIGINT, SIGUSR1: what SLURM sends before a wall-time kill; campaign.stop says how
it reaches a run in a worker) or the invocation's wall-time budget asks the run to stop. It holds
every array and counter the trajectory depends on; the Verlet list is rebuilt from the stored
build positions (neighbors.build_list gives the same list bit for bit), so a resumed run ends in
exactly the state of an uninterrupted one (tests/test_checkpoint.py kills a real `jamsweep run`
with SIGKILL to check it).

Written to a temporary name and renamed, so a checkpoint on disk is always whole; removed when the
run's result file is written.
"""

from __future__ import annotations

import json
import signal
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from jamsweep._version import RESULTS_VERSION, provenance
from jamsweep.files import atomic_path
from jamsweep.sim.errors import Interrupted
from jamsweep.sim.scene import Scene
from jamsweep.sim.state import State

CHECKPOINTS = "checkpoints"
FORMAT = 2  # 2: steps_growth (shared-growth branches)
STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGUSR1)

_STATE_ARRAYS = ("x", "y", "R", "P", "ids", "xb", "yb", "s_build", "rebuilds")

# Set by a stop signal for the whole process: the running scene checkpoints at its next chunk
# end, and runs that have not started yet do not start (campaign.task.guard). `invocation`: the
# command (or call) it belongs to, so that a stop of one never stops the next in the same process.
STOP = {"requested": False, "invocation": None}


def stop_requested() -> bool:
    return STOP["requested"]


def begin_invocation(invocation: str | None) -> None:
    """Clear the stop flag for a new invocation (None: every call is a new one); tasks of the
    same invocation keep a stop that arrived between them."""
    if invocation is None or STOP["invocation"] != invocation:
        STOP.update(requested=False, invocation=invocation)


@contextmanager
def catch_stop_signals(keep: bool = False) -> Iterator[None]:
    """SIGTERM / SIGINT / SIGUSR1 set the process-wide stop flag while the body runs: a running
    scene checkpoints at its next chunk end (Checkpointer.at_chunk_end), long work checks the
    flag between its steps, and nothing new starts. Every task type executes under this
    (campaign.task.Task.execute), so no worker dies of a stop signal in a task.

    `keep` (a worker process of the command line): the handler stays after the body, so an idle
    worker between tasks is not killed by the process group's signal either; loky stops its
    workers with SIGKILL, so it never keeps one alive. Otherwise the old handlers come back on
    exit, except once a stop was requested: a worker told to stop may get the signal twice (from
    the process group and passed on by the parent), and the second must neither kill it nor
    raise KeyboardInterrupt between tasks. Outside the main thread (a threading
    back-end) no handler can be set: the body runs without. Where a handler that sets the flag
    is installed already (the command line's, when a task runs in its process: -j 1), it stays,
    so the stop is announced and a second Ctrl-C still aborts. Where the signals are ignored
    (a worker of the command's pool, campaign.stop: its stop comes through the stop file) they
    stay ignored."""

    def handler(signum, frame):
        STOP["requested"] = True

    handler.sets_stop_flag = True
    ours = all(
        getattr(h, "sets_stop_flag", False) or h == signal.SIG_IGN
        for h in map(signal.getsignal, STOP_SIGNALS)
    )
    try:
        old = {} if ours else {s: signal.signal(s, handler) for s in STOP_SIGNALS}
    except ValueError:  # not the main thread
        old = {}
    try:
        yield
    finally:
        if not (keep or STOP["requested"]):
            for sig, previous in old.items():
                signal.signal(sig, previous)


def checkpoint_path(directory: Path, run_id: str) -> Path:
    return Path(directory) / CHECKPOINTS / f"{run_id}.npz"


def path_checkpoint_path(directory: Path, path_id: str) -> Path:
    """A shared growth path's restart point (its id is the path spec's run id)."""
    return Path(directory) / CHECKPOINTS / f"path-{path_id}.npz"


class Checkpointer:
    """Decides when a scene writes its restart point, writes it, and resumes from it."""

    def __init__(
        self,
        path: Path,
        every: float = 600.0,
        deadline: float | None = None,
        stop: Callable[[], bool] = stop_requested,
    ):
        self.path = Path(path)
        self.every = every
        self.deadline = deadline  # time.time() value at which to checkpoint and stop
        self.stop = stop  # the invocation is told to stop (campaign.stop.StopWatch)
        self.last = time.monotonic()
        self.stop_requested = False
        self.written = 0

    # -- writing ----------------------------------------------------------------------------
    def at_chunk_end(self, scene: Scene, st: State) -> None:
        now = time.monotonic()
        stop = (
            self.stop_requested
            or self.stop()
            or (self.deadline is not None and time.time() >= self.deadline)
        )
        saved = False
        if stop or now - self.last >= self.every:
            try:
                self.save(scene, st)
                saved = True
            except OSError as err:  # a full disk must not fail the run: keep going, say so
                print(f"jamsweep: could not write checkpoint {self.path}: {err}", file=sys.stderr)
            self.last = now
        if stop:
            where = f"checkpointed at step {scene.step}" if saved else "stopped, checkpoint failed"
            raise Interrupted(f"{where} ({self.path})")

    def save(self, scene: Scene, st: State) -> None:
        meta = dict(
            format=FORMAT,
            **provenance(),
            spec_json=scene.spec.model_dump_json(),
            run_id=scene.spec.run_id,
            phase=scene.phase,
            step=scene.step,
            checks=scene.checks,
            steps_fire=scene.steps_fire,
            relax_start=scene.relax_start,
            steps_growth=scene.steps_growth,
            watch_since=scene.watch.since,
            L=st.L,
            wall_before=scene.wall_before + (time.perf_counter() - scene.t_start),
        )
        arrays = {f"state_{k}": getattr(st, k) for k in _STATE_ARRAYS}
        arrays |= {f"series_{k}": np.asarray(v) for k, v in scene.series.items()}
        arrays["initial_positions"] = scene.initial_positions
        arrays["diameters"] = scene.diameters
        if scene.snapshots:
            t, pos, vel = zip(*scene.snapshots, strict=True)
            arrays |= dict(snap_time=np.array(t), snap_pos=np.array(pos), snap_vel=np.array(vel))
        for key in ("growth_positions", "growth_velocities", "fire_state"):
            value = getattr(scene, key)
            if value is not None:
                arrays[key] = value
        with atomic_path(self.path) as tmp, open(tmp, "wb") as fh:
            np.savez(fh, meta=np.array(json.dumps(meta)), **arrays)
        self.written += 1

    # -- resuming ---------------------------------------------------------------------------
    def resume(self, scene: Scene) -> State | None:
        """Load the checkpoint into scene and return its State, or None when there is none.

        A checkpoint of another spec (including recording options), format or results version,
        or an unreadable one, is ignored and the run starts from scratch: it can only cost time,
        never a wrong result."""
        if not self.path.exists():
            return None
        try:
            with np.load(self.path) as z:
                meta = json.loads(str(z["meta"]))
                data = {k: z[k] for k in z.files if k != "meta"}
        except Exception:  # truncated (BadZipFile), corrupt, unreadable: start afresh
            return None
        same = (
            meta.get("format") == FORMAT
            and meta.get("results_version") == RESULTS_VERSION
            and meta.get("spec_json") == scene.spec.model_dump_json()
            and data.get("state_x", np.empty(0)).shape == (scene.spec.n_particles,)
        )
        if not same:
            return None
        st = State(
            x=data["state_x"],
            y=data["state_y"],
            R=data["state_R"],
            P=data["state_P"],
            ids=data["state_ids"],
            L=float(meta["L"]),
        )
        for k in ("xb", "yb", "s_build", "rebuilds"):
            getattr(st, k)[:] = data[f"state_{k}"]
        st.restore_list(scene.spec.integration.skin)
        scene.phase = meta["phase"]
        scene.step = meta["step"]
        scene.checks = meta["checks"]
        scene.steps_fire = meta["steps_fire"]
        scene.relax_start = meta["relax_start"]
        scene.steps_growth = meta["steps_growth"]
        scene.watch.since = meta["watch_since"]
        scene.wall_before = meta["wall_before"]
        scene.series = {k: list(data[f"series_{k}"]) for k in scene.series}
        scene.initial_positions = data["initial_positions"]
        scene.diameters = data["diameters"]
        scene.growth_positions = data.get("growth_positions")
        scene.growth_velocities = data.get("growth_velocities")
        scene.fire_state = data.get("fire_state")
        if "snap_time" in data:
            scene.snapshots = list(
                zip(data["snap_time"].tolist(), data["snap_pos"], data["snap_vel"], strict=True)
            )
        scene.resumed_at = scene.step
        return st

    def remove(self) -> None:
        self.path.unlink(missing_ok=True)
