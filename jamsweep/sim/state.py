"""The arrays of a running scene (State) and a state handed over from a growth done elsewhere
(Start). State wraps the kernels (jamsweep.sim.kernel) over its arrays; it holds no protocol."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from jamsweep.sim.kernel import contact, integrate, neighbors
from jamsweep.sim.kernel.integrate import FX, FY, INV_MASS, MASS, VX, VY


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


@dataclass(frozen=True)
class Start:
    """The state at the end of a growth done elsewhere (a shared-growth branch, sim.shared), in
    the run's own units; `growth_steps` is how many growth steps it took."""

    initial_positions: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    growth_steps: int
