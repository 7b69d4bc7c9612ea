"""Campaign execution: which runs are pending, and running one of them into the store.

Status is read from the run files only (never a database): a run is complete iff
DIR/runs/<run_id>.h5 exists and says so. A per-run lock (flock on DIR/locks/<run_id>.lock, released
by the kernel when its process dies) keeps two invocations or shards from running the same run.
"""

from __future__ import annotations

import fcntl
import math
import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from jamsweep.campaign.balance import balanced_bins
from jamsweep.campaign.store import StoreError, read_info, read_run, run_path, write_run
from jamsweep.files import remove_stale_temporaries
from jamsweep.sim.spec import RunSpec

CAMPAIGN_FILE = "campaign.yaml"
LOCKS = "locks"


@dataclass
class Plan:
    """What a `run` invocation will do with each spec of the campaign."""

    todo: list[RunSpec] = field(default_factory=list)
    complete: list[RunSpec] = field(default_factory=list)
    failed: list[RunSpec] = field(default_factory=list)  # failed before, not redone
    unreadable: list[tuple[RunSpec, str]] = field(default_factory=list)  # redone


def plan_runs(
    specs: list[RunSpec], directory: Path, force: bool = False, rerun_failed: bool = False
) -> Plan:
    """Sort specs into to-do and done, from the files in DIR/runs."""
    p = Plan()
    for spec in specs:
        path = run_path(directory, spec.run_id)
        if force or not path.exists():
            p.todo.append(spec)
            continue
        try:
            info = read_info(path)
        except StoreError as err:
            p.unreadable.append((spec, str(err)))
            p.todo.append(spec)
            continue
        if info.run_id != spec.run_id:
            raise StoreError(f"{path}: holds run {info.run_id}, not {spec.run_id} (renamed file?)")
        if info.identity is not None and info.identity != spec.identity():
            raise StoreError(
                f"{path}: run id {spec.run_id} collides: the file's parameters "
                "differ from this campaign's; move the file away to redo the run"
            )
        if info.status == "complete":
            p.complete.append(spec)
        elif rerun_failed:
            p.todo.append(spec)
        else:
            p.failed.append(spec)
    return p


@contextmanager
def run_lock(directory: Path, run_id: str) -> Iterator[bool]:
    """Yields True if this process holds the run's lock, False if another process does.

    flock: released by the kernel when the holder dies. On file systems without it (some
    Lustre/NFS mounts) it warns and proceeds: two processes may then compute the same run, which
    costs time but, with deterministic runs and atomic renames, never a wrong file."""
    lock = Path(directory) / LOCKS / f"{run_id}.lock"
    lock.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(lock, os.O_CREAT | os.O_RDWR, 0o666)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            yield False
            return
        except OSError as err:
            print(
                f"jamsweep: no file locking on {lock.parent} ({err}); proceeding", file=sys.stderr
            )
            yield True
            return
        try:
            yield True
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)


def _row(spec: RunSpec, status: str, reason: str, res=None) -> dict:
    f = res.final if res is not None else {}
    return dict(
        run_id=spec.run_id,
        rho=spec.rho,
        phi=res.extra.get("phi", spec.phi) if res is not None else spec.phi,
        seed=spec.seed,
        status=status,
        stop_reason=reason,
        message=res.message if res is not None else "",
        steps=res.steps_growth + res.steps_relax + res.steps_fire if res is not None else 0,
        steps_growth=res.steps_growth if res is not None else 0,
        wall_seconds=round(res.wall_seconds, 3) if res is not None else 0.0,
        pressure=f.get("pressure"),
        z_all=2 * f["contacts"] / spec.n_particles if "contacts" in f else None,
        resumed_at=None,
    )


def tasks(specs: list[RunSpec]) -> list[list[RunSpec]]:
    """The units of work: one run each, except that shared-growth runs of one path (sample and
    numerics) form one task, in rising phi, so that they share one growth (execute_task), and
    the states of one quasistatic chain form one task, in rising delta_phi."""
    groups: dict[str, list[RunSpec]] = {}
    for s in specs:
        if s.delta_phi is not None:
            key = "chain:" + _chain_key(s)
        elif s.shared_phi_end is not None:
            key = "path:" + s.path_spec().run_id
        else:
            key = s.run_id
        groups.setdefault(key, []).append(s)
    return [sorted(g, key=lambda s: (s.phi, s.delta_phi or 0.0)) for g in groups.values()]


def _chain_key(spec: RunSpec) -> str:
    """The states of one chain share everything but delta_phi."""
    return spec.model_copy(update={"delta_phi": spec.chain[0]}).run_id


def task_cost(task: list[RunSpec]) -> int:
    """Estimated particle-steps of a task: a shared path's growth counted once; a chain's start
    and jamming point once."""
    if task[0].delta_phi is not None:
        return _chain_origin_cost(task[0]) + sum(s.estimated_particle_steps() for s in task)
    if task[0].shared_phi_end is None:
        return sum(s.estimated_particle_steps() for s in task)
    path = task[0].path_spec()
    return path.n_particles * path.n_growth_steps + sum(
        s.estimated_particle_steps(growth=False) for s in task
    )


def _chain_origin_cost(spec: RunSpec) -> int:
    """The start bisection (a growth, then about log2(bracket / resolution) + 2 branches) and
    the jamming point (about 10 trials of up to 1e5 FIRE steps)."""
    q, sample = spec.quasistatic, spec.sample_spec()
    branches = math.log2((q.start_hi - q.start_lo) / q.start_resolution) + 2
    branch = sample.estimated_particle_steps(growth=False)
    return int(
        sample.n_particles * sample.n_growth_steps + branches * branch + 1e6 * spec.n_particles
    )


def campaign_cost(specs: list[RunSpec]) -> int:
    return sum(task_cost(t) for t in tasks(specs))


def execute_task(
    task: list[RunSpec],
    directory: Path,
    config_yaml: str | dict[str, str] = "",
    checkpoint_every: float = 600.0,
    deadline: float | None = None,
    force: bool = False,
    echo: bool = False,
) -> list[dict]:
    """execute() each run of a task (runner.tasks) in order; shared-growth runs share one path,
    grown only as far as the first run that needs it (a run resumed from its checkpoint, or
    already complete, needs none). `config_yaml` may map run ids to texts. `echo`: a line on
    stderr as each run ends."""
    from jamsweep.sim.shared import lazy_start

    if task[0].delta_phi is not None:
        return execute_chain(task, directory, config_yaml, deadline, force, echo)
    from jamsweep.sim.checkpoint import Checkpointer, path_checkpoint_path

    paths: dict = {}  # this task's growth path, built on first use
    rows = []

    def path_checkpointer(key: str) -> Checkpointer:
        where = path_checkpoint_path(directory, key)
        remove_stale_temporaries(where.parent, where.name)  # left by a killed writer
        cp = Checkpointer(where, checkpoint_every, deadline)
        if force:
            cp.remove()
        return cp

    for k, spec in enumerate(task, 1):
        text = config_yaml if isinstance(config_yaml, str) else config_yaml[spec.run_id]
        start = None if spec.shared_phi_end is None else lazy_start(spec, paths, path_checkpointer)
        new_paths = not paths
        rows.append(execute(spec, directory, text, checkpoint_every, deadline, force, start))
        if echo and new_paths and paths:  # the path was built for this run: say how
            for key, path in paths.items():
                how = (
                    "grown from placement"
                    if path.resumed_at is None
                    else (f"resumed its growth at step {path.resumed_at}")
                )
                print(f"path {key}: {how}", file=sys.stderr, flush=True)
        if echo:
            print(
                f"[{k}/{len(task)} of its path] {run_line(rows[-1])}", file=sys.stderr, flush=True
            )
    if all(r["status"] in ("complete", "failed") for r in rows):
        # every branch is written: the path is not needed again (also when it was not built:
        # branches resumed from their own checkpoints never ask for it)
        for key in {s.path_spec().run_id for s in task if s.shared_phi_end is not None}:
            path_checkpoint_path(directory, key).unlink(missing_ok=True)
    return rows


def execute_chain(
    task: list[RunSpec],
    directory: Path,
    config_yaml: str | dict[str, str] = "",
    deadline: float | None = None,
    force: bool = False,
    echo: bool = False,
) -> list[dict]:
    """The states of one quasistatic chain (rising delta_phi; sim.chain), each written as it is
    made. The run files are the chain's checkpoints: a state is compressed from the stored
    state below it, and the chain's origin (start packing, phi_J) is read from any stored
    state, so a killed chain resumes with the next state, bitwise; only with no state stored
    is the origin recomputed. Never raises."""
    from jamsweep.sim import chain
    from jamsweep.sim.checkpoint import stop_requested
    from jamsweep.sim.errors import Interrupted, SimulationFailure

    directory = Path(directory)
    origin, below_state, rows = None, {}, []  # below_state: delta_phi -> packing made here
    no_origin: SimulationFailure | None = None  # the chain cannot start: its states all fail
    key = _chain_key(task[0])
    origin_file = chain.origin_path(directory, key)

    def stop_check() -> None:  # between the origin's branches and trials
        if stop_requested() or (deadline is not None and time.time() >= deadline):
            raise Interrupted("stopped while finding the chain's start and phi_J")

    def find_origin(spec: RunSpec):
        """The origin saved by an earlier invocation, or found now and saved (so that a kill
        during the first state does not cost it again)."""
        found = None if force else chain.load_origin(origin_file, key)
        if found is None:
            found = chain.find_origin(spec, stop_check)
            try:
                chain.save_origin(origin_file, found, key)
            except OSError as err:  # a full disk: the states still get made
                print(f"jamsweep: could not save {origin_file}: {err}", file=sys.stderr)
        return found

    def stored(spec: RunSpec) -> dict | None:
        path = run_path(directory, spec.run_id)
        try:
            if not force and path.exists() and read_info(path).status == "complete":
                return read_run(path)
        except StoreError:
            pass
        return None

    for k, spec in enumerate(task, 1):
        text = config_yaml if isinstance(config_yaml, str) else config_yaml[spec.run_id]
        if stop_requested() or (deadline is not None and time.time() >= deadline):
            rows.append(_row(spec, "not started", "stop requested or wall-time budget used up"))
            continue
        try:
            with run_lock(directory, spec.run_id) as mine:
                if not mine:
                    rows.append(_row(spec, "locked", "running elsewhere"))
                    continue
                remove_stale_temporaries(directory / "runs", run_path(directory, spec.run_id).name)
                if no_origin is not None:
                    raise no_origin
                below, below_spec = None, spec.below()
                if below_spec is not None:
                    below = below_state.get(below_spec.delta_phi)
                    if below is None:
                        data = stored(below_spec)
                        if data is None:
                            rows.append(_row(spec, "not started", "the state below is missing"))
                            continue
                        below = chain.packing_from_file(data)
                        origin = origin or chain.origin_from_file(data)
                if origin is None:
                    found = (stored(s) for s in _chain_specs(spec))
                    data = next((d for d in found if d is not None), None)
                    origin = chain.origin_from_file(data) if data else find_origin(spec)
                res = chain.state(spec, origin, below)
                write_run(directory, res, text, measure(res))
                below_state[spec.delta_phi] = chain.packing_from_result(res)
                rows.append(_row(spec, res.status, res.stop_reason, res))
        except Interrupted as why:  # a stop during the origin: nothing of it is lost but time
            rows.append(_row(spec, "not started", str(why)))
        except SimulationFailure as err:  # the chain's start or phi_J: every state fails alike
            no_origin = no_origin or (err if origin is None else None)
            res = chain.failed(spec, err)
            write_run(directory, res, text)
            rows.append(_row(spec, "failed", res.stop_reason, res))
        except Exception as err:  # e.g. a full disk: nothing half-written
            rows.append(_row(spec, "error", f"{type(err).__name__}: {err}"))
        if echo:
            print(
                f"[{k}/{len(task)} of its chain] {run_line(rows[-1])}", file=sys.stderr, flush=True
            )
    if all(r["status"] in ("complete", "failed") for r in rows):
        origin_file.unlink(missing_ok=True)  # the states hold the origin now
    return rows


def _chain_specs(spec: RunSpec) -> list[RunSpec]:
    return [spec.model_copy(update={"delta_phi": d}) for d in spec.chain]


def run_line(row: dict) -> str:
    """One log line for an executed run (execute's row)."""
    resumed = "" if row["resumed_at"] is None else f", resumed at step {row['resumed_at']}"
    return (
        f"{row['run_id']} rho={row['rho']} phi={row['phi']} seed={row['seed']}: "
        f"{row['stop_reason']} ({row['wall_seconds']:.1f} s{resumed})"
    )


def execute(
    spec: RunSpec,
    directory: Path,
    config_yaml: str = "",
    checkpoint_every: float = 600.0,
    deadline: float | None = None,
    force: bool = False,
    start=None,
) -> dict:
    """Run one spec (resuming its checkpoint if there is one) and write its file; a summary row.

    status: 'complete' / 'failed' (the run's own outcome, in its file); 'checkpointed' (stopped
    by a signal or at the wall-clock `deadline`, a time.time() value, leaving a checkpoint);
    'not started' (a stop was requested or the deadline had passed); 'locked' (another process
    holds it); 'write error' (a result could not be written); 'error' (anything else). It never
    raises, so one bad run never stops the others. `start`: protocol.Scene's (shared growth)."""
    try:
        return _execute(
            spec, Path(directory), config_yaml, checkpoint_every, deadline, force, start
        )
    except Exception as err:
        return _row(spec, "error", f"{type(err).__name__}: {err}")


def _execute(spec, directory, config_yaml, checkpoint_every, deadline, force, start) -> dict:
    from jamsweep.sim.checkpoint import Checkpointer, checkpoint_path, stop_requested
    from jamsweep.sim.errors import Interrupted
    from jamsweep.sim.scene import Scene

    if stop_requested() or (deadline is not None and time.time() >= deadline):
        return _row(spec, "not started", "stop requested or wall-time budget used up")
    with run_lock(directory, spec.run_id) as mine:
        if not mine:
            return _row(spec, "locked", "running elsewhere")
        path = run_path(directory, spec.run_id)
        if not force and path.exists():  # finished by another invocation since we planned
            try:
                if read_info(path).status == "complete":
                    return _row(spec, "complete", "done by another process")
            except StoreError:
                pass
        cp_path = checkpoint_path(directory, spec.run_id)
        remove_stale_temporaries(path.parent, path.name)  # left by a killed writer
        remove_stale_temporaries(cp_path.parent, cp_path.name)
        cp = Checkpointer(cp_path, checkpoint_every, deadline)
        if force:
            cp.remove()
        old_handlers = cp.install_signal_handlers()
        try:
            scene = Scene(spec, start=start)
            scene.checkpointer = cp
            try:
                res = scene.run()
            except Interrupted as why:
                row = _row(spec, "checkpointed", "checkpointed")
                row["message"] = str(why)
                return row
            measured, note = None, ""
            if res.status == "complete":
                try:
                    measured = measure(res)
                except Exception as err:  # keep the run; its observables can be recomputed
                    note = f"observables failed: {type(err).__name__}: {err}"
            try:
                write_run(directory, res, config_yaml, measured)
            except Exception as err:  # e.g. a full disk: nothing half-written, checkpoint kept
                row = _row(spec, "write error", "result not written", res)
                row["message"] = f"{path}: {type(err).__name__}: {err}"
                return row
            cp.remove()
        finally:
            cp.restore_signal_handlers(old_handlers)
    row = _row(spec, res.status, res.stop_reason, res)
    row["resumed_at"] = scene.resumed_at
    if note:
        row["message"] = (row["message"] + "\n" + note).strip()
    return row


def shards(specs: list[RunSpec], count: int) -> list[list[RunSpec]]:
    """The campaign in `count` shards of nearly equal estimated cost: deterministic, covering
    every run exactly once, keeping each task (runner.tasks: a shared growth path, a
    quasistatic chain) whole. Tasks are balanced by task_cost (campaign.balance: LPT, then
    refined), so shard 0 is no longer the heaviest; within a shard the costliest come first.
    Pending runs are filtered afterwards, per task."""
    if count < 1:
        raise ValueError(f"{count} shards: need N >= 1")
    ordered = sorted(tasks(specs), key=lambda t: (-task_cost(t), t[0].run_id))
    bins = balanced_bins([task_cost(t) for t in ordered], count)
    return [[s for i in b for s in ordered[i]] for b in bins]


def shard(specs: list[RunSpec], index: int, count: int) -> list[RunSpec]:
    """Shard `index` of `count` (see shards)."""
    if not 0 <= index < count:
        raise ValueError(f"shard {index}/{count}: need 0 <= I < N")
    return shards(specs, count)[index]


def parse_shard(text: str) -> tuple[int, int]:
    """'I/N' -> (I, N)."""
    try:
        i, n = (int(v) for v in text.split("/"))
    except ValueError:
        raise ValueError(f"--shard takes I/N, e.g. 0/4, got {text!r}") from None
    if not 0 <= i < n:
        raise ValueError(f"--shard {text}: need 0 <= I < N")
    return i, n


def slurm_shard() -> tuple[int, int]:
    """(SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT) of this array task."""
    try:
        return int(os.environ["SLURM_ARRAY_TASK_ID"]), int(os.environ["SLURM_ARRAY_TASK_COUNT"])
    except (KeyError, ValueError):
        raise ValueError(
            "--slurm-array outside a SLURM job array (no SLURM_ARRAY_TASK_ID / "
            "SLURM_ARRAY_TASK_COUNT)"
        ) from None


def measure(res) -> tuple[dict, dict] | None:
    """The observables a complete run's config asks for (observables.compute)."""
    o = res.spec.observables
    if not o.enabled:
        return None
    from jamsweep.sim import observables

    return observables.compute(
        res.final_positions,
        res.diameters,
        res.box_length,
        res.spec.k_n,
        observables.GxiBinning.from_config(o),
    )


def parse_duration(text: str) -> float:
    """'90s', '45m', '3h', '1d' or plain seconds -> seconds."""
    units = {"s": 1, "m": 60, "h": 3600, "d": 86400}
    t = text.strip().lower()
    try:
        if t and t[-1] in units:
            return float(t[:-1]) * units[t[-1]]
        return float(t)
    except ValueError:
        raise ValueError(f"not a duration: {text!r} (use e.g. 90s, 45m, 3h)") from None
