"""Campaign execution: which runs are pending, and running one of them into the store.

Status is read from the run files only (never a database): a run is complete iff
DIR/runs/<run_id>.h5 exists and says so. A per-run lock (flock on DIR/locks/<run_id>.lock, released
by the kernel when its process dies) keeps two invocations or shards from running the same run.
"""

from __future__ import annotations

import fcntl
import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from jamsweep.grid import RunSpec
from jamsweep.store import StoreError, read_info, run_path, write_run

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
        if info.status == "complete":
            p.complete.append(spec)
        elif rerun_failed:
            p.todo.append(spec)
        else:
            p.failed.append(spec)
    return p


@contextmanager
def run_lock(directory: Path, run_id: str) -> Iterator[bool]:
    """Yields True if this process holds the run's lock, False if another process does."""
    lock = Path(directory) / LOCKS / f"{run_id}.lock"
    lock.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(lock, os.O_CREAT | os.O_RDWR, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            yield False
            return
        try:
            yield True
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)


def execute(spec: RunSpec, directory: Path, config_yaml: str = "") -> dict:
    """Run one spec and write its file; a summary row. Skips (status 'locked') when another
    process holds the run."""
    from jamsweep.protocol import run_scene

    with run_lock(directory, spec.run_id) as mine:
        if not mine:
            return dict(
                run_id=spec.run_id,
                rho=spec.rho,
                phi=spec.phi,
                seed=spec.seed,
                status="locked",
                stop_reason="running elsewhere",
                message="",
                steps=0,
                wall_seconds=0.0,
                pressure=None,
                z_all=None,
            )
        res = run_scene(spec)
        write_run(directory, res, config_yaml)
    f = res.final
    return dict(
        run_id=spec.run_id,
        rho=spec.rho,
        phi=spec.phi,
        seed=spec.seed,
        status=res.status,
        stop_reason=res.stop_reason,
        message=res.message,
        steps=res.steps_growth + res.steps_relax + res.steps_fire,
        wall_seconds=round(res.wall_seconds, 3),
        pressure=f.get("pressure"),
        z_all=2 * f["contacts"] / spec.n_particles if "contacts" in f else None,
    )
