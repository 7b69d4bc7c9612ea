"""One scene: a resolved RunSpec -> initial state -> growth -> relaxation -> final static state.

This is the one stateful driver around the kernels (jamsweep.sim.kernel). It converts the spec to
arrays at one boundary, runs the phases in chunks of `integration.check_interval` steps, checks
for numerical failure and the stop criteria between chunks (read-only: checks never change the
trajectory), samples the time series, and returns a SceneResult with everything in particle-id
order. docs/physics.md sections 3-5 define the protocol; docs/protocol.md explains the stop rules.
"""

from __future__ import annotations

import dataclasses
import time
import traceback
from collections.abc import Callable

import numpy as np

from jamsweep.sim import quasistatic as qs
from jamsweep.sim.errors import Interrupted, SimulationFailure
from jamsweep.sim.finish import verified_minimum
from jamsweep.sim.kernel import fire, integrate
from jamsweep.sim.kernel.integrate import FX, FY, VX, VY
from jamsweep.sim.kernel.records import FireNumerics, FireState, MDNumerics
from jamsweep.sim.newton import stored_force_ratio
from jamsweep.sim.placement import final_diameters, initial_configuration
from jamsweep.sim.progress import SceneProgress
from jamsweep.sim.result import Measures, SceneResult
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
        self.on_progress = progress
        self.h = spec.h
        self.n_growth = spec.n_growth_steps
        self.md_numerics = MDNumerics.of(
            spec.k_n,
            spec.eta_n,
            self.h,
            spec.integration.skin,
            self.n_growth,
            spec.growth_rate,
            spec.initial_fraction,
        )
        self.fire_numerics = FireNumerics.of(
            spec.k_n,
            spec.integration.skin,
            spec.relax.fire_dt_max * self.h,
            spec.relax.force_tolerance,
            spec.relax.unjammed_energy,
        )
        self.series_every = max(
            1, round(spec.series_interval / self.h / spec.integration.check_interval)
        )
        chunk_time = self.h * spec.integration.check_interval
        self.snapshot_every = (
            max(1, round(spec.snapshot_interval / chunk_time)) if spec.snapshot_interval else 0
        )
        r = spec.relax
        self.watch = UnjammedWatch(
            r.unjammed_min_time, r.unjammed_ratio, r.unjammed_ke, r.unjammed_window
        )
        # everything a checkpoint must hold to resume bit for bit, besides the State arrays
        self.progress = SceneProgress()
        self.checkpointer = None  # set by the runner: checkpoint.Checkpointer
        self.t_start = time.perf_counter()
        self.fire_chunk = 10_000  # FIRE iterations between checks for a checkpoint
        self.resumed_at: int | None = None  # step of the checkpoint this run resumed from
        self.finished: qs.Minimum | None = None  # after a Newton finish: the final state

    @property
    def step(self) -> int:
        return self.progress.step

    def resume(self) -> State | None:
        """The checkpoint's State, its progress now this scene's; None if there is none."""
        if self.checkpointer is None:
            return None
        resumed = self.checkpointer.resume(self.spec)
        if resumed is None:
            return None
        self.progress, st = resumed
        self.resumed_at = self.progress.step
        return st

    # -- set-up -----------------------------------------------------------------------------
    def _make_state(self) -> State:
        spec, p = self.spec, self.progress
        p.initial_positions, p.diameters = initial_configuration(spec)
        s0 = self.scale(0)
        st = State.from_arrays(
            p.initial_positions, p.diameters, spec.box_length, skin=spec.integration.skin, s=s0
        )
        st.compute_forces(s0, spec.k_n, spec.eta_n)
        return st

    def _start_state(self) -> State:
        """The state handed over by a shared growth path: growth is over (step = n_growth)."""
        spec, p = self.spec, self.progress
        start = self.start() if callable(self.start) else self.start
        p.diameters = final_diameters(spec)
        p.initial_positions = start.initial_positions
        p.growth.steps = start.growth_steps  # the path's, even if the state below fails
        st = State.from_arrays(
            start.positions,
            p.diameters,
            spec.box_length,
            start.velocities,
            spec.integration.skin,
        )
        st.compute_forces(1.0, spec.k_n, spec.eta_n)
        p.step = self.n_growth
        self._end_growth(st)
        return st

    def _end_growth(self, st: State) -> None:
        g = self.progress.growth
        g.end_positions, g.end_velocities = st.positions(), st.velocities()
        self.progress.phase = "fire" if self.spec.relax.method == "fire" else "damped"

    def scale(self, step: int) -> float:
        s = self.spec
        return integrate.growth_scale(
            step, self.n_growth, s.growth_rate, s.initial_fraction, self.h
        )

    # -- stepping ---------------------------------------------------------------------------
    def _md(self, st: State, n_steps: int) -> Measures:
        p = self.progress
        status, done = st.advance(self.md_numerics, n_steps, p.step)
        p.step += done
        s = self.scale(p.step)
        t = p.step * self.h
        if status != integrate.STATUS_OK or not integrate.all_finite(st.P[:4]):
            raise SimulationFailure(
                "nonfinite",
                f"non-finite or runaway positions or velocities at t = {t:.6g} t_u "
                f"(step {p.step}): the integration blew up; lower dt_fraction",
            )
        m = st.stats(s, self.spec.k_n)
        self._check_overlap(m, s, t)
        p.checks += 1
        if p.checks % self.series_every == 0:
            p.series.append(t, self.spec.phi * s * s, m)
        if self.snapshot_every and p.checks % self.snapshot_every == 0:
            p.snapshots.append(t, st.positions(), st.velocities())
        return m

    def _check_overlap(self, m: Measures, s: float, t: float) -> None:
        """Runaway overlap is the symptom of too large an h. A `random` start overlaps by up to a
        diameter and stays violent while it grows, so there the check starts with relaxation
        (non-finite values are still caught at once)."""
        armed = self.spec.init == "rsa" or self.step >= self.n_growth
        limit = self.spec.integration.max_overlap_fraction * s / self.spec.rho
        if armed and m.max_overlap > limit:
            raise SimulationFailure(
                "overlap",
                f"max overlap {m.max_overlap:.4g} l_u > {limit:.4g} "
                f"(max_overlap_fraction x sigma_S) at t = {t:.6g} t_u (step {self.step}): "
                "the time step is too large for this packing; lower dt_fraction",
            )

    def wall_seconds(self) -> float:
        """Seconds spent in this run so far, across resumes."""
        return self.progress.wall_before + time.perf_counter() - self.t_start

    def _report(self, phase: str, fraction: float, st: State) -> None:
        """Between chunks: progress, and a checkpoint when one is due (may raise Interrupted)."""
        if self.on_progress is not None:
            self.on_progress(phase, fraction)
        if self.checkpointer is not None:
            self.checkpointer.at_chunk_end(self.spec, self.progress, st, self.wall_seconds)

    # -- phases -----------------------------------------------------------------------------
    def _grow(self, st: State) -> None:
        every = self.spec.integration.check_interval
        while self.step < self.n_growth:
            self._md(st, min(every, self.n_growth - self.step))
            if self.step < self.n_growth:
                self._report("growth", self.step / self.n_growth, st)

    def _relax_damped(self, st: State, max_steps: int, stop_on_ke: bool) -> tuple[str, Measures]:
        """Damped MD after growth. Returns (stop reason, last measures)."""
        r = self.spec.relax
        every = self.spec.integration.check_interval
        d = self.progress.damped
        if d.start is None:
            d.start = self.step
        start = d.start
        m: Measures | None = None
        while self.step - start < max_steps:
            m = self._md(st, min(every, max_steps - (self.step - start)))
            t_relax = (self.step - start) * self.h
            if r.early_stop_unjammed:
                if m.elastic_energy / self.spec.k_n < r.unjammed_energy:
                    return UNJAMMED, m
                unjammed, d.unjammed_since = self.watch.verdict(
                    d.unjammed_since, t_relax, m.elastic_energy, m.kinetic_energy
                )
                if unjammed:
                    return UNJAMMED, m
            if stop_on_ke:
                k = m.kinetic_energy
                if r.ke_measure == "network" and m.contacts >= st.n:
                    k = m.kinetic_energy_network  # free rattlers never lose their energy
                if k < r.ke_threshold or k < r.ke_relative * m.elastic_energy:
                    return KE_THRESHOLD, m
            if self.step - start < max_steps:
                self._report("relax", (self.step - start) / max_steps, st)
        if m is None:  # resumed exactly at the end of the phase
            m = st.stats(1.0, self.spec.k_n)
        return MAX_TIME, m

    def _relax_fire(self, st: State) -> tuple[str, Measures]:
        r, spec, f = self.spec.relax, self.spec, self.progress.fire
        if f.state is not None:  # resumed: list and reference separations from x, xb
            reference = st.reference_separations()
        else:
            st.P[VX] = 0.0
            st.P[VY] = 0.0
            reference = st.fire_prepare(spec.integration.skin)
            f.state = FireState.of(self.h, fire.ALPHA_START)
        status = fire.FIRE_RUNNING
        fmax = mean_f = 0.0
        while f.steps < r.fire_max_steps:
            n = min(self.fire_chunk, r.fire_max_steps - f.steps)
            out, reference = st.fire(self.fire_numerics, f.state, reference, n)
            f.state = out.state
            f.steps += out.steps
            status, fmax, mean_f = out.status, out.max_force, out.mean_contact_force
            if status != fire.FIRE_RUNNING:
                break
            self._report("fire", f.steps / r.fire_max_steps, st)
        st.fold_displacements()
        st.P[VX] = 0.0  # FIRE's velocities are fictitious: the minimum is a static state
        st.P[VY] = 0.0
        if status == fire.FIRE_NONFINITE:
            raise SimulationFailure("nonfinite", f"FIRE diverged after {f.steps} steps")
        m = st.stats(1.0, spec.k_n)
        # the same residual from the stored positions, which carry eps * L of round-off
        st.compute_forces(1.0, spec.k_n, 0.0)
        f_res = float(np.sqrt(np.max(st.P[FX] ** 2 + st.P[FY] ** 2)))
        m = dataclasses.replace(
            m,
            fire_max_force=fmax,  # in FIRE's reference + displacement coordinates
            fire_mean_contact_force=mean_f,
            residual_force=f_res / mean_f if mean_f > 0 else 0.0,  # no contacts: no force
        )
        reason = {fire.FIRE_CONVERGED: FORCE_TOLERANCE, fire.FIRE_UNJAMMED: UNJAMMED}.get(
            status, FIRE_MAX_STEPS
        )
        return reason, m

    def _relax(self, st: State) -> tuple[str, Measures]:
        r = self.spec.relax
        if self.progress.phase == "damped":
            if r.method == "damped":
                return self._relax_damped(st, self.spec.max_relax_steps, stop_on_ke=True)
            steps = min(int(round(r.damped_time / self.h)), self.spec.max_relax_steps)
            reason, m = self._relax_damped(st, steps, stop_on_ke=False)
            if reason == UNJAMMED:
                return reason, m
            self.progress.phase = "fire"
        reason, m = self._relax_fire(st)
        if r.finish == "newton" and reason in (FORCE_TOLERANCE, FIRE_MAX_STEPS):
            return self._newton_finish(st, reason, m)
        return reason, m

    def _newton_finish(self, st: State, reason: str, m: Measures) -> tuple[str, Measures]:
        """FIRE's end finished by Newton and verified a minimum (sim.finish); a saddle's escapes
        minimised by FIRE from rest with the run's own settings. The finished positions replace
        the state's (self.finished)."""
        r, spec = self.spec.relax, self.spec
        minimise = qs.Minimiser(
            k_n=spec.k_n,
            dt_max=r.fire_dt_max * self.h,
            tolerance=r.force_tolerance,
            energy_floor=r.unjammed_energy,
            max_steps=r.fire_max_steps,
            skin=spec.integration.skin,
        )
        fired = qs.Minimum(
            packing=qs.Packing(st.positions(), self.progress.diameters, spec.box_length),
            verdict=qs.JAMMED,
            stop=qs.FORCES if reason == FORCE_TOLERANCE else qs.CAP,
            steps=0,
            energy=m.elastic_energy,
            pressure=m.pressure,
            max_overlap=m.max_overlap,
            residual=m.residual_force,
            contacts=m.contacts,
        )
        v = verified_minimum(minimise, fired, r.finish_tolerance, r.max_escapes)
        if v.verified is None:  # FIRE's cap that Newton did not balance, or no network: as is
            return reason, m
        self.finished = v
        done, pos = v.verified, v.packing.positions
        return FORCE_TOLERANCE, dataclasses.replace(
            m,
            contacts=v.contacts,
            elastic_energy=v.energy,
            max_overlap=v.max_overlap,
            pressure=v.pressure,
            # from the stored positions, as after FIRE (Newton's own: newton_residual)
            residual_force=stored_force_ratio(pos, v.packing.diameters, v.packing.L, spec.k_n),
            newton_iterations=done.newton_iterations,
            escapes=done.escapes,
            newton_residual=done.residual,
            lowest_eigenvalue=done.lowest_eigenvalue,
        )

    def run(self) -> SceneResult:
        self.t_start = time.perf_counter()
        status, reason, message = "complete", "", ""
        st = None
        final: Measures | None = None
        try:
            st = self.resume() or (
                self._start_state() if self.start is not None else self._make_state()
            )
            if self.progress.phase == "growth":
                self._grow(st)
                self._end_growth(st)
            reason, final = self._relax(st)
        except SimulationFailure as err:
            status, reason, message = "failed", f"failed:{err.reason}", str(err)
        except Interrupted:
            raise  # the checkpoint is on disk; the runner reports it
        except Exception as err:  # a bug or an unforeseen input must not stop a campaign
            status, reason = "failed", "failed:internal"
            message = f"{type(err).__name__}: {err}\n{traceback.format_exc()}"
        return self._result(st, status, reason, message, final)

    def _final_positions(self, st: State) -> np.ndarray:
        return st.positions() if self.finished is None else self.finished.packing.positions

    def _result(self, st: State | None, status, reason, message, final) -> SceneResult:
        """The outcome; NaN arrays for what a failed run has not reached."""
        spec, p = self.spec, self.progress
        n = spec.n_particles
        nan2 = np.full((n, 2), np.nan)

        def or_nan(a: np.ndarray | None, empty: np.ndarray = nan2) -> np.ndarray:
            return empty if a is None else a

        ok = st is not None and status == "complete"
        growth_steps = min(p.step, self.n_growth) if p.growth.steps is None else p.growth.steps
        return SceneResult(
            spec=spec,
            status=status,
            stop_reason=reason,
            message=message,
            box_length=spec.box_length,
            h=self.h,
            initial_positions=or_nan(p.initial_positions),
            diameters=or_nan(p.diameters, np.full(n, np.nan)),
            growth_positions=or_nan(p.growth.end_positions),
            growth_velocities=or_nan(p.growth.end_velocities),
            final_positions=self._final_positions(st) if ok else nan2,
            final_velocities=st.velocities() if ok else nan2,
            series=p.series,
            steps_growth=growth_steps,
            steps_relax=max(0, p.step - self.n_growth),
            steps_fire=p.fire.steps + (self.finished.steps if self.finished else 0),
            relax_time=max(0, p.step - self.n_growth) * self.h,
            rebuilds=int(st.rebuilds[0]) if st is not None else 0,
            wall_seconds=self.wall_seconds(),
            final=final,
            snapshots=p.snapshots,
            contact_times=spec.contact_times(),
            restitutions=spec.restitutions(),
        )
