"""The states of one quasistatic chain (sim.chain), each stored as it is made.

The run files are the chain's checkpoints: a state is compressed from the stored state below it,
and the chain's origin (start packing, phi_J) is read from any stored state, so a killed chain
resumes with its next state, bitwise. Until a state is stored the origin is kept on its own in
DIR/checkpoints/chain-<id>.npz as soon as it is found; only with neither is it found again.
"""

from __future__ import annotations

import contextlib
import sys

from jamsweep.campaign.store import StoreError, read_info, read_run, run_path
from jamsweep.campaign.task.base import Task
from jamsweep.campaign.task.guard import Guard, Made, NotReady
from jamsweep.campaign.task.rows import RunRow, Status
from jamsweep.sim import chain
from jamsweep.sim.errors import SimulationFailure
from jamsweep.sim.quasistatic import Packing
from jamsweep.sim.spec import RunSpec


class ChainTask(Task):
    """The states of one sample's chain, in rising delta_phi."""

    kind = "chain"

    def cost(self) -> int:
        return chain.origin_cost(self.specs[0]) + sum(
            s.estimated_particle_steps() for s in self.specs
        )

    def _execute(self, guard: Guard) -> list[RunRow]:
        memory = ChainMemory(self.specs[0], guard)
        rows = []
        for k, spec in enumerate(self.specs, 1):
            rows.append(guard.run(spec, lambda spec=spec: memory.make(spec)))
            self._log(guard.options, k, rows[-1])
        if all(r.status.written for r in rows):
            with contextlib.suppress(OSError):  # the states hold the origin now
                memory.origin_file.unlink(missing_ok=True)
        return rows


class ChainMemory:
    """What one chain knows while it runs: its origin, the states stored by this task, and the
    failure that keeps it from starting (then every state fails alike, found once)."""

    def __init__(self, spec: RunSpec, guard: Guard):
        self.guard = guard
        self.key = chain.chain_id(spec)
        self.origin_file = chain.origin_path(guard.directory, self.key)
        self.origin: chain.Origin | None = None
        self.stored_here: dict[float, Packing] = {}  # delta_phi -> the state stored by this task
        self.no_origin: SimulationFailure | None = None

    def make(self, spec: RunSpec) -> Made:
        """The state of `spec` (or its failure), remembered once it is stored."""
        if self.no_origin is not None:
            return Made(chain.failed(spec, self.no_origin))
        below = self._below(spec)
        try:
            origin = self._origin(spec)
        except SimulationFailure as err:  # no start packing or no bracket of phi_J
            self.no_origin = err
            return Made(chain.failed(spec, err))
        try:
            res = chain.state(spec, origin, below, self.guard.stop_check)
        except SimulationFailure as err:  # this state's minimisation diverged
            return Made(chain.failed(spec, err))

        def remember() -> None:
            self.stored_here[spec.delta_phi] = chain.packing_from_result(res)

        return Made(res, after_write=remember)

    def _below(self, spec: RunSpec) -> Packing | None:
        """The state under `spec` (None for the first: the jamming point's minimum)."""
        below_spec = spec.below()
        if below_spec is None:
            return None
        if below_spec.delta_phi in self.stored_here:
            return self.stored_here[below_spec.delta_phi]
        data = self._stored(below_spec)
        if data is None:
            raise NotReady("the state below is missing")
        self.origin = self.origin or chain.origin_from_file(data)
        return chain.packing_from_file(data)

    def _origin(self, spec: RunSpec) -> chain.Origin:
        """Known, or read from any stored state, or the one saved by an earlier invocation, or
        found now (stoppable between its steps) and saved at once."""
        if self.origin is not None:
            return self.origin
        found = (self._stored(s) for s in chain.chain_specs(spec))
        data = next((d for d in found if d is not None), None)
        if data is not None:
            self.origin = chain.origin_from_file(data)
            return self.origin
        force = self.guard.options.force
        self.origin = None if force else chain.load_origin(self.origin_file, self.key)
        if self.origin is None:
            self.origin = chain.find_origin(spec, self.guard.stop_check)
            try:
                chain.save_origin(self.origin_file, self.origin, self.key)
            except OSError as err:  # a full disk: the states still get made
                print(f"jamsweep: could not save {self.origin_file}: {err}", file=sys.stderr)
        return self.origin

    def _stored(self, spec: RunSpec) -> dict | None:
        """A complete stored state (not under --force: those are being redone)."""
        path = run_path(self.guard.directory, spec.run_id)
        try:
            if not self.guard.options.force and path.exists():
                if read_info(path).status == Status.COMPLETE:
                    return read_run(path)
        except StoreError:
            pass
        return None
