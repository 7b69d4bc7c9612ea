"""How one invocation's stop reaches each of its tasks, wherever it runs and whenever it comes.

Only the command's own process acts on the stop signals (SIGTERM, SIGINT, SIGUSR1). Its handler
(cli.execute.stop_on_signals) sets this process's stop (sim.stopping), which tasks running here
(-j 1) see at once, and writes the invocation's stop file DIR/locks/<invocation>.stop, which
tasks in pool workers (loky processes, dask workers on other nodes) look for at their chunk
ends (sim.stopping.StopWatch).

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
from pathlib import Path

from jamsweep.sim.stopping import PROCESS, STOP_SIGNALS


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
    the command that started it (sim.stopping.StopWatch: a worker re-parented has lost its
    command)."""
    PROCESS.worker_of = os.getppid()
    for sig in STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)


def exit_if_orphaned() -> None:
    """A worker whose command died, its task stopped: nobody will take its result or give it
    another task, and it is deaf to the stop signals, so it ends itself."""
    if PROCESS.orphaned():
        os._exit(0)
