"""Restart points of a running scene: DIR/checkpoints/<run_id>.npz.

A checkpoint is written between chunks (scene.Scene._report), at a wall-time interval and when a
signal (SIGTERM, SIGINT, SIGUSR1: what SLURM sends before a wall-time kill; sim.stopping and
campaign.stop say how it reaches a run in a worker) or the invocation's wall-time budget asks
the run to stop. It holds
every array and counter the trajectory depends on; the Verlet list is rebuilt from the stored
build positions (neighbors.build_list gives the same list bit for bit), so a resumed run ends in
exactly the state of an uninterrupted one (tests/test_checkpoint.py kills a real `jamsweep run`
with SIGKILL to check it).

Written to a temporary name and renamed, so a checkpoint on disk is always whole; removed when the
run's result file is written.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from jamsweep._version import RESULTS_VERSION, provenance
from jamsweep.files import atomic_path
from jamsweep.sim.errors import Interrupted
from jamsweep.sim.kernel.records import Particles
from jamsweep.sim.progress import SceneProgress, flatten, unflatten
from jamsweep.sim.spec import RunSpec
from jamsweep.sim.state import State
from jamsweep.sim.stopping import StopWatch

CHECKPOINTS = "checkpoints"
FORMAT = 3  # 2: steps_growth (shared-growth branches); 3: progress and state saved by fields

# the Verlet list itself is rebuilt from the build positions: only its scale and count are kept
_VERLET_KEPT = ("s_build", "rebuilds")


def checkpoint_path(directory: Path, run_id: str) -> Path:
    return Path(directory) / CHECKPOINTS / f"{run_id}.npz"


def path_checkpoint_path(directory: Path, path_id: str) -> Path:
    """A shared growth path's restart point (its id is the path spec's run id)."""
    return Path(directory) / CHECKPOINTS / f"path-{path_id}.npz"


class Checkpointer:
    """Decides when a scene writes its restart point, writes it, and resumes from it.

    A restart point is the scene's SceneProgress and its State's arrays, each saved whole by
    its fields (progress.flatten, Particles._fields), with the spec it belongs to."""

    def __init__(
        self,
        path: Path,
        every: float = 600.0,
        deadline: float | None = None,
        stop: Callable[[], bool] | None = None,
    ):
        self.path = Path(path)
        self.every = every
        self.deadline = deadline  # time.time() value at which to checkpoint and stop
        # the invocation is told to stop (default: this process's stop, sim.stopping)
        self.stop = stop if stop is not None else StopWatch()
        self.last = time.monotonic()
        self.stop_requested = False
        self.written = 0

    # -- writing ----------------------------------------------------------------------------
    def at_chunk_end(
        self, spec: RunSpec, progress: SceneProgress, st: State, wall: Callable[[], float]
    ) -> None:
        """Write when due or told to stop (then raise Interrupted). `wall`: the run's seconds
        so far, read only when writing."""
        now = time.monotonic()
        stop = (
            self.stop_requested
            or self.stop()
            or (self.deadline is not None and time.time() >= self.deadline)
        )
        saved = False
        if stop or now - self.last >= self.every:
            try:
                self.save(spec, progress, st, wall())
                saved = True
            except OSError as err:  # a full disk must not fail the run: keep going, say so
                print(f"jamsweep: could not write checkpoint {self.path}: {err}", file=sys.stderr)
            self.last = now
        if stop:
            step = progress.step
            where = f"checkpointed at step {step}" if saved else "stopped, checkpoint failed"
            raise Interrupted(f"{where} ({self.path})")

    def save(self, spec: RunSpec, progress: SceneProgress, st: State, wall: float) -> None:
        meta, arrays = flatten(dataclasses.replace(progress, wall_before=wall))
        meta = dict(
            format=FORMAT,
            **provenance(),
            spec_json=spec.model_dump_json(),
            run_id=spec.run_id,
            progress=meta,
        )
        arrays = {f"progress.{k}": v for k, v in arrays.items()}
        for name in Particles._fields:
            value = getattr(st.particles, name)
            if isinstance(value, np.ndarray):
                arrays[f"particles.{name}"] = value
            else:
                meta[f"particles.{name}"] = value
        for name in _VERLET_KEPT:
            arrays[f"verlet.{name}"] = getattr(st.verlet, name)
        with atomic_path(self.path) as tmp, open(tmp, "wb") as fh:
            np.savez(fh, meta=np.array(json.dumps(meta)), **arrays)
        self.written += 1

    # -- resuming ---------------------------------------------------------------------------
    def resume(self, spec: RunSpec) -> tuple[SceneProgress, State] | None:
        """The checkpoint's (progress, State) for this spec, or None when there is none.

        A checkpoint of another spec (including recording options), format or results version,
        or an unreadable one, is ignored and the run starts from scratch: it can only cost time,
        never a wrong result."""
        if not self.path.exists():
            return None
        try:
            with np.load(self.path) as z:
                meta = json.loads(str(z["meta"]))
                data = {k: z[k] for k in z.files if k != "meta"}
            same = (
                meta.get("format") == FORMAT
                and meta.get("results_version") == RESULTS_VERSION
                and meta.get("spec_json") == spec.model_dump_json()
                and data["particles.x"].shape == (spec.n_particles,)
            )
            if not same:
                return None
            progress = unflatten(
                SceneProgress,
                meta["progress"],
                {k.removeprefix("progress."): v for k, v in data.items()},
            )
            particles = {
                name: data.get(f"particles.{name}", meta.get(f"particles.{name}"))
                for name in Particles._fields
            }
        except Exception:  # truncated (BadZipFile), corrupt, unreadable, of another layout
            return None
        st = State.of(**{k: particles[k] for k in ("x", "y", "R", "P", "ids", "L")})
        for name in ("xb", "yb"):
            getattr(st, name)[:] = particles[name]
        for name in _VERLET_KEPT:
            getattr(st.verlet, name)[:] = data[f"verlet.{name}"]
        st.restore_list(spec.integration.skin)
        return progress, st

    def remove(self) -> None:
        self.path.unlink(missing_ok=True)
