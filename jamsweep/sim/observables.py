"""Observables of a static state (docs/physics.md section 6): pure functions of positions,
diameters and L.

Everything here is vectorised numpy/scipy over contact or pair arrays; the contact list comes from
the kernel's Verlet-list builder (all periodic images, so tiny boxes are right too), Delaunay
from scipy.spatial on the centres and their periodic images. Definitions:

- contacts: pairs with delta_ij = r_i + r_j - |x_ij| > 0; force f_ij = k_n delta_ij (static).
- rattlers: particles with fewer than 3 contacts, removed iteratively (removing one can drop a
  neighbour below 3). z = 2 C_nr / N_nr over the non-rattler network, delta_z = z - 4.
- jammed: the non-rattler network is not empty and has C_nr >= 2 N_nr - 1 contacts, the
  isostatic count of a periodic 2D packing with the two global translations removed, plus one
  (Goodrich, Liu & Nagel, PRL 109, 095704, 2012).
- pressure p = sum_{i<j} |x_ij| f_ij / (2 L^2) over all contacts (2D virial).
- mean_overlap <delta> and max_overlap delta_m over all contacts.
- Delaunay: mean_overlap_g = <delta>_G is the mean of delta over all Delaunay edges (contacts have
  delta > 0, virtual contacts delta < 0); mean_overlap_neg = <delta>_- is the sum of the negative
  deltas over the same edge count, so that <delta>_G = (sum of positive deltas)/E + <delta>_-.
  Rattlers stay in. (The report is ambiguous; docs/physics.md section 6 fixes this reading.)
- g(xi), xi = |x_ij| / (r_i + r_j), normalised per pair type ab by the ideal-gas count
  N_ab 2 pi xi s_ab^2 dxi / L^2 (s_ab = r_a + r_b) so that g -> 1 at large xi; g_plus is its
  largest value for xi < 1 (the first peak, just below contact).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import Delaunay, cKDTree

Z_ISO = 4.0  # 2d for frictionless disks in d = 2

# name -> (units, meaning): the scalar attributes of /observables
SCALARS = {
    "n_contacts": ("1", "overlapping pairs, all particles"),
    "n_rattlers": ("1", "particles removed iteratively for having < 3 contacts"),
    "rattler_fraction": ("1", "n_rattlers / N"),
    "z": ("1", "contact number of the non-rattler network, 2 C_nr / N_nr"),
    "delta_z": ("1", "z - 4"),
    "jammed": ("1", "1 if C_nr >= 2 N_nr - 1 with N_nr > 0, else 0"),
    "pressure": ("m_u/t_u^2", "sum |x_ij| k_n delta_ij / (2 L^2)"),
    "mean_overlap": ("l_u", "<delta> over contacts"),
    "max_overlap": ("l_u", "delta_m, the largest overlap"),
    "elastic_energy": ("m_u l_u^2/t_u^2", "sum k_n delta^2 / 2 per particle"),
    "mean_overlap_g": ("l_u", "<delta>_G, mean delta over all Delaunay edges"),
    "mean_overlap_neg": ("l_u", "<delta>_-, sum of negative Delaunay deltas / edge count"),
    "g_plus": ("1", "first peak of g(xi), max over xi < 1"),
}


@dataclass(frozen=True)
class GxiBinning:
    """Bins of g(xi): `fine_width` in [1 - fine_range, 1], `coarse_width` elsewhere up to xi_max.

    The peak height depends on the bin width once <delta> is small, so the binning is recorded
    with every result (/observables/gxi/edges)."""

    xi_min: float = 0.5
    xi_max: float = 2.5
    fine_range: float = 0.05
    fine_width: float = 2.0e-4
    coarse_width: float = 0.01

    @classmethod
    def from_config(cls, o) -> GxiBinning:
        """From a config.Observables section."""
        return cls(
            xi_max=o.gxi_xi_max,
            fine_range=o.gxi_fine_range,
            fine_width=o.gxi_fine_width,
            coarse_width=o.gxi_coarse_width,
        )

    def edges(self) -> np.ndarray:
        # fine bins counted down from xi = 1, so the bins just below 1 all have fine_width
        n_fine = int(np.ceil(self.fine_range / self.fine_width - 1e-9))
        fine = 1.0 - self.fine_width * np.arange(n_fine, 0, -1)
        coarse_lo = np.arange(self.xi_min, fine[0] - 0.5 * self.coarse_width, self.coarse_width)
        coarse_hi = np.arange(1.0, self.xi_max + 0.5 * self.coarse_width, self.coarse_width)
        return np.unique(np.round(np.concatenate([coarse_lo, fine, coarse_hi]), 12))


@dataclass
class Contacts:
    """Overlapping image pairs of a state, in particle-id order: i <= j (i == j: self-image)."""

    i: np.ndarray
    j: np.ndarray
    distance: np.ndarray
    overlap: np.ndarray
    n: int = 0
    extra: dict = field(default_factory=dict)


def find_contacts(positions: np.ndarray, diameters: np.ndarray, L: float) -> Contacts:
    """All overlaps, with every periodic image (the kernel's list builder, skin 0)."""
    from jamsweep.sim.state import State

    st = State.from_arrays(np.asarray(positions, float), np.asarray(diameters, float), L, skin=1e-9)
    m = int(st.nb_start[-1])
    a, b = st.pairs[:, :m].astype(np.int64)
    sx, sy = st.shift[:, :m].astype(np.float64)
    dx = st.x[a] - st.x[b] + sx * L
    dy = st.y[a] - st.y[b] + sy * L
    d = np.hypot(dx, dy)
    delta = st.R[a] + st.R[b] - d
    keep = delta > 0
    ia, ib = st.ids[a[keep]], st.ids[b[keep]]
    swap = ia > ib
    ia, ib = np.where(swap, ib, ia), np.where(swap, ia, ib)
    return Contacts(i=ia, j=ib, distance=d[keep], overlap=delta[keep], n=len(diameters))


def remove_rattlers(contacts: Contacts, min_contacts: int = 3) -> np.ndarray:
    """Boolean mask of the non-rattler particles after iterative removal."""
    active = np.ones(contacts.n, bool)
    while True:
        live = active[contacts.i] & active[contacts.j]
        counts = np.bincount(contacts.i[live], minlength=contacts.n)
        counts += np.bincount(contacts.j[live], minlength=contacts.n)
        drop = active & (counts < min_contacts)
        if not drop.any():
            return active
        active &= ~drop


def network_measures(contacts: Contacts, L: float, k_n: float) -> dict:
    """Contact-network scalars (see the module docstring) and the network's forces."""
    n = contacts.n
    nr = remove_rattlers(contacts)
    live = nr[contacts.i] & nr[contacts.j]
    c_nr = int(live.sum())
    n_nr = int(nr.sum())
    z = 2.0 * c_nr / n_nr if n_nr else 0.0
    f = k_n * contacts.overlap
    has = contacts.overlap.size > 0
    return dict(
        n_contacts=int(contacts.overlap.size),
        n_rattlers=n - n_nr,
        rattler_fraction=(n - n_nr) / n,
        z=z,
        delta_z=z - Z_ISO,
        jammed=int(n_nr > 0 and c_nr >= 2 * n_nr - 1),
        pressure=float(np.sum(contacts.distance * f) / (2.0 * L**2)),
        mean_overlap=float(contacts.overlap.mean()) if has else 0.0,
        max_overlap=float(contacts.overlap.max()) if has else 0.0,
        elastic_energy=float(0.5 * k_n * np.sum(contacts.overlap**2) / n),
        forces=f[live],
    )


def periodic_delaunay_edges(
    positions: np.ndarray, L: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Edges of the Delaunay triangulation of the periodic point set: (i, j, |x_ij|).

    The points are triangulated with their periodic images near the box; an edge is kept once
    per periodic class (i < j, or i == j for an edge to a particle's own image, and a canonical
    shift)."""
    pos = np.mod(np.asarray(positions, float), L)
    n = len(pos)
    shifts = np.array([(sx, sy) for sx in (-1, 0, 1) for sy in (-1, 0, 1)], float)
    # image points only within a margin of the box (all of them in small boxes): the central
    # triangles' circumcircles are a few spacings wide, far less than the margin
    margin = min(L, max(6.0 * L / np.sqrt(n), 4.0))
    img = (pos[None, :, :] + L * shifts[:, None, :]).reshape(-1, 2)
    inside = np.all((img > -margin) & (img < L + margin), axis=1)
    index = np.flatnonzero(inside)  # index into img: copy k = index // n, particle index % n
    tri = Delaunay(img[inside])
    simplices = index[tri.simplices]
    e = np.concatenate([simplices[:, [0, 1]], simplices[:, [1, 2]], simplices[:, [2, 0]]])
    e = np.sort(e, axis=1)
    e = np.unique(e, axis=0)
    a, b = e[:, 0], e[:, 1]
    ia, ib = a % n, b % n
    ka, kb = a // n, b // n
    # keep edges with at least one end in the central copy (shift index 4 = (0, 0))
    central = (ka == 4) | (kb == 4)
    a, b, ia, ib, ka, kb = (
        a[central],
        b[central],
        ia[central],
        ib[central],
        ka[central],
        kb[central],
    )
    rel = shifts[kb] - shifts[ka]  # image of b relative to a, in box lengths
    # canonical orientation: i <= j, and for i == j the shift with positive first nonzero entry
    flip = (ia > ib) | ((ia == ib) & ((rel[:, 0] < 0) | ((rel[:, 0] == 0) & (rel[:, 1] < 0))))
    i = np.where(flip, ib, ia)
    j = np.where(flip, ia, ib)
    rel = np.where(flip[:, None], -rel, rel)
    key = np.stack([i, j, rel[:, 0], rel[:, 1]], axis=1)
    key, first = np.unique(key, axis=0, return_index=True)
    i, j = key[:, 0].astype(np.int64), key[:, 1].astype(np.int64)
    d = np.hypot(*(pos[i] - pos[j] - L * key[:, 2:4]).T)
    return i, j, d


def delaunay_measures(positions: np.ndarray, diameters: np.ndarray, L: float) -> dict:
    i, j, d = periodic_delaunay_edges(positions, L)
    r = 0.5 * np.asarray(diameters, float)
    delta = r[i] + r[j] - d
    n_edges = len(delta)
    return dict(
        mean_overlap_g=float(delta.mean()) if n_edges else 0.0,
        mean_overlap_neg=float(delta[delta < 0].sum() / n_edges) if n_edges else 0.0,
        n_delaunay_edges=n_edges,
    )


def gxi(
    positions: np.ndarray, diameters: np.ndarray, L: float, binning: GxiBinning = GxiBinning()
) -> tuple[np.ndarray, np.ndarray]:
    """(edges, g) of the scaled radial distribution g(xi), per-pair-type normalised."""
    pos = np.mod(np.asarray(positions, float), L)
    diam = np.asarray(diameters, float)
    r = 0.5 * diam
    edges = binning.edges()
    r_query = binning.xi_max * 2.0 * r.max()
    a, b, dist = _pair_distances(pos, L, r_query)
    xi = dist / (r[a] + r[b])
    counts = np.zeros(len(edges) - 1)
    ideal = np.zeros(len(edges) - 1)
    shell = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)  # integral of 2 pi xi dxi over each bin
    sizes, type_of = np.unique(diam, return_inverse=True)
    n_of = np.bincount(type_of)
    for ta in range(len(sizes)):
        for tb in range(ta, len(sizes)):
            sel = ((type_of[a] == ta) & (type_of[b] == tb)) | (
                (type_of[a] == tb) & (type_of[b] == ta)
            )
            counts += np.histogram(xi[sel], edges)[0]
            n_ab = n_of[ta] * (n_of[ta] - 1) / 2 if ta == tb else n_of[ta] * n_of[tb]
            s_ab = 0.5 * (sizes[ta] + sizes[tb])
            ideal += n_ab * shell * s_ab**2 / L**2
    return edges, counts / ideal


def _pair_distances(pos: np.ndarray, L: float, r_max: float):
    """(i, j, |x_ij|) of every pair i < j and every periodic image of j within r_max.

    A kd-tree with minimum images where r_max < L/2; in smaller boxes (N of a few tens) every
    image explicitly, so that g(xi) is defined at any N. A particle's own images are not pairs."""
    if r_max < 0.5 * L:
        tree = cKDTree(pos, boxsize=L)
        pairs = tree.query_pairs(r_max, output_type="ndarray")
        a, b = pairs[:, 0], pairs[:, 1]
        dvec = pos[a] - pos[b]
        dvec -= L * np.round(dvec / L)
        return a, b, np.hypot(*dvec.T)
    k = int(np.ceil(r_max / L)) + 1
    a, b = np.triu_indices(len(pos), 1)
    shifts = L * np.array([(x, y) for x in range(-k, k + 1) for y in range(-k, k + 1)], float)
    dvec = (pos[a] - pos[b])[:, None, :] - shifts[None, :, :]
    dist = np.hypot(dvec[..., 0], dvec[..., 1])
    pair, _ = np.nonzero(dist < r_max)
    return a[pair], b[pair], dist[dist < r_max]


def g_plus(edges: np.ndarray, g: np.ndarray) -> float:
    below = edges[1:] <= 1.0 + 1e-12
    return float(g[below].max()) if below.any() else float("nan")


def g_plus_merged(edges: np.ndarray, g: np.ndarray, factor: int) -> float:
    """g_plus over the fine bins below xi = 1 merged `factor` at a time, counted down from 1.

    The ideal-gas count of a bin is a constant times its shell area pi (xi_hi^2 - xi_lo^2), so
    a merged bin's g is the shell-weighted mean of its parts: exact, no recount needed. Only
    whole groups of equal-width bins are used, so the result is that of a binning with width
    factor * fine_width (the bin-width convergence check of docs/physics.md section 6)."""
    width = np.diff(edges)
    below = np.flatnonzero(edges[1:] <= 1.0 + 1e-12)
    if below.size == 0:
        return float("nan")
    last = below[-1]
    # the run of equal (fine) bins that ends at xi = 1
    other = np.flatnonzero(~np.isclose(width[: last + 1], width[last], rtol=1e-6))
    fine = np.arange(other[-1] + 1 if other.size else 0, last + 1)
    n_groups = len(fine) // factor
    if n_groups == 0:
        return float("nan")
    idx = fine[len(fine) - n_groups * factor :].reshape(n_groups, factor)
    shell = edges[idx + 1] ** 2 - edges[idx] ** 2
    return float(np.max(np.sum(g[idx] * shell, axis=1) / np.sum(shell, axis=1)))


def force_distribution(forces: np.ndarray, bins: int = 60) -> dict:
    """Normalised histograms P(f) and P(f*), f* = f / <f>, of the network's contact forces."""
    if forces.size == 0:
        return {}
    mean_f = forces.mean()
    pf, ef = np.histogram(forces, bins=bins, density=True)
    ps, es = np.histogram(forces / mean_f, bins=bins, density=True)
    return dict(pf_edges=ef, pf=pf, pfs_edges=es, pfs=ps, mean_force=mean_f)


def compute(
    positions: np.ndarray,
    diameters: np.ndarray,
    L: float,
    k_n: float,
    binning: GxiBinning = GxiBinning(),
) -> tuple[dict, dict]:
    """All observables of a static state: (scalars, arrays). Scalars are the SCALARS names."""
    contacts = find_contacts(positions, diameters, L)
    scalars = network_measures(contacts, L, k_n)
    forces = scalars.pop("forces")
    scalars |= delaunay_measures(positions, diameters, L)
    arrays: dict = {"forces": forces}
    edges, g = gxi(positions, diameters, L, binning)
    arrays["gxi/edges"], arrays["gxi/values"] = edges, g
    scalars["g_plus"] = g_plus(edges, g)
    return scalars, arrays
