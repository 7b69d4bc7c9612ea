"""What every task type is: runs made together, each through the one guarded path."""

from __future__ import annotations

import os
import sys
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from jamsweep.campaign.stop import exit_if_orphaned
from jamsweep.campaign.task.guard import RUN_FILES, Guard, Options, Product
from jamsweep.campaign.task.rows import RunRow
from jamsweep.sim.spec import RunSpec
from jamsweep.sim.stopping import PROCESS, catch_stop_signals


@dataclass
class Task(ABC):
    """Runs that are made together, in this order."""

    specs: list[RunSpec]

    kind: ClassVar[str] = "run"  # what the log calls one task of this type
    product: ClassVar[Product] = RUN_FILES  # what its runs write

    @abstractmethod
    def cost(self) -> int:
        """Estimated particle-steps of the whole task."""

    @abstractmethod
    def _execute(self, guard: Guard) -> list[RunRow]:
        """Each run through guard.run, in order."""

    def execute(self, directory: Path, options: Options | None = None) -> list[RunRow]:
        """Make and store every run of the task (resuming what an earlier invocation kept); one
        row per run. Never raises for a run's failure; stop signals stop it cleanly."""
        options = options or Options()
        PROCESS.begin(options.invocation)
        in_worker = options.parent_pid is not None and os.getpid() != options.parent_pid
        try:
            with catch_stop_signals(keep=in_worker):
                return self._execute(Guard(Path(directory), options, self.product))
        finally:
            exit_if_orphaned()  # its command died: what it stored is stored, it ends

    @property
    def run_ids(self) -> list[str]:
        return [s.run_id for s in self.specs]

    def _log(self, options: Options, k: int, row: RunRow) -> None:
        if options.echo:
            line = f"[{k}/{len(self.specs)} of its {self.kind}] {row.line()}"
            print(line, file=sys.stderr, flush=True)
