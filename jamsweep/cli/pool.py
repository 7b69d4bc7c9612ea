"""Tasks executed one after another here, or in a joblib pool (loky processes, or dask on an
existing cluster) whose workers never die of a stop signal.

The pool is driven from a thread started with the stop signals blocked. Every thread it makes
(joblib's, loky's executor manager) inherits that mask, and so does every process they spawn,
however late: the workers (a replacement for a dead one too), whose initializer then ignores the
signals (campaign.stop.ignore_stop_signals), and loky's resource tracker, which ignores SIGINT
and SIGTERM itself and keeps SIGUSR1 blocked. The main thread alone takes the signals, so the
command's handler always runs, and its workers hear of the stop through the stop file. After a
stop no further task is handed out: those left get 'not started' rows here.

A worker that dies all the same (SIGKILL, the kernel's OOM killer, a crash) breaks the pool.
Then the runs of the tasks that did not come back get their rows from the disk: what this
invocation stored is stored, the rest is an error (or, when the death was the stop itself, a
stopped run), and the command says so and exits non-zero instead of a traceback; the next
invocation resumes. A pool ended before its tasks (that, or a second Ctrl-C) kills its loky
workers; under dask its stop file stays, for tasks still running on the cluster.
"""

from __future__ import annotations

import contextlib
import os
import queue
import re
import signal
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

from jamsweep.campaign.stop import ignore_stop_signals
from jamsweep.campaign.task import Options, RunRow, Status, Task
from jamsweep.campaign.task.rows import STOPPED
from jamsweep.sim.checkpoint import checkpoint_path
from jamsweep.sim.stopping import PROCESS, STOP_SIGNALS

Results = Iterator[list[RunRow]]


def task_rows(
    work: list[Task],
    directory: Path,
    options_of: Callable[[Task], Options],
    n_jobs: int,
    backend: str,
    on_abort: Callable[[], None] = lambda: None,
) -> Results:
    """Each task's rows as it ends (in any order): task.execute(directory, options_of(task))
    here when n_jobs is 1 with loky, else in the pool. A task not handed out before a stop
    gets 'not started' rows; after a worker died, those that did not come back get their rows
    from `directory` (PoolBroke). `on_abort`: called when the pool ends before its tasks do
    (a worker died, a second Ctrl-C), before its loky workers are killed."""
    handed: list[Task] = []
    since = time.time()  # files older than this one are not this invocation's

    def handing_out() -> Iterator[Task]:
        for t in work:
            if PROCESS.requested:
                return
            handed.append(t)
            yield t

    calls = ((t.execute, directory, options_of(t)) for t in handing_out())
    if n_jobs == 1 and backend == "loky":
        results = (f(*args) for f, *args in calls)
    else:
        results = pool_results(calls, n_jobs, backend, on_abort)
    returned: set[tuple[str, ...]] = set()
    broke = None
    try:
        for rows in results:
            returned.add(tuple(r.run_id for r in rows))
            yield rows
    except PoolBroke as err:
        broke = err
        for t in handed:
            if tuple(t.run_ids) not in returned:
                yield broke.rows(t, directory, since)
    why = STOPPED if broke is None or broke.by_stop else "not started: the pool broke"
    for t in work[len(handed) :]:
        yield [RunRow.of(s, Status.NOT_STARTED, why) for s in t.specs]


class PoolBroke(Exception):
    """A worker of the pool died; `why` says how, `by_stop` whether of the stop signal itself
    while the command was stopping (then it is part of the stop, not an error)."""

    def __init__(self, why: str, by_stop: bool):
        super().__init__(why)
        self.why, self.by_stop = why, by_stop

    def rows(self, task: Task, directory: Path, since: float) -> list[RunRow]:
        """The rows of a task that did not come back, from what its runs left on disk since
        `since` (a file of an earlier invocation, under --force, is not this one's)."""
        out = []
        for spec in task.specs:
            path = task.product.path(directory, spec.run_id)
            stored = task.product.stored(directory, spec.run_id)
            with contextlib.suppress(OSError):
                stored = stored if path.stat().st_mtime >= since else None
            if stored is not None:
                reason = "stored before the pool broke"
                out.append(RunRow.of(spec, stored, reason, message=reason))
            elif self.by_stop:
                resumable = checkpoint_path(directory, spec.run_id).exists()
                status = Status.CHECKPOINTED if resumable else Status.NOT_STARTED
                out.append(RunRow.of(spec, status, STOPPED, message=self.why))
            else:
                why = f"{self.why}; what it stored is kept, the next invocation resumes it"
                out.append(RunRow.of(spec, Status.ERROR, "worker died", message=why))
        return out

    @classmethod
    def of(cls, err: BaseException) -> PoolBroke:
        codes = exit_signals(err)
        named = ", ".join(signal_name(c) for c in sorted(codes or ()))
        why = f"a worker process of the pool died ({named or type(err).__name__})"
        of_stop = bool(codes) and codes <= set(STOP_SIGNALS)  # loky's workers
        of_stop = of_stop or type(err).__name__ == "KilledWorker"  # dask's, in our group
        return cls(why, PROCESS.requested and of_stop)


def signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:  # a real-time signal
        return f"signal {number}"


def exit_signals(err: BaseException) -> set[int] | None:
    """The signals that killed a loky pool's workers, from its TerminatedWorkerError's message
    ('The exit codes of the workers are {SIGKILL(-9)}'); None where it names none."""
    codes = {int(c) for c in re.findall(r"\((-\d+)\)", str(err))}
    return {-c for c in codes} or None


def worker_deaths() -> tuple[type[BaseException], ...]:
    """The exceptions by which joblib's back-ends say a worker died."""
    from joblib.externals.loky.process_executor import BrokenProcessPool

    kinds: list[type[BaseException]] = [BrokenProcessPool]  # TerminatedWorkerError among them
    with contextlib.suppress(ImportError):
        from distributed import KilledWorker

        kinds.append(KilledWorker)
    return tuple(kinds)


def pool_results(
    calls: Iterator[tuple], n_jobs: int, backend: str, on_abort: Callable[[], None]
) -> Results:
    """joblib's Parallel over the (function, *args) calls, driven from a thread that blocks
    the stop signals; their results as they come, here in the main thread. Ended before the
    calls are (a worker's death, a second Ctrl-C, the caller gone): `on_abort`, then this
    process's loky workers killed, so that nothing runs on after the command."""
    from joblib import Parallel, delayed, parallel_config

    inbox: queue.Queue = queue.Queue()

    def drive() -> None:
        if backend == "loky":
            config = parallel_config(backend="loky", initializer=ignore_stop_signals)
        else:  # on the client made by cli.execute.parallel_backend (a thread's own setting)
            config = parallel_config(backend="dask")
        try:
            with config:
                jobs = (delayed(f)(*args) for f, *args in calls)
                for rows in Parallel(n_jobs=n_jobs, return_as="generator_unordered")(jobs):
                    inbox.put(("rows", rows))
        except BaseException as err:  # handed to the main thread
            inbox.put(("error", err))
        inbox.put(("done", None))

    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:  # a thread starts with its creator's mask: this one, and all it makes, block them
        start_resource_trackers()
        signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)  # again: see there
        threading.Thread(target=drive, name="jamsweep-pool", daemon=True).start()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)  # a signal meanwhile comes now
    finished = False
    try:
        while True:
            try:
                what, value = inbox.get(timeout=0.1)  # the stop handler runs meanwhile
            except queue.Empty:
                continue
            if what == "done":
                finished = True
                return
            if what == "rows":
                yield value
            elif isinstance(value, worker_deaths()):
                raise PoolBroke.of(value) from value
            else:
                raise value
    finally:
        if not finished:
            on_abort()
            kill_workers()


def start_resource_trackers() -> None:
    """Start loky's and multiprocessing's resource trackers in this thread, before the pool's.
    Left to the pool, the first worker's spawn starts them there, and multiprocessing's
    ensure_running ends with SIG_UNBLOCK of SIGINT and SIGTERM in its thread (CPython 3.11's
    multiprocessing/resource_tracker.py), so every worker spawned from it would start able to
    die of them. Called with the stop signals blocked: the trackers inherit SIGUSR1 blocked (they
    ignore SIGINT and SIGTERM themselves), and the caller restores its mask afterwards."""
    from multiprocessing import resource_tracker as mp_resource_tracker

    from joblib.externals.loky.backend import resource_tracker

    resource_tracker.ensure_running()
    mp_resource_tracker.ensure_running()


def kill_workers() -> None:
    """SIGKILL this process's loky workers (they ignore the stop signals)."""
    for pid in loky_workers():
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)


def loky_workers() -> list[int]:
    """Pids of this process's loky worker processes (its children running loky's popen), from
    /proc; empty where there is none (not Linux, or no workers)."""
    me, pids = os.getpid(), []
    for d in Path("/proc").glob("[0-9]*"):
        try:
            ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            if ppid == me and b"popen_loky_posix" in (d / "cmdline").read_bytes():
                pids.append(int(d.name))
        except (OSError, ValueError, IndexError):  # gone meanwhile, or not ours to read
            continue
    return pids
