"""Shared growth: one growth path per sample, and a branch at any target phi.

The report grows every target phi from its own phi(0) = f^2 phi. Here a sample (rho, seed, N,
numerics) grows once: its RunSpec at `phi_end`, in the box L(phi_end), from f^2 phi_end, with
the report's growth law and numerics in phi_end's units. The path passes phi at step
    n(phi) = ceil((sqrt(phi / phi_end) / f - 1) / (g_r h)),
the first step with phi_end s(n)^2 >= phi, s = sigma(t) / sigma(t_0) of the path.

A branch at phi is the path's state at step n(phi) mapped to the units of an independent run at
phi (l_u = sigma_L there, m_u = m_L, t_u = m_u / eta_n): with s = s(n), lengths divide by s,
masses by s^2 and times by s. Positions are rescaled by L(phi) / L(phi_end) (= 1/s up to the
overshoot of at most one step, ~1e-5 relative, so the branch is at phi exactly); velocities keep
their numbers, and so does k_n. The dashpot does not: the path's eta_n reads eta_n / s in the
branch's units, so up to the branch point the damping was 1/s times the report's (3.5 % more
for phi = 0.84, phi_end = 0.9); from there on the branch relaxes with the report's numbers and
time step. That, and phi(0) = f^2 phi_end instead of f^2 phi, is how the protocol differs from
the report's; `jamsweep bench accuracy` measures the effect.

The path keeps copies of its state (at most max_saved, evenly spaced in steps); a branch below
the path's current step regrows from the nearest copy. md_steps is independent of chunking, so
a branch is bitwise the same whichever other branches were taken before, or if it is the only
one.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from jamsweep.sim import observables
from jamsweep.sim.errors import SimulationFailure
from jamsweep.sim.result import SceneResult
from jamsweep.sim.scene import Scene
from jamsweep.sim.spec import RunSpec
from jamsweep.sim.state import Start

if TYPE_CHECKING:
    from jamsweep.sim.checkpoint import Checkpointer

MAX_SAVED = 64


class SharedPath:
    """The growth path of one sample to phi_end; `branch(phi)` gives a Scene at phi.

    With a `checkpointer` (sim.checkpoint.Checkpointer) the live path writes restart points as
    a run does, resumes from one when it is created, and stops (Interrupted) when a stop is
    requested: a killed task regrows nothing it had grown. Growth is independent of chunking,
    so the resumed path, and every branch from it, is bitwise the uninterrupted one."""

    def __init__(
        self,
        sample: RunSpec,
        phi_end: float,
        max_saved: int = MAX_SAVED,
        checkpointer: Checkpointer | None = None,
    ):
        if not 0.0 < phi_end < 1.0:
            raise ValueError(f"phi_end = {phi_end} must be in (0, 1)")
        self.spec_end = sample.model_copy(update={"phi": phi_end, "shared_phi_end": None})
        self.phi_end = phi_end
        self.checkpointer = checkpointer
        self.scene = Scene(self.spec_end)
        self.scene.checkpointer = checkpointer
        resumed = self.scene.resume()
        self.resumed_at = self.scene.resumed_at
        # raises SimulationFailure("init") if RSA fails
        self.live = resumed if resumed is not None else self.scene._make_state()
        self.initial = self.scene.progress.initial_positions
        n = self.scene.n_growth
        every = self.spec_end.integration.check_interval
        self.save_every = max(every, math.ceil(n / max_saved)) if max_saved else 0
        # a resumed path has no copy below its step: a branch there regrows from placement
        self.saved: dict[int, object] = {} if resumed is not None else {0: copy.deepcopy(self.live)}

    def crossing_step(self, phi: float) -> int:
        s = self.spec_end
        if not 0 < phi <= self.phi_end:
            raise ValueError(f"phi = {phi} is not on the path (0, {self.phi_end}]")
        grow = (math.sqrt(phi / self.phi_end) / s.initial_fraction - 1.0) / (s.growth_rate * s.h)
        return min(max(0, math.ceil(grow - 1e-9)), self.scene.n_growth)

    def _grow(self, scene: Scene, st, to_step: int, live: bool) -> None:
        every = self.spec_end.integration.check_interval
        while scene.step < to_step:
            scene._md(st, min(every, to_step - scene.step))
            if live and self.save_every and scene.step % self.save_every == 0:
                self.saved[scene.step] = copy.deepcopy(st)
            if live and self.checkpointer is not None:
                # may write, or stop: Interrupted
                self.checkpointer.at_chunk_end(scene.spec, scene.progress, st, scene.wall_seconds)

    def state_at(self, step: int):
        """A copy of the path's state after `step` steps (growing the live path if needed)."""
        if step >= self.scene.step:
            self._grow(self.scene, self.live, step, live=True)
            return copy.deepcopy(self.live)
        regrow = Scene(self.spec_end)
        below = [k for k in self.saved if k <= step]
        if below:
            regrow.progress.step = max(below)
            st = copy.deepcopy(self.saved[regrow.step])
        else:
            st = regrow._make_state()
        self._grow(regrow, st, step, live=False)
        return st

    def branch_spec(self, phi: float) -> RunSpec:
        return self.spec_end.model_copy(update={"phi": phi, "shared_phi_end": self.phi_end})

    def start(self, phi: float) -> Start:
        """The path's state where it crosses phi, in phi's units (module docstring)."""
        n = self.crossing_step(phi)
        st = self.state_at(n)
        ratio = self.branch_spec(phi).box_length / self.spec_end.box_length
        return Start(self.initial * ratio, st.positions() * ratio, st.velocities(), n)

    def branch(self, phi: float) -> Scene:
        """A Scene at phi that starts relaxing from the path's state."""
        return Scene(self.branch_spec(phi), start=self.start(phi))


def lazy_start(
    spec: RunSpec,
    paths: dict[str, SharedPath],
    checkpointer: Callable[[str], Checkpointer] | None = None,
) -> Callable[[], Start]:
    """The start of shared-growth run `spec`, computed when called: from its sample's path in
    `paths` (keyed by path run id), grown there first if missing. Runs that share `paths`
    share growth. A failed growth raises SimulationFailure inside the run, which fails it. The
    path keeps no copies (runner tasks branch in rising phi: a lower phi regrows from 0).
    `checkpointer(key)` gives the path's restart points (SharedPath)."""

    def start() -> Start:
        key = spec.path_spec().run_id
        if key not in paths:
            cp = checkpointer(key) if checkpointer is not None else None
            paths[key] = SharedPath(spec, spec.shared_phi_end, max_saved=0, checkpointer=cp)
        return paths[key].start(spec.phi)

    return start


def path_cost(branches: list[RunSpec]) -> int:
    """Estimated particle-steps of the branches of one shared path: its growth once, then each
    branch's relaxation."""
    path = branches[0].path_spec()
    return path.n_particles * path.n_growth_steps + sum(
        s.estimated_particle_steps(growth=False) for s in branches
    )


def jammed(result: SceneResult) -> bool:
    """The jammed verdict of observables.jammed on a complete branch's static state."""
    contacts = observables.find_contacts(
        result.final_positions, result.diameters, result.box_length
    )
    return bool(
        observables.network_measures(contacts, result.box_length, result.spec.k_n)["jammed"]
    )


@dataclass
class Bisection:
    rho: float
    seed: int
    n_particles: int
    phi_lo: float  # highest phi found unjammed
    phi_hi: float  # lowest phi found jammed
    evaluations: list[dict] = field(default_factory=list)
    wall_seconds: float = 0.0
    note: str = ""
    hi_result: SceneResult | None = field(default=None, repr=False)  # the branch at phi_hi

    @property
    def phi_c(self) -> float:
        return 0.5 * (self.phi_lo + self.phi_hi)

    @property
    def stderr(self) -> float:
        return (self.phi_hi - self.phi_lo) / math.sqrt(12)


def bisect(
    sample: RunSpec,
    lo: float,
    hi: float,
    resolution: float,
    phi_end: float | None = None,
    stop_check: Callable[[], None] | None = None,
) -> Bisection:
    """phi_c of one sample by bisection on its shared growth path: the bracket [lo, hi] must be
    unjammed at lo and jammed at hi; halved until narrower than `resolution`. Each evaluation
    is a branch relaxed with the sample's relax settings. `stop_check` is called before each
    one; it may raise (sim.errors.Interrupted) to stop the bisection."""
    t0 = time.perf_counter()
    out = Bisection(sample.rho, sample.seed, sample.n_particles, lo, hi)
    try:
        path = SharedPath(sample, phi_end if phi_end is not None else hi)
    except SimulationFailure as err:  # e.g. RSA cannot place the disks at f^2 phi_end
        out.note = f"path failed: {err}"
        out.phi_lo = out.phi_hi = float("nan")
        out.wall_seconds = time.perf_counter() - t0
        return out

    def verdict(phi: float) -> bool | None:
        if stop_check is not None:
            stop_check()
        res = path.branch(phi).run()
        ok = res.status == "complete"
        j = jammed(res) if ok else None
        out.evaluations.append(
            dict(phi=phi, jammed=j, stop_reason=res.stop_reason, wall_seconds=res.wall_seconds)
        )
        if j:
            out.hi_result = res  # bisection only lowers phi_hi: the last jammed branch is it
        return j

    try:
        if verdict(lo) is not False or verdict(hi) is not True:
            out.note = "bracket does not hold: need unjammed at lo and jammed at hi"
            out.phi_lo = out.phi_hi = float("nan")
        while np.isfinite(out.phi_lo) and out.phi_hi - out.phi_lo > resolution:
            mid = 0.5 * (out.phi_lo + out.phi_hi)
            j = verdict(mid)
            if j is None:
                out.note = f"branch at phi = {mid} failed"
                break
            if j:
                out.phi_hi = mid
            else:
                out.phi_lo = mid
    except SimulationFailure as err:
        out.note = f"path failed: {err}"
        out.phi_lo = out.phi_hi = float("nan")
    out.wall_seconds = time.perf_counter() - t0
    return out
