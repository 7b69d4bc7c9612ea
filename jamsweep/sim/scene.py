"""One scene: a resolved RunSpec -> initial state -> growth -> relaxation -> final static state.

This is the one stateful driver around the kernels (jamsweep.sim.kernel). It converts the spec to
arrays at one boundary, runs the phases in chunks of `integration.check_interval` steps, checks
for numerical failure and the stop criteria between chunks (read-only: checks never change the
trajectory), samples the time series, and returns a SceneResult with everything in particle-id
order. docs/physics.md sections 3-5 define the protocol; docs/protocol.md explains the stop rules.
"""

from __future__ import annotations

import math
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from jamsweep.sim.errors import Interrupted, SimulationFailure
from jamsweep.sim.kernel import fire, integrate
from jamsweep.sim.kernel.integrate import FX, FY, VX, VY
from jamsweep.sim.placement import final_diameters, initial_configuration
from jamsweep.sim.spec import RunSpec
from jamsweep.sim.state import Start, State
from jamsweep.sim.stops import (
    FIRE_MAX_STEPS,
    FORCE_TOLERANCE,
    KE_THRESHOLD,
    MAX_TIME,
    UNJAMMED,
    UnjammedWatch,
)


@dataclass
class SceneResult:
    """One run's outcome, as `run_scene` returns it and a run file stores it.

    Lengths are in l_u (the large disk's diameter), times in t_u (docs/physics.md, units);
    positions are (N, 2) arrays in a periodic box of side `box_length`.

    Examples
    --------
    >>> import jamsweep
    >>> cfg = jamsweep.parse_config(
    ...     {"system": {"n_particles": 64}, "grid": {"rho": [1.4], "phi": [0.86], "seeds": [1]}}
    ... )
    >>> result = jamsweep.run_scene(jamsweep.expand_grid(cfg)[0])
    >>> result.stop_reason, result.final["pressure"] > 0
    ('force_tolerance', True)
    """

    spec: RunSpec
    status: str  # "complete" or "failed"
    stop_reason: str
    message: str
    box_length: float
    h: float
    initial_positions: np.ndarray  # (N, 2)
    diameters: np.ndarray  # (N,) final diameters, l_u
    growth_positions: np.ndarray  # (N, 2) at the end of growth
    growth_velocities: np.ndarray
    final_positions: np.ndarray
    final_velocities: np.ndarray
    series: dict[str, np.ndarray]
    steps_growth: int
    steps_relax: int
    steps_fire: int
    relax_time: float  # t_u of damped relaxation after growth
    rebuilds: int
    wall_seconds: float
    final: dict[str, float]  # measures of the final state (kinetic, elastic, pressure, ...)
    snapshots: list  # (time, positions, velocities) every record.snapshot_interval
    contact_times: dict[str, float]  # t_c per pair type (ss, ls, ll), Eq. 5
    restitutions: dict[str, float]  # e per pair type, Eq. 6
    # protocol-specific root attributes (quasistatic: phi_J, delta_phi, ...; may set phi) and
    # named extra snapshots {name: (attributes, positions)}
    extra: dict = field(default_factory=dict)
    extra_snapshots: dict = field(default_factory=dict)


class Scene:
    """Runs one spec. `run()` returns a SceneResult; it never raises for a numerical failure."""

    def __init__(
        self,
        spec: RunSpec,
        progress: Callable[[str, float], None] | None = None,
        start: Start | Callable[[], Start] | None = None,
    ):
        """With `start` (or a function giving it, called only if there is no checkpoint to
        resume: a shared path grows only when needed) the scene only relaxes, from there. A
        shared-growth spec needs one: jamsweep.sim.shared.lazy_start gives it (run.run_scene
        and the campaign runner call it)."""
        if spec.delta_phi is not None:
            raise ValueError(
                f"run {spec.run_id} is a quasistatic state (delta_phi = {spec.delta_phi}), not a "
                "growth run: use jamsweep.run_scene (or jamsweep.sim.chain) to make it"
            )
        if start is None and spec.shared_phi_end is not None:
            raise ValueError(
                f"run {spec.run_id} branches off a shared growth path: give its start "
                "(jamsweep.sim.shared.lazy_start) or use jamsweep.sim.run.run_scene"
            )
        self.spec = spec
        self.start = start
        self.progress = progress
        self.h = spec.h
        self.n_growth = spec.n_growth_steps
        self.step = 0
        self.series: dict[str, list] = {
            k: []
            for k in ("time", "kinetic_energy", "elastic_energy", "phi", "pressure", "contacts")
        }
        self.series_every = max(
            1, round(spec.series_interval / self.h / spec.integration.check_interval)
        )
        self.checks = 0
        self.steps_fire = 0
        chunk_time = self.h * spec.integration.check_interval
        self.snapshot_every = (
            max(1, round(spec.snapshot_interval / chunk_time)) if spec.snapshot_interval else 0
        )
        self.snapshots: list[tuple[float, np.ndarray, np.ndarray]] = []  # (t, positions, v)
        # Everything below is what a checkpoint must hold to resume bit for bit (checkpoint.py).
        self.phase = "growth"  # growth -> damped -> fire (by relax.method) -> done
        self.relax_start: int | None = None  # step at which damped relaxation began
        r = spec.relax
        self.watch = UnjammedWatch(
            r.unjammed_min_time, r.unjammed_ratio, r.unjammed_ke, r.unjammed_window
        )
        self.fire_state: np.ndarray | None = None  # [dt, alpha, n_positive] once FIRE started
        self.growth_positions: np.ndarray | None = None
        self.growth_velocities: np.ndarray | None = None
        self.steps_growth: int | None = None  # set for a start from elsewhere
        self.wall_before = 0.0  # seconds spent before the last resume
        self.checkpointer = None  # set by the runner: checkpoint.Checkpointer
        self.t_start = time.perf_counter()
        self.fire_chunk = 10_000  # FIRE iterations between checks for a checkpoint
        self.resumed_at: int | None = None  # step of the checkpoint this run resumed from

    # -- set-up -----------------------------------------------------------------------------
    def _make_state(self) -> State:
        spec = self.spec
        pos, diam = initial_configuration(spec)
        self.initial_positions, self.diameters = pos, diam
        s0 = self.scale(0)
        st = State.from_arrays(pos, diam, spec.box_length, skin=spec.integration.skin, s=s0)
        st.compute_forces(s0, spec.k_n, spec.eta_n)
        return st

    def _start_state(self) -> State:
        """The state handed over by a shared growth path: growth is over (step = n_growth)."""
        spec = self.spec
        start = self.start() if callable(self.start) else self.start
        self.diameters = final_diameters(spec)
        self.initial_positions = start.initial_positions
        self.steps_growth = start.growth_steps
        st = State.from_arrays(
            start.positions,
            self.diameters,
            spec.box_length,
            start.velocities,
            spec.integration.skin,
        )
        st.compute_forces(1.0, spec.k_n, spec.eta_n)
        self.step = self.n_growth
        self.growth_positions, self.growth_velocities = st.positions(), st.velocities()
        self.phase = "fire" if spec.relax.method == "fire" else "damped"
        return st

    def scale(self, step: int) -> float:
        s = self.spec
        return integrate.growth_scale(
            step, self.n_growth, s.growth_rate, s.initial_fraction, self.h
        )

    # -- stepping ---------------------------------------------------------------------------
    def _md(self, st: State, n_steps: int) -> dict:
        spec = self.spec
        status, done = st.advance(
            n_steps,
            self.h,
            spec.k_n,
            spec.eta_n,
            spec.integration.skin,
            self.step,
            self.n_growth,
            spec.growth_rate,
            spec.initial_fraction,
        )
        self.step += done
        s = self.scale(self.step)
        t = self.step * self.h
        if status != integrate.STATUS_OK or not integrate.all_finite(st.P[:4]):
            raise SimulationFailure(
                "nonfinite",
                f"non-finite or runaway positions or velocities at t = {t:.6g} t_u "
                f"(step {self.step}): the integration blew up; lower dt_fraction",
            )
        m = st.stats(s, spec.k_n)
        self._check_overlap(m, s, t)
        self.checks += 1
        if self.checks % self.series_every == 0:
            self._sample(t, s, st.L, m)
        if self.snapshot_every and self.checks % self.snapshot_every == 0:
            self.snapshots.append((t, st.positions(), st.velocities()))
        return m

    def _check_overlap(self, m: dict, s: float, t: float) -> None:
        """Runaway overlap is the symptom of too large an h. A `random` start overlaps by up to a
        diameter and stays violent while it grows, so there the check starts with relaxation
        (non-finite values are still caught at once)."""
        armed = self.spec.init == "rsa" or self.step >= self.n_growth
        limit = self.spec.integration.max_overlap_fraction * s / self.spec.rho
        if armed and m["max_overlap"] > limit:
            raise SimulationFailure(
                "overlap",
                f"max overlap {m['max_overlap']:.4g} l_u > {limit:.4g} "
                f"(max_overlap_fraction x sigma_S) at t = {t:.6g} t_u (step {self.step}): "
                "the time step is too large for this packing; lower dt_fraction",
            )

    def _sample(self, t: float, s: float, L: float, m: dict) -> None:
        phi = self.spec.phi * s * s
        for key, val in (
            ("time", t),
            ("kinetic_energy", m["kinetic_energy"]),
            ("elastic_energy", m["elastic_energy"]),
            ("phi", phi),
            ("pressure", m["pressure"]),
            ("contacts", m["contacts"]),
        ):
            self.series[key].append(val)

    def _report(self, phase: str, fraction: float, st: State) -> None:
        """Between chunks: progress, and a checkpoint when one is due (may raise Interrupted)."""
        if self.progress is not None:
            self.progress(phase, fraction)
        if self.checkpointer is not None:
            self.checkpointer.at_chunk_end(self, st)

    # -- phases -----------------------------------------------------------------------------
    def _grow(self, st: State) -> None:
        every = self.spec.integration.check_interval
        while self.step < self.n_growth:
            self._md(st, min(every, self.n_growth - self.step))
            if self.step < self.n_growth:
                self._report("growth", self.step / self.n_growth, st)

    def _relax_damped(self, st: State, max_steps: int, stop_on_ke: bool) -> tuple[str, dict]:
        """Damped MD after growth. Returns (stop reason, last measures)."""
        r = self.spec.relax
        every = self.spec.integration.check_interval
        if self.relax_start is None:
            self.relax_start = self.step
        start = self.relax_start
        m: dict = {}
        while self.step - start < max_steps:
            m = self._md(st, min(every, max_steps - (self.step - start)))
            t_relax = (self.step - start) * self.h
            if r.early_stop_unjammed:
                if m["elastic_energy"] / self.spec.k_n < r.unjammed_energy:
                    return UNJAMMED, m
                if self.watch.unjammed(t_relax, m["elastic_energy"], m["kinetic_energy"]):
                    return UNJAMMED, m
            if stop_on_ke:
                k = m["kinetic_energy"]
                if r.ke_measure == "network" and m["contacts"] >= st.n:
                    k = m["kinetic_energy_network"]  # free rattlers never lose their energy
                if k < r.ke_threshold or k < r.ke_relative * m["elastic_energy"]:
                    return KE_THRESHOLD, m
            if self.step - start < max_steps:
                self._report("relax", (self.step - start) / max_steps, st)
        if not m:  # resumed exactly at the end of the phase
            m = st.stats(1.0, self.spec.k_n)
        return MAX_TIME, m

    def _relax_fire(self, st: State) -> tuple[str, dict]:
        r, spec = self.spec.relax, self.spec
        if self.fire_state is not None:  # resumed: list and reference separations from x, xb
            dx0, dy0 = st.reference_separations()
        else:
            st.P[VX] = 0.0
            st.P[VY] = 0.0
            dx0, dy0 = self._fire_prepare(st)
            self.fire_state = np.array([self.h, fire.ALPHA_START, 0.0])
        fire_state = self.fire_state
        chunk = self.fire_chunk
        status = fire.FIRE_RUNNING
        fmax = mean_f = 0.0
        while self.steps_fire < r.fire_max_steps:
            n = min(chunk, r.fire_max_steps - self.steps_fire)
            (status, done, energy, mean_f, fmax, contacts, st.pairs, st.shift, dx0, dy0) = (
                fire.fire_steps(
                    *st.kernel_arrays(),
                    dx0,
                    dy0,
                    st.L,
                    spec.k_n,
                    spec.integration.skin,
                    fire_state,
                    r.fire_dt_max * self.h,
                    n,
                    r.force_tolerance,
                    r.unjammed_energy,
                    st.rebuilds,
                )
            )
            self.steps_fire += done
            if status != fire.FIRE_RUNNING:
                break
            self._report("fire", self.steps_fire / r.fire_max_steps, st)
        fire.fold_displacements(st.x, st.y, st.P)
        st.P[VX] = 0.0  # FIRE's velocities are fictitious: the minimum is a static state
        st.P[VY] = 0.0
        if status == fire.FIRE_NONFINITE:
            raise SimulationFailure("nonfinite", f"FIRE diverged after {self.steps_fire} steps")
        m = st.stats(1.0, spec.k_n)
        m["fire_max_force"] = fmax  # in FIRE's reference + displacement coordinates
        m["fire_mean_contact_force"] = mean_f
        # the same residual from the stored positions, which carry eps * L of round-off
        st.compute_forces(1.0, spec.k_n, 0.0)
        f_res = float(np.sqrt(np.max(st.P[FX] ** 2 + st.P[FY] ** 2)))
        m["residual_force"] = f_res / mean_f if mean_f > 0 else 0.0  # no contacts: no force
        reason = {fire.FIRE_CONVERGED: FORCE_TOLERANCE, fire.FIRE_UNJAMMED: UNJAMMED}.get(
            status, FIRE_MAX_STEPS
        )
        return reason, m

    def _fire_prepare(self, st: State) -> tuple[np.ndarray, np.ndarray]:
        st.pairs, st.shift, dx0, dy0 = fire.fire_prepare(
            *st.kernel_arrays(), st.L, self.spec.integration.skin
        )
        st.s_build[0] = 1.0
        return dx0, dy0

    def _relax(self, st: State) -> tuple[str, dict]:
        r = self.spec.relax
        if self.phase == "damped":
            if r.method == "damped":
                return self._relax_damped(st, self.spec.max_relax_steps, stop_on_ke=True)
            steps = min(int(round(r.damped_time / self.h)), self.spec.max_relax_steps)
            reason, m = self._relax_damped(st, steps, stop_on_ke=False)
            if reason == UNJAMMED:
                return reason, m
            self.phase = "fire"
        return self._relax_fire(st)

    def run(self) -> SceneResult:
        spec = self.spec
        self.t_start = time.perf_counter()
        status, reason, message = "complete", "", ""
        st = None
        final: dict = {}
        try:
            resumed = self.checkpointer.resume(self) if self.checkpointer is not None else None
            st = resumed or (self._start_state() if self.start is not None else self._make_state())
            if self.phase == "growth":
                self._grow(st)
                self.growth_positions, self.growth_velocities = st.positions(), st.velocities()
                self.phase = "fire" if spec.relax.method == "fire" else "damped"
            reason, final = self._relax(st)
        except SimulationFailure as err:
            status, reason, message = "failed", f"failed:{err.reason}", str(err)
        except Interrupted:
            raise  # the checkpoint is on disk; the runner reports it
        except Exception as err:  # a bug or an unforeseen input must not stop a campaign
            status, reason = "failed", "failed:internal"
            message = f"{type(err).__name__}: {err}\n{traceback.format_exc()}"
        n = spec.n_particles
        nan2 = np.full((n, 2), np.nan)
        ok_state = st is not None and status == "complete"
        return SceneResult(
            spec=spec,
            status=status,
            stop_reason=reason,
            message=message,
            box_length=spec.box_length,
            h=self.h,
            initial_positions=getattr(self, "initial_positions", nan2),
            diameters=getattr(self, "diameters", np.full(n, np.nan)),
            growth_positions=nan2 if self.growth_positions is None else self.growth_positions,
            growth_velocities=nan2 if self.growth_velocities is None else self.growth_velocities,
            final_positions=st.positions() if ok_state else nan2,
            final_velocities=st.velocities() if ok_state else nan2,
            series={k: np.asarray(v) for k, v in self.series.items()},
            steps_growth=(
                min(self.step, self.n_growth) if self.steps_growth is None else self.steps_growth
            ),
            steps_relax=max(0, self.step - self.n_growth),
            steps_fire=self.steps_fire,
            relax_time=max(0, self.step - self.n_growth) * self.h,
            rebuilds=int(st.rebuilds[0]) if st is not None else 0,
            wall_seconds=self.wall_before + time.perf_counter() - self.t_start,
            final=final,
            snapshots=self.snapshots,
            contact_times=spec.contact_times(),
            restitutions=spec.restitutions(),
        )


def final_phi(result: SceneResult) -> float:
    """Area fraction of the final diameters in the box: pi sum (d/2)^2 / L^2."""
    return float(math.pi * np.sum((0.5 * result.diameters) ** 2) / result.box_length**2)
