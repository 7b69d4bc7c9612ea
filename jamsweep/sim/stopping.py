"""Stopping a run: this process's stop (set by a stop signal), the handlers that set it, and
the watch a run asks at its chunk ends whether to stop (StopWatch: the process's stop, the
invocation's stop file, a lost command).

A signal handler takes no arguments, so the stop it sets is one object per process (PROCESS);
whatever stops is handed that object (a StopWatch, a Checkpointer) instead of reading a module
global, and a test can hand it another. campaign.stop writes the stop files and makes pool
workers deaf to the signals; cli.execute installs the command's own handler.
"""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from jamsweep.sim.errors import Interrupted

STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGUSR1)
LOOK_EVERY = 0.1  # s between looks at the stop file: a stat on a shared file system is not free


class ProcessStop:
    """A process's stop: whether it was told to stop, for which invocation (a command, or a
    call), and, in a pool worker of ours, the command that started it."""

    def __init__(self) -> None:
        self.requested = False
        # so that a stop of one command never stops the next in the same process
        self.invocation: str | None = None
        self.worker_of: int | None = None  # set by campaign.stop.ignore_stop_signals

    def request(self) -> None:
        self.requested = True

    def begin(self, invocation: str | None) -> None:
        """Clear the stop for a new invocation (None: every call is a new one); tasks of the
        same invocation keep a stop that arrived between them."""
        if invocation is None or self.invocation != invocation:
            self.requested, self.invocation = False, invocation

    def orphaned(self) -> bool:
        """This process is a pool worker of ours whose command has died (it was re-parented)."""
        return self.worker_of is not None and os.getppid() != self.worker_of


# This process's: the running scene checkpoints at its next chunk end, and runs that have not
# started do not start (campaign.task.guard).
PROCESS = ProcessStop()


@contextmanager
def catch_stop_signals(keep: bool = False, stop: ProcessStop = PROCESS) -> Iterator[None]:
    """SIGTERM / SIGINT / SIGUSR1 set the process-wide stop flag while the body runs: a running
    scene checkpoints at its next chunk end (checkpoint.Checkpointer.at_chunk_end), long work
    checks the flag between its steps, and nothing new starts. Every task type executes under this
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
        stop.request()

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
        if not (keep or stop.requested):
            for sig, previous in old.items():
                signal.signal(sig, previous)


class StopWatch:
    """Whether one task's invocation is to stop, seen from the process the task runs in: this
    process's flag (a handler here, -j 1), the invocation's stop file (campaign.stop), or, in
    a pool worker of ours, its command gone (the worker re-parented).

    Called at every chunk end of a run, so the file is looked at no more than every
    LOOK_EVERY seconds; once seen, a stop stays seen."""

    def __init__(self, path: Path | None = None, process: ProcessStop = PROCESS):
        self.path = path
        self.process = process
        self.next_look = 0.0
        self.seen = False

    def __call__(self) -> bool:
        if self.seen or self.process.requested:
            return True
        now = time.monotonic()
        if now >= self.next_look:
            self.next_look = now + LOOK_EVERY
            self.seen = self.process.orphaned() or (self.path is not None and self.path.exists())
        return self.seen


class StopCheck:
    """A stop for long work that has no scene chunk ends (a chain's origin and its states):
    called between its steps, it raises Interrupted (nothing kept) once `watch` says stop or
    the wall-time `deadline` (a time.time() value) has passed."""

    def __init__(self, watch: Callable[[], bool], deadline: float | None, message: str):
        self.watch, self.deadline, self.message = watch, deadline, message

    def stopping(self) -> bool:
        return self.watch() or (self.deadline is not None and time.time() >= self.deadline)

    def __call__(self) -> None:
        if self.stopping():
            raise Interrupted(self.message, kept=False)
