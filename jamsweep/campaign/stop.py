"""How one invocation's stop reaches each of its tasks, wherever it runs and whenever it comes.

Only the command's own process acts on the stop signals (SIGTERM, SIGINT, SIGUSR1). Its handler
(cli.execute.stop_on_signals) sets this process's flag, which tasks running here (-j 1) see at
once, and writes the invocation's stop file DIR/locks/<invocation>.stop, which tasks in pool
workers (loky processes, dask workers on other nodes) look for at their chunk ends.

Pool workers are deaf to the signals from the moment they exist: they are spawned from a thread
that blocks them (cli.pool), so they start with them blocked, and their initializer
(`ignore_stop_signals`) ignores them before unblocking them, the way loky starts its resource
tracker (bpo-33613). A signal to the whole process group (SLURM's scancel, a preemption, Ctrl-C)
therefore never kills a worker that is still importing, idle between tasks or writing a file:
the command hears it, and its workers stop through the file. A loky worker whose command died
(it has been re-parented) stops as well, at its next look.
"""

from __future__ import annotations

import contextlib
import os
import signal
import time
from pathlib import Path

from jamsweep.sim.checkpoint import STOP_SIGNALS, stop_requested

LOOK_EVERY = 0.1  # s between looks at the stop file: a stat on a shared file system is not free


# the command a pool worker of ours was started by (ignore_stop_signals); None elsewhere
WORKER_OF: int | None = None


def stop_file(directory: Path, invocation: str) -> Path:
    """Where the command of `invocation` says its tasks are to stop (absolute: a dask worker
    has a working directory of its own)."""
    return Path(directory).resolve() / "locks" / f"{invocation}.stop"


def request_stop(path: Path) -> str | None:
    """Write the stop file (empty: its existence is the message); an error message where it
    could not be written, None otherwise."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.touch()
    except OSError as err:
        return f"could not write {path}: {err}"
    return None


def clear_stop(path: Path) -> None:
    with contextlib.suppress(OSError):
        path.unlink(missing_ok=True)


def ignore_stop_signals() -> None:
    """A pool worker's initializer: ignore the stop signals, then unblock them (a signal that
    arrived while the worker started is discarded; its command heard it too), and remember
    the command that started it (StopWatch: a worker re-parented has lost its command)."""
    global WORKER_OF
    WORKER_OF = os.getppid()
    for sig in STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)


def orphaned() -> bool:
    """This process is a pool worker of ours whose command has died (it was re-parented)."""
    return WORKER_OF is not None and os.getppid() != WORKER_OF


def exit_if_orphaned() -> None:
    """A worker whose command died, its task stopped: nobody will take its result or give it
    another task, and it is deaf to the stop signals, so it ends itself."""
    if orphaned():
        os._exit(0)


class StopWatch:
    """Whether one task's invocation is to stop, seen from the process the task runs in: this
    process's flag (a handler here, -j 1), the invocation's stop file, or, in a loky worker of
    ours, its command gone (the worker re-parented).

    Called at every chunk end of a run, so the file is looked at no more than every
    LOOK_EVERY seconds; once seen, a stop stays seen."""

    def __init__(self, path: Path | None = None):
        self.path = path
        self.next_look = 0.0
        self.seen = False

    def __call__(self) -> bool:
        if self.seen or stop_requested():
            return True
        now = time.monotonic()
        if now >= self.next_look:
            self.next_look = now + LOOK_EVERY
            self.seen = orphaned() or (self.path is not None and self.path.exists())
        return self.seen
