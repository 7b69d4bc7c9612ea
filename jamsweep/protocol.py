"""One scene: a resolved RunSpec -> initial state -> growth -> relaxation -> final static state.

This is the one stateful driver around the kernels (jamsweep.kernel). It converts the spec to
arrays at one boundary, runs the phases in chunks of `integration.check_interval` steps, checks
for numerical failure and the stop criteria between chunks (read-only: checks never change the
trajectory), samples the time series, and returns a SceneResult with everything in particle-id
order. PHYSICS.md sections 3-5 define the protocol; docs/protocol.md explains the stop rules.
"""

from __future__ import annotations

import math
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from jamsweep.grid import RunSpec
from jamsweep.kernel import contact, fire, initial, integrate, neighbors
from jamsweep.kernel.integrate import FX, FY, INV_MASS, MASS, VX, VY

# stop reasons recorded with every run
KE_THRESHOLD = "ke_threshold"
FORCE_TOLERANCE = "force_tolerance"
UNJAMMED = "unjammed"
MAX_TIME = "max_time"
FIRE_MAX_STEPS = "fire_max_steps"


class UnjammedWatch:
    """Rule 2 of the unjammed early stop for damped relaxation (docs/protocol.md).

    A jammed packing keeps a static elastic energy U_p while K_p decays to zero, so U_p / K_p
    grows without bound; a cooling gas or dense liquid has U_p <~ K_p. Near phi_c the static U_p
    can be small (~2e-6 at delta_phi = 5e-5) while the packing still vibrates, so the verdict is
    given only once K_p is far below that (`unjammed_ke`), after `unjammed_min_time`, and when
    U_p <= ratio * K_p has held for a whole `unjammed_window` of time."""

    def __init__(self, min_time: float, ratio: float, ke_ceiling: float, window: float):
        self.min_time, self.ratio, self.ke_ceiling, self.window = (
            min_time,
            ratio,
            ke_ceiling,
            window,
        )
        self.since: float | None = None

    def unjammed(self, t_relax: float, elastic: float, kinetic: float) -> bool:
        gas_like = (
            t_relax >= self.min_time
            and kinetic <= self.ke_ceiling
            and elastic <= self.ratio * kinetic
        )
        if not gas_like:
            self.since = None
            return False
        if self.since is None:
            self.since = t_relax
        return t_relax - self.since >= self.window


class Interrupted(Exception):
    """A run asked to stop (signal or wall-time budget) after writing its checkpoint."""


class SimulationFailure(RuntimeError):
    """Numerical failure (non-finite values, runaway overlap): the run stops with this reason."""

    def __init__(self, reason: str, detail: str):
        super().__init__(f"{reason}: {detail}")
        self.reason = reason
        self.detail = detail

    def __reduce__(self):
        # a worker's failure must reach the parent intact (loky pickles it; the default
        # reduction would call __init__ with the one formatted message)
        return type(self), (self.reason, self.detail)


@dataclass
class State:
    """Arrays of a running scene (kernel layout: sorted by cell, see kernel.integrate)."""

    x: np.ndarray
    y: np.ndarray
    R: np.ndarray  # final radii, l_u
    P: np.ndarray  # (NROWS, N) velocities, forces, masses, ...
    ids: np.ndarray  # particle id of each slot
    L: float
    xb: np.ndarray = field(init=False)
    yb: np.ndarray = field(init=False)
    nb_start: np.ndarray = field(init=False)  # Verlet list (kernel.neighbors)
    pairs: np.ndarray = field(init=False)
    shift: np.ndarray = field(init=False)
    s_build: np.ndarray = field(init=False)
    rebuilds: np.ndarray = field(init=False)
    n_contacts: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        n = self.x.shape[0]
        self.xb = np.empty(n)
        self.yb = np.empty(n)
        self.nb_start = np.zeros(n + 1, np.int64)
        self.pairs = np.empty((2, 4 * n), np.uint32)
        self.shift = np.empty((2, 4 * n), np.int8)
        self.s_build = np.zeros(1)
        self.rebuilds = np.zeros(1, np.int64)
        self.n_contacts = np.zeros(n, np.int64)

    @classmethod
    def from_arrays(
        cls,
        positions: np.ndarray,
        diameters: np.ndarray,
        L: float,
        velocities: np.ndarray | None = None,
        skin: float = 0.2,
        s: float = 1.0,
    ) -> State:
        """A state at growth scale s from (N, 2) positions, (N,) final diameters, (N, 2)
        velocities (default 0); masses m_i = sigma_i^2. The list is built; forces are not."""
        n = len(diameters)
        P = integrate.new_particle_array(n)
        P[MASS] = np.asarray(diameters, float) ** 2
        P[INV_MASS] = 1.0 / P[MASS]
        if velocities is not None:
            P[VX], P[VY] = velocities[:, 0], velocities[:, 1]
        st = cls(
            x=np.array(positions[:, 0], float),
            y=np.array(positions[:, 1], float),
            R=0.5 * np.asarray(diameters, float),
            P=P,
            ids=np.arange(n, dtype=np.int64),
            L=float(L),
        )
        st.rebuild(s, skin)
        return st

    @property
    def n(self) -> int:
        return self.x.shape[0]

    def compute_forces(self, s: float, k_n: float, eta_n: float) -> None:
        """Eq. 1 forces of the current state (dashpot sees the current velocities)."""
        self.P[FX] = 0.0
        self.P[FY] = 0.0
        contact.pair_forces(
            self.x,
            self.y,
            self.P[VX],
            self.P[VY],
            self.R,
            s,
            self.L,
            k_n,
            eta_n,
            self.nb_start,
            self.pairs,
            self.shift,
            self.P[FX],
            self.P[FY],
        )

    def advance(
        self,
        n_steps: int,
        h: float,
        k_n: float,
        eta_n: float,
        skin: float = 0.2,
        step0: int = 0,
        n_growth: int = 0,
        growth_rate: float = 0.04,
        initial_fraction: float = 1.0,
    ) -> tuple[int, int]:
        """md_steps on this state (fixed diameters unless n_growth > 0).

        Returns (status, steps done); see kernel.integrate.md_steps."""
        status, done, self.pairs, self.shift = integrate.md_steps(
            *self.kernel_arrays(),
            self.s_build,
            self.L,
            k_n,
            eta_n,
            h,
            skin,
            step0,
            n_steps,
            n_growth,
            growth_rate,
            initial_fraction,
            self.rebuilds,
        )
        return status, done

    def kernel_arrays(self) -> tuple:
        """The arrays every stepping kernel takes first, in its order (kernel.integrate)."""
        return (
            self.x,
            self.y,
            self.R,
            self.P,
            self.ids,
            self.xb,
            self.yb,
            self.nb_start,
            self.pairs,
            self.shift,
        )

    def reference_separations(self) -> tuple[np.ndarray, np.ndarray]:
        """FIRE's per-pair reference separations of the current list and positions."""
        dx0 = np.empty(self.pairs.shape[1])
        dy0 = np.empty(self.pairs.shape[1])
        contact.reference_separations(
            self.x, self.y, self.L, self.nb_start, self.pairs, self.shift, dx0, dy0
        )
        return dx0, dy0

    def restore_list(self, skin: float) -> None:
        """Rebuild the Verlet list from the stored build positions xb, yb (a checkpoint)."""
        self.pairs, self.shift = neighbors.build_list(
            self.xb,
            self.yb,
            self.R,
            self.L,
            float(self.s_build[0]),
            skin,
            self.nb_start,
            self.pairs,
            self.shift,
        )

    def forces_by_id(self) -> np.ndarray:
        return np.stack([self.by_id(self.P[FX]), self.by_id(self.P[FY])], axis=1)

    def rebuild(self, s: float, skin: float) -> None:
        self.pairs, self.shift = neighbors.rebuild(
            self.x,
            self.y,
            self.L,
            self.R,
            s,
            skin,
            self.xb,
            self.yb,
            self.P,
            self.ids,
            self.nb_start,
            self.pairs,
            self.shift,
        )
        self.s_build[0] = s
        self.rebuilds[0] += 1

    def stats(self, s: float, k_n: float) -> dict:
        n_overlaps, energy, dmax, virial = contact.contact_stats(
            self.x,
            self.y,
            self.R,
            s,
            self.L,
            k_n,
            self.nb_start,
            self.pairs,
            self.shift,
            self.n_contacts,
        )
        k_all, k_net = integrate.kinetic_energy(self.P, s, self.n_contacts)
        n = self.n
        return dict(
            contacts=n_overlaps,
            elastic_energy=energy / n,
            max_overlap=dmax,
            pressure=virial / (2.0 * self.L**2),
            kinetic_energy=k_all / n,
            kinetic_energy_network=k_net / n,
        )

    def by_id(self, a: np.ndarray) -> np.ndarray:
        out = np.empty_like(a)
        out[self.ids] = a
        return out

    def positions(self) -> np.ndarray:
        """(N, 2) positions wrapped into [0, L), in particle-id order."""
        pos = np.mod(np.stack([self.by_id(self.x), self.by_id(self.y)], axis=1), self.L)
        return np.where(pos >= self.L, 0.0, pos)  # np.mod(-tiny, L) rounds to L

    def velocities(self) -> np.ndarray:
        return np.stack([self.by_id(self.P[VX]), self.by_id(self.P[VY])], axis=1)


@dataclass
class SceneResult:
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


@dataclass(frozen=True)
class Start:
    """The state at the end of a growth done elsewhere (a shared-growth branch, jamsweep.shared),
    in the run's own units; `growth_steps` is how many growth steps it took."""

    initial_positions: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    growth_steps: int


def final_diameters(spec: RunSpec) -> np.ndarray:
    """sigma_i(t_0): the first N/2 ids are large (1), the rest small (1/rho)."""
    return np.where(np.arange(spec.n_particles) < spec.n_particles // 2, 1.0, 1.0 / spec.rho)


def initial_configuration(spec: RunSpec) -> tuple[np.ndarray, np.ndarray]:
    """Initial positions (N, 2) and final diameters (N,) of a spec, from its sample's seed.

    Types: the first N/2 ids are large (sigma = 1), the rest small (sigma = 1/rho). Positions are
    drawn in units of L so that one sample gives the same random numbers at every target phi."""
    n, L = spec.n_particles, spec.box_length
    diam = final_diameters(spec)
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(spec.sample_entropy)))
    if spec.init == "random":
        return rng.random((n, 2)) * L, diam
    order = rng.permutation(n)  # insertion order mixes the two species
    r0 = 0.5 * diam[order] * spec.initial_fraction
    x, y = np.empty(n), np.empty(n)
    nc, count, members = initial.rsa_cells(L, 2 * r0.max(), 2 * r0.min())
    placed, tries = 0, 0
    while placed < n:
        batch = rng.random((2, max(4 * n, 4096))) * L
        placed, used = initial.rsa_place(
            x, y, r0, placed, batch[0], batch[1], L, nc, count, members
        )
        tries += used
        if tries > 1000 * n:
            raise SimulationFailure(
                "init",
                f"RSA could not place {n} disks at phi(0) = "
                f"{spec.phi * spec.initial_fraction**2:.3f}",
            )
    pos = np.empty((n, 2))
    pos[order, 0], pos[order, 1] = x, y
    return pos, diam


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
        shared-growth spec without one grows its own path to the branch point
        (runner.execute_task shares one path between the runs of a sample)."""
        if start is None and spec.shared_phi_end is not None:
            from jamsweep.shared import lazy_start

            start = lazy_start(spec, {})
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


def run_scene(spec: RunSpec, progress: Callable[[str, float], None] | None = None) -> SceneResult:
    """Run one scene end to end (the entry point for the tests and the benchmarks)."""
    return Scene(spec, progress).run()


def final_phi(result: SceneResult) -> float:
    """Area fraction of the final diameters in the box: pi sum (d/2)^2 / L^2."""
    return float(math.pi * np.sum((0.5 * result.diameters) ** 2) / result.box_length**2)
