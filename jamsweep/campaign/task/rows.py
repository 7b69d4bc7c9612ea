"""What executing a run reports: one Status and one RunRow record, whatever the task type."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from jamsweep.sim.spec import RunSpec


class Status(StrEnum):
    """How one run of one invocation ended. The first two are the run's own outcome, stored
    in its file; the others say why this invocation left it without a file."""

    COMPLETE = "complete"
    FAILED = "failed"  # a numerical failure, stored with its reason
    CHECKPOINTED = "checkpointed"  # stopped by a signal or the wall-time budget; resumable
    NOT_STARTED = "not started"  # a stop came before it started (or before its chain's origin)
    LOCKED = "locked"  # another process holds it
    WRITE_ERROR = "write error"  # computed, but its file could not be written (a full disk)
    ERROR = "error"  # anything else: a bug, reported, never raised

    # members and their strings are one key: Counter lookups and set comparisons by string work
    __hash__ = str.__hash__

    @property
    def written(self) -> bool:
        """The run has its file: nothing of it is left to do."""
        return self in (Status.COMPLETE, Status.FAILED)


STOPPED = "stop requested or wall-time budget used up"


@dataclass
class RunRow:
    """One run's summary line (the `run` table, the progress bar and the log)."""

    run_id: str
    rho: float
    phi: float
    seed: int
    status: Status
    stop_reason: str
    message: str = ""
    steps: int = 0
    steps_growth: int = 0
    wall_seconds: float = 0.0
    pressure: float | None = None
    z_all: float | None = None
    resumed_at: int | None = None

    @classmethod
    def of(cls, spec: RunSpec, status: Status, reason: str, res=None, message: str = "") -> RunRow:
        """The row of `spec`, with the numbers of its SceneResult `res` when there is one."""
        if res is None:
            return cls(spec.run_id, spec.rho, spec.phi, spec.seed, status, reason, message)
        f = res.final
        return cls(
            run_id=spec.run_id,
            rho=spec.rho,
            phi=res.phi,
            seed=spec.seed,
            status=status,
            stop_reason=reason,
            message=(res.message + "\n" + message).strip(),
            steps=res.steps_growth + res.steps_relax + res.steps_fire,
            steps_growth=res.steps_growth,
            wall_seconds=round(res.wall_seconds, 3),
            pressure=None if f is None else f.pressure,
            z_all=None if f is None else 2 * f.contacts / spec.n_particles,
        )

    def line(self) -> str:
        """One log line for this run."""
        resumed = "" if self.resumed_at is None else f", resumed at step {self.resumed_at}"
        return (
            f"{self.run_id} rho={self.rho} phi={self.phi} seed={self.seed}: "
            f"{self.stop_reason} ({self.wall_seconds:.1f} s{resumed})"
        )
