"""The arrays of a running scene (State) and a state handed over from a growth done elsewhere
(Start). State wraps the kernels (jamsweep.sim.kernel) over its arrays; it holds no protocol."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from jamsweep.sim.kernel import contact, fire, integrate, neighbors
from jamsweep.sim.kernel.integrate import FX, FY, INV_MASS, MASS, VX, VY
from jamsweep.sim.kernel.records import (
    FireNumerics,
    FireOutcome,
    FireReference,
    FireState,
    MDNumerics,
    Particles,
    Verlet,
)
from jamsweep.sim.result import Measures


@dataclass
class State:
    """Arrays of a running scene (kernel layout: sorted by cell, see kernel.integrate): the
    kernels' Particles and Verlet records, with their arrays as attributes."""

    particles: Particles
    verlet: Verlet
    n_contacts: np.ndarray = field(init=False)  # per slot, filled by `stats`

    def __post_init__(self) -> None:
        self.n_contacts = np.zeros(self.particles.x.shape[0], np.int64)

    @classmethod
    def of(cls, x, y, R, P, ids, L: float) -> State:
        """A state of these arrays, with room for a list (built by `rebuild`/`restore_list`)."""
        n = x.shape[0]
        particles = Particles(x, y, R, P, ids, np.empty(n), np.empty(n), float(L))
        verlet = Verlet(
            np.zeros(n + 1, np.int64),
            np.empty((2, 4 * n), np.uint32),
            np.empty((2, 4 * n), np.int8),
            np.zeros(1),
            np.zeros(1, np.int64),
        )
        return cls(particles, verlet)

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
        st = cls.of(
            x=np.array(positions[:, 0], float),
            y=np.array(positions[:, 1], float),
            R=0.5 * np.asarray(diameters, float),
            P=P,
            ids=np.arange(n, dtype=np.int64),
            L=L,
        )
        st.rebuild(s, skin)
        return st

    # the records' arrays, read-only as attributes (a rebuild replaces `verlet`)
    x = property(lambda self: self.particles.x)
    y = property(lambda self: self.particles.y)
    R = property(lambda self: self.particles.R)
    P = property(lambda self: self.particles.P)
    ids = property(lambda self: self.particles.ids)
    xb = property(lambda self: self.particles.xb)
    yb = property(lambda self: self.particles.yb)
    L = property(lambda self: self.particles.L)
    nb_start = property(lambda self: self.verlet.nb_start)
    pairs = property(lambda self: self.verlet.pairs)
    shift = property(lambda self: self.verlet.shift)
    s_build = property(lambda self: self.verlet.s_build)
    rebuilds = property(lambda self: self.verlet.rebuilds)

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

    def advance(self, numerics: MDNumerics, n_steps: int, step0: int = 0) -> tuple[int, int]:
        """md_steps on this state. Returns (status, steps done); see kernel.integrate.md_steps."""
        status, done, self.verlet = integrate.md_steps(
            self.particles, self.verlet, numerics, step0, n_steps
        )
        return status, done

    def fire(
        self, numerics: FireNumerics, state: FireState, reference: FireReference, n_steps: int
    ) -> tuple[FireOutcome, FireReference]:
        """fire_steps on this state. Returns (outcome, the reference separations now)."""
        outcome, self.verlet, reference = fire.fire_steps(
            self.particles, self.verlet, reference, numerics, state, n_steps
        )
        return outcome, reference

    def fire_prepare(self, skin: float) -> FireReference:
        """Fold FIRE's displacements into x, rebuild the list at s = 1; its reference."""
        self.verlet, reference = fire.fire_prepare(self.particles, self.verlet, skin)
        return reference

    def fold_displacements(self) -> None:
        fire.fold_displacements(self.x, self.y, self.P)

    def reference_separations(self) -> FireReference:
        """FIRE's per-pair reference separations of the current list and positions."""
        dx0 = np.empty(self.pairs.shape[1])
        dy0 = np.empty(self.pairs.shape[1])
        contact.reference_separations(
            self.x, self.y, self.L, self.nb_start, self.pairs, self.shift, dx0, dy0
        )
        return FireReference(dx0, dy0)

    def restore_list(self, skin: float) -> None:
        """Rebuild the Verlet list from the stored build positions xb, yb (a checkpoint)."""
        pairs, shift = neighbors.build_list(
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
        self.verlet = self.verlet._replace(pairs=pairs, shift=shift)

    def forces_by_id(self) -> np.ndarray:
        return np.stack([self.by_id(self.P[FX]), self.by_id(self.P[FY])], axis=1)

    def rebuild(self, s: float, skin: float) -> None:
        pairs, shift = neighbors.rebuild(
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
        self.verlet = self.verlet._replace(pairs=pairs, shift=shift)
        self.s_build[0] = s
        self.rebuilds[0] += 1

    def stats(self, s: float, k_n: float) -> Measures:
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
        return Measures(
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


@dataclass(frozen=True)
class Start:
    """The state at the end of a growth done elsewhere (a shared-growth branch, sim.shared), in
    the run's own units; `growth_steps` is how many growth steps it took."""

    initial_positions: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    growth_steps: int
