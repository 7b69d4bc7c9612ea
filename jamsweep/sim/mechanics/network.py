"""The load-bearing contact network of a static state, with the pair vectors linear response needs.

Box: a periodic rectangle (Lx, Ly) (campaigns have Lx = Ly = L; the exact lattice tests need a
rectangle). A contact is an overlapping pair, delta = r_i + r_j - |r_ij| > 0, with r_ij the
minimum-image vector from i to j; a pair overlapping through two images at once is refused (a box
smaller than twice the largest contact distance). Rattlers, particles with fewer than 3 contacts,
are removed iteratively as the observables do (observables.remove_rattlers), so the same
particles carry the load here and in z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from jamsweep.sim import observables


@dataclass(frozen=True)
class Network:
    """Contacts among the kept (non-rattler) particles, indexed 0 ... n-1 in kept order.

    i, j: contact ends; r: (m, 2) vectors from i to j; overlap: (m,) delta; k_n: spring constant;
    box: (Lx, Ly); kept: (N,) mask of the kept particles among all; masses: (n,) of the kept."""

    i: np.ndarray
    j: np.ndarray
    r: np.ndarray
    overlap: np.ndarray
    k_n: float
    box: np.ndarray
    kept: np.ndarray
    masses: np.ndarray

    @property
    def n(self) -> int:
        return int(self.kept.sum())

    @property
    def volume(self) -> float:
        return float(self.box[0] * self.box[1])

    @property
    def distance(self) -> np.ndarray:
        return np.hypot(self.r[:, 0], self.r[:, 1])


def as_box(box) -> np.ndarray:
    """(Lx, Ly) from a side L or a pair."""
    b = np.broadcast_to(np.asarray(box, float), (2,)).copy()
    if not np.all(b > 0):
        raise ValueError(f"box {box}: sides must be positive")
    return b


def contact_network(
    positions: np.ndarray, diameters: np.ndarray, box, k_n: float, rattlers: bool = True
) -> Network:
    """The contact network of a packing (positions (N, 2), diameters (N,)) in a periodic box; with
    `rattlers` True (the default) the rattlers are removed first. Masses are the 2D m = sigma^2."""
    pos = np.asarray(positions, float)
    diam = np.asarray(diameters, float)
    b = as_box(box)
    reach = float(diam.max())  # the largest contact distance
    if np.any(b < 2.0 * reach):
        raise ValueError(f"box {tuple(b)} smaller than twice the largest diameter {reach}")
    wrapped = np.mod(pos, b)
    wrapped[wrapped >= b] = 0.0  # mod can round up to the side itself
    pairs = cKDTree(wrapped, boxsize=b).query_pairs(reach, output_type="ndarray")
    a, c = (pairs[:, 0], pairs[:, 1]) if len(pairs) else (np.empty(0, int), np.empty(0, int))
    r = wrapped[c] - wrapped[a]
    r -= b * np.round(r / b)  # minimum image
    d = np.hypot(r[:, 0], r[:, 1])
    delta = 0.5 * (diam[a] + diam[c]) - d
    touch = delta > 0
    return network_of_contacts(
        a[touch], c[touch], r[touch], delta[touch], diam, k_n, b, rattlers=rattlers
    )


def network_of_contacts(
    i: np.ndarray,
    j: np.ndarray,
    r: np.ndarray,
    overlap: np.ndarray,
    diameters: np.ndarray,
    k_n: float,
    box,
    rattlers: bool = True,
) -> Network:
    """The Network of contacts (ends i, j in particle order, vectors r from i to j, overlaps
    > 0) among len(diameters) particles: the rattlers removed first (with `rattlers` True),
    the kept particles renumbered 0 ... n-1. sim.newton builds its networks with it too."""
    diam = np.asarray(diameters, float)
    n = len(diam)
    kept = np.ones(n, bool)
    if rattlers:
        distance = np.hypot(r[:, 0], r[:, 1])
        found = observables.Contacts(i=i, j=j, distance=distance, overlap=overlap, n=n)
        kept = observables.remove_rattlers(found)
    live = kept[i] & kept[j]
    index = np.cumsum(kept) - 1  # position of each kept particle among the kept
    return Network(
        i=index[i[live]],
        j=index[j[live]],
        r=r[live],
        overlap=overlap[live],
        k_n=float(k_n),
        box=as_box(box),
        kept=kept,
        masses=diam[kept] ** 2,
    )
