"""The one guarded path every run of every task type goes through (Guard.run).

In order: a stop or the wall-time budget (not started), the run's lock (locked), a run finished
meanwhile by another process (complete), the stale temporaries of a killed writer, the run
itself, its observables (a failure there keeps the run, with a note: they can be recomputed),
the atomic write of its file (write error: nothing half-written, its checkpoint kept), then the
clean-up of what the run no longer needs. A stop inside the run is 'checkpointed' (or 'not
started' before anything of it was kept); any other exception is 'error', never raised, so one
bad run never stops the others. Signal handlers are installed per task (task.Task.execute).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from jamsweep.campaign.lock import run_lock
from jamsweep.campaign.store import StoreError, read_info, run_path, write_run
from jamsweep.campaign.task.rows import STOPPED, RunRow, Status
from jamsweep.files import remove_stale_temporaries
from jamsweep.sim.checkpoint import Checkpointer
from jamsweep.sim.errors import Interrupted
from jamsweep.sim.spec import RunSpec
from jamsweep.sim.stopping import StopCheck, StopWatch


@dataclass(frozen=True)
class Options:
    """How an invocation executes its tasks. `config_yaml`: the resolved config stored in each
    run file, or a map from run id to it; `deadline`: a time.time() value (--max-wall);
    `echo`: a log line on stderr as each run of a multi-run task ends; `invocation`,
    `parent_pid` and `stop_file`: set by the command line (campaign.stop: how its stop reaches
    the task)."""

    config_yaml: str | dict[str, str] = ""
    checkpoint_every: float = 600.0
    deadline: float | None = None
    force: bool = False
    echo: bool = False
    invocation: str | None = None  # the command's id: a stop holds for its tasks only
    parent_pid: int | None = None  # the command's process: tasks elsewhere are in its workers
    stop_file: Path | None = None  # written when the command is told to stop (campaign.stop)

    def text(self, spec: RunSpec) -> str:
        c = self.config_yaml
        return c if isinstance(c, str) else c[spec.run_id]


class NotReady(Exception):
    """A run that cannot start in this invocation (e.g. the state below it in its chain is
    missing); its row is 'not started' with this reason."""


@dataclass
class Made:
    """What a run's computation gives the guard: its result, the step it resumed from, and
    what to remove once its file is written (its checkpoint)."""

    result: object  # SceneResult
    resumed_at: int | None = None
    after_write: Callable[[], None] | None = None


class Product:
    """What a guarded run writes: its file in DIR, whether it is done, and how it is stored.
    This one is the run file (DIR/runs/<run_id>.h5); task.mechanics has the other."""

    lock_prefix = ""  # lock DIR/locks/<prefix><run_id>.lock

    def path(self, directory: Path, run_id: str) -> Path:
        return run_path(directory, run_id)

    def stored(self, directory: Path, run_id: str) -> Status | None:
        """What the run's whole file says it is (complete or failed); None without one."""
        path = self.path(directory, run_id)
        try:
            return Status(read_info(path).status) if path.exists() else None
        except StoreError:
            return None

    def done(self, directory: Path, run_id: str) -> bool:
        """A complete file exists (written meanwhile by another process)."""
        return self.stored(directory, run_id) == Status.COMPLETE

    def store(self, directory: Path, spec: RunSpec, made: Made, options: Options) -> RunRow:
        """Measure a complete run's observables (a failure keeps the run, with a note) and write
        its file; the row. A failed write is a write error, nothing half-written."""
        res, note = made.result, ""
        measured = None
        if res.status == Status.COMPLETE:
            try:
                measured = measure(res)
            except Exception as err:  # keep the run; its observables can be recomputed
                note = f"observables failed: {type(err).__name__}: {err}"
        try:
            write_run(directory, res, options.text(spec), measured)
        except Exception as err:  # e.g. a full disk: nothing half-written, checkpoint kept
            return write_error(spec, self.path(directory, spec.run_id), err, res)
        if made.after_write is not None:
            made.after_write()
        row = RunRow.of(spec, Status(res.status), res.stop_reason, res, message=note)
        row.resumed_at = made.resumed_at
        return row


def write_error(spec: RunSpec, path: Path, err: Exception, res=None) -> RunRow:
    row = RunRow.of(spec, Status.WRITE_ERROR, "result not written", res)
    row.message = f"{path}: {type(err).__name__}: {err}"
    return row


RUN_FILES = Product()


class Guard:
    """Runs computations into DIR under the rules of the module docstring."""

    def __init__(self, directory: Path, options: Options, product: Product = RUN_FILES):
        self.directory = Path(directory)
        self.options = options
        self.product = product
        self.stop_seen = StopWatch(options.stop_file)
        # for long work between its steps (a chain's origin and states), handed to the sim
        self.stop_check = StopCheck(
            self.stop_seen,
            options.deadline,
            "stopped within a chain (its origin or a state): made again on resume",
        )

    def stopping(self) -> bool:
        """The invocation is told to stop, or its wall-time budget is used up."""
        return self.stop_check.stopping()

    def checkpointer(self, path: Path) -> Checkpointer:
        """A restart point at `path`, its stale temporaries gone (removed first under force)."""
        remove_stale_temporaries(path.parent, path.name)  # left by a killed writer
        options = self.options
        cp = Checkpointer(path, options.checkpoint_every, options.deadline, self.stop_seen)
        if self.options.force:
            cp.remove()
        return cp

    def run(self, spec: RunSpec, make: Callable[[], Made]) -> RunRow:
        """Compute `spec` with `make` and store it; its row. Never raises."""
        if self.stopping():
            return RunRow.of(spec, Status.NOT_STARTED, STOPPED)
        product, directory = self.product, self.directory
        try:
            with run_lock(directory, product.lock_prefix + spec.run_id) as mine:
                if not mine:
                    return RunRow.of(spec, Status.LOCKED, "running elsewhere")
                if not self.options.force and product.done(directory, spec.run_id):
                    return RunRow.of(spec, Status.COMPLETE, "done by another process")
                path = product.path(directory, spec.run_id)
                remove_stale_temporaries(path.parent, path.name)  # left by a killed writer
                try:
                    made = make()
                except Interrupted as why:
                    status = Status.CHECKPOINTED if why.kept else Status.NOT_STARTED
                    reason = "checkpointed" if why.kept else str(why)
                    return RunRow.of(spec, status, reason, message=str(why) if why.kept else "")
                except NotReady as why:
                    return RunRow.of(spec, Status.NOT_STARTED, str(why))
                return product.store(directory, spec, made, self.options)
        except Exception as err:
            return RunRow.of(spec, Status.ERROR, f"{type(err).__name__}: {err}")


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
