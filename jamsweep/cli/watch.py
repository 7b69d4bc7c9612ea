"""Progress per run while multi-run tasks (a shared growth path, a quasistatic chain) are still
running: their workers return only at the task's end, hours apart at scale, so the parent
watches DIR/runs for their run files instead, whatever the back-end (loky, dask on a shared
file system)."""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from pathlib import Path

from jamsweep.campaign.store import RUNS, StoreError, read_info

POLL_SECONDS = 1.0  # one directory listing per second: cheap even on a parallel file system


class Tally:
    """Counts each run once, from its task's row or from its file, whichever comes first, and
    advances the progress bar (thread-safe: the watcher calls it from its own thread)."""

    def __init__(self, advance: Callable[[str, bool], None]):
        self._advance = advance  # (run_id, failed) -> None
        self._lock = threading.Lock()
        self.counted: dict[str, str] = {}  # run_id -> "row" or "file"

    def count(self, run_id: str, failed: bool, source: str) -> bool:
        with self._lock:
            if run_id in self.counted:
                return False
            self.counted[run_id] = source
            self._advance(run_id, failed)
            return True


class RunFileWatcher:
    """Polls DIR/runs every `interval` s for run files of `run_ids` written after it started
    (a file there before, e.g. under --force, counts once it is rewritten) and tells `tally`."""

    def __init__(
        self, directory: Path, run_ids: set[str], tally: Tally, interval: float | None = None
    ):
        self.runs = Path(directory) / RUNS
        self.waiting = set(run_ids)
        self.tally = tally
        self.interval = POLL_SECONDS if interval is None else interval
        self.before = {rid: self._mtime(rid) for rid in self.waiting}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="run-file-watcher", daemon=True)

    def _mtime(self, run_id: str) -> int | None:
        try:
            return (self.runs / f"{run_id}.h5").stat().st_mtime_ns
        except OSError:
            return None

    def poll(self) -> None:
        try:
            names = {e.name for e in os.scandir(self.runs)}
        except OSError:  # not created yet
            return
        for run_id in [r for r in self.waiting if f"{r}.h5" in names]:
            mtime = self._mtime(run_id)
            if mtime is None or mtime == self.before[run_id]:
                continue
            try:
                failed = read_info(self.runs / f"{run_id}.h5").status != "complete"
            except StoreError:
                continue  # being replaced: next poll
            self.waiting.discard(run_id)
            self.tally.count(run_id, failed, "file")

    def _loop(self) -> None:
        while not self._stop.wait(self.interval):
            self.poll()

    def __enter__(self) -> RunFileWatcher:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()
