"""Mechanics jobs: the elastic constants, stability and modes of complete static runs, each
written to DIR/mechanics/<run_id>.h5 through the same guarded path as a run (lock, stops and the
wall-time budget, stale temporaries, atomic write, one row); the run files are only read."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from jamsweep.campaign.mechanics import (
    mechanics,
    mechanics_done,
    mechanics_path,
    source_of,
    write_mechanics,
)
from jamsweep.campaign.store import run_path
from jamsweep.campaign.task.base import Task
from jamsweep.campaign.task.guard import Guard, Made, Options, Product, write_error
from jamsweep.campaign.task.rows import RunRow, Status
from jamsweep.sim.mechanics.modes import DENSE_LIMIT
from jamsweep.sim.spec import RunSpec


class MechanicsFiles(Product):
    lock_prefix = "mechanics-"

    def path(self, directory: Path, run_id: str) -> Path:
        return mechanics_path(directory, run_id)

    def stored(self, directory: Path, run_id: str) -> Status | None:
        return Status.COMPLETE if mechanics_done(directory, run_id) else None

    def store(self, directory: Path, spec: RunSpec, made: Made, options: Options) -> RunRow:
        result = made.result
        source = source_of(directory, spec.run_id)
        try:
            write_mechanics(directory, spec.run_id, result, source)
        except OSError as err:
            return write_error(spec, self.path(directory, spec.run_id), err)
        s = result.scalars
        row = RunRow.of(spec, Status.COMPLETE, verdict(s))
        row.phi = source["phi"]  # a quasistatic state's own phi
        row.pressure = s["pressure"]
        row.wall_seconds = round(s["mechanics_seconds"], 3)
        return row


def verdict(s: dict) -> str:
    """One word or phrase for the log: stable, or what is unstable."""
    bad = []
    if s.get("negative_modes", 0):
        bad.append(f"{s['negative_modes']} negative modes")
    if s.get("extra_zero_modes", 0):
        bad.append(f"{s['extra_zero_modes']} extra zero modes")
    if s.get("strain_stable", 1) == 0:
        bad.append("shear-unstable box")
    if s.get("strain_stable", 1) == -1:
        bad.append("moduli undefined")
    return "stable" if not bad else ", ".join(bad)


@dataclass
class MechanicsTask(Task):
    """The mechanics of complete static runs, one file each; every eigenvalue up to
    `dense_limit` network particles, the lowest modes only above."""

    dense_limit: int = DENSE_LIMIT
    kind = "mechanics"
    product = MechanicsFiles()

    def cost(self) -> int:
        """In particle-steps at cli.common.PLAN_RATE (4e7 a second): the dense spectrum's
        (2N)^3 dominates up to N = 4096 (about 0.1 s at N = 512, measured), the sparse solves
        beyond."""
        return sum(
            int(0.025 * min(s.n_particles, self.dense_limit) ** 3 + 2000 * s.n_particles)
            for s in self.specs
        )

    def _execute(self, guard: Guard) -> list[RunRow]:
        rows = []
        for k, spec in enumerate(self.specs, 1):
            run = run_path(guard.directory, spec.run_id)
            made = lambda run=run: Made(mechanics(run, dense_limit=self.dense_limit))  # noqa: E731
            rows.append(guard.run(spec, made))
            self._log(guard.options, k, rows[-1])
        return rows
