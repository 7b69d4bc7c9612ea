"""A Newton finish for a static state: from a state FIRE has balanced to about 1e-6 of the mean
contact force, Newton steps on the exact sparse Hessian of its contact network take the balance
to 1e-12 or to the round-off floor in a few iterations (quadratic convergence near a minimum),
and the factorisation of the last step says whether the state is a minimum (docs/physics.md,
minimisation).

Pure functions of positions, diameters, the periodic box (a side L, or (Lx, Ly)) and k_n. The
geometry is kept as a fixed reference plus displacements, x = x_0 + u: a pair's vector is
r = r_0 + (u_j - u_i) and its overlap (sigma_ij - |r_0|) - (|r| - |r_0|), with
|r| - |r_0| = (2 r_0.du + du.du) / (|r| + |r_0|), so that rounding scales with the
displacement and not with the box (a state at delta_phi = 1e-6 has overlaps ~1e-6 sigma, whose
forces would drown in the round-off of positions of size L).

Each iteration:
- the contacts of the current geometry; the rattlers (< 3 contacts, removed iteratively as the
  observables do) are left out of the network, which carries the load;
- the Hessian of the network (mechanics.response.hessian: stiffness and prestress) with one disk
  pinned (the translations), factorised by SuperLU with MMD ordering in symmetric mode and no
  off-diagonal pivoting: then L D L^T holds and the signs of U's diagonal are the inertia of H
  (Sylvester), so the count of negative pivots is the count of unstable directions;
- where H is indefinite, H + mu I with the smallest mu of 1e-8, 1e-7, ... k_n that makes it
  positive definite (a step that goes down in energy, not to a saddle);
- a line search on the force norm (energy differences are below round-off here) that halves the
  step until |F| falls;
- the rattlers relaxed in their cages (network fixed), so that none pushes on the network.
It stops when max|F_i| <= tolerance x the mean contact force (CONVERGED), when no step lowers
|F| (FLOOR: round-off), when a step fails (STALLED: FIRE must take over again), at
max_iterations, or at once where no particle carries load (NO_NETWORK).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu
from scipy.spatial import cKDTree

from jamsweep.sim import observables
from jamsweep.sim.mechanics.network import Network, as_box, network_of_contacts
from jamsweep.sim.mechanics.response import hessian

CONVERGED = "converged"
FLOOR = "round_off_floor"
STALLED = "stalled"
MAX_ITERATIONS = "max_iterations"
NO_NETWORK = "no_network"  # fewer than two load-bearing particles: nothing to finish

REACH = 1.25  # candidate pairs: centres closer than REACH x the largest diameter
MOVED = 0.05  # of the smallest diameter: a displacement beyond it leaves the candidate pairs
SHIFTS = 1e-8 * 10.0 ** np.arange(9)  # mu / k_n tried where H is indefinite
HALVINGS = 12  # line search
CAGE_SWEEPS = 200  # block-Jacobi sweeps of the rattlers' relaxation, on their own pairs
CAGE_SHIFT = 1e-3  # of k_n, on a rattler's own 2 x 2 stiffness


@dataclass(frozen=True)
class Pairs:
    """Candidate pairs of the reference x_0: ends i < j, r_0 = minimum image of x_0j - x_0i,
    its length d_0 and the overlap there, gap_0 = sigma_ij - d_0."""

    i: np.ndarray
    j: np.ndarray
    r0: np.ndarray
    d0: np.ndarray
    gap0: np.ndarray
    n: int


def candidate_pairs(positions: np.ndarray, diameters: np.ndarray, box) -> Pairs:
    """The pairs within REACH x the largest diameter in the periodic box (a side or (Lx, Ly))."""
    b = as_box(box)
    reach = REACH * float(np.max(diameters))
    if np.any(b < 2.0 * reach):
        raise ValueError(f"box {tuple(b)} smaller than twice the pair reach {reach}")
    x0 = np.mod(positions, b)
    x0[x0 >= b] = 0.0
    found = cKDTree(x0, boxsize=b).query_pairs(reach, output_type="ndarray")
    i, j = (found[:, 0], found[:, 1]) if len(found) else (np.empty(0, int), np.empty(0, int))
    r0 = positions[j] - positions[i]
    r0 -= b * np.round(r0 / b)
    d0 = np.hypot(r0[:, 0], r0[:, 1])
    return Pairs(i, j, r0, d0, 0.5 * (diameters[i] + diameters[j]) - d0, len(diameters))


@dataclass(frozen=True)
class Geometry:
    """The pairs at displacements u: vectors r, lengths and overlaps (> 0: a contact)."""

    r: np.ndarray
    distance: np.ndarray
    overlap: np.ndarray

    @classmethod
    def of(cls, pairs: Pairs, u: np.ndarray) -> Geometry:
        du = u[pairs.j] - u[pairs.i]
        r = pairs.r0 + du
        dist = np.hypot(r[:, 0], r[:, 1])
        stretch = (2.0 * np.einsum("pk,pk->p", pairs.r0, du) + np.einsum("pk,pk->p", du, du)) / (
            dist + pairs.d0
        )
        return cls(r, dist, pairs.gap0 - stretch)


def forces(pairs: Pairs, g: Geometry, k_n: float) -> np.ndarray:
    """(N, 2) forces -dU/du: a contact pushes its ends apart with k_n delta along r."""
    f = np.where(g.overlap > 0, k_n * g.overlap, 0.0)[:, None] * g.r / g.distance[:, None]
    out = np.zeros((pairs.n, 2))
    for k in range(2):
        out[:, k] = np.bincount(pairs.j, f[:, k], pairs.n) - np.bincount(pairs.i, f[:, k], pairs.n)
    return out


def energy(g: Geometry, k_n: float) -> float:
    """Total elastic energy sum k_n delta^2 / 2 over the contacts."""
    d = g.overlap[g.overlap > 0]
    return float(0.5 * k_n * np.dot(d, d))


def _mean_force(g: Geometry, k_n: float) -> float:
    touch = g.overlap > 0
    return float(k_n * g.overlap[touch].mean()) if touch.any() else 0.0


def force_ratio(pairs: Pairs, g: Geometry, k_n: float, f: np.ndarray | None = None) -> float:
    """max_i |F_i| / the mean contact force (0 without contacts); `f`: the forces, if known."""
    mean = _mean_force(g, k_n)
    if mean == 0.0:
        return 0.0
    f = forces(pairs, g, k_n) if f is None else f
    return float(np.hypot(f[:, 0], f[:, 1]).max() / mean)


def kept_of(pairs: Pairs, g: Geometry) -> np.ndarray:
    """(N,) mask of the network's particles: the rattlers removed iteratively (observables)."""
    touch = g.overlap > 0
    found = observables.Contacts(
        i=pairs.i[touch], j=pairs.j[touch], distance=g.distance[touch],
        overlap=g.overlap[touch], n=pairs.n,
    )  # fmt: skip
    return observables.remove_rattlers(found)


def stored_force_ratio(positions: np.ndarray, diameters: np.ndarray, box, k_n: float) -> float:
    """max_i |F_i| / the mean contact force of positions as stored (their own reference)."""
    pairs = candidate_pairs(np.asarray(positions, float), np.asarray(diameters, float), box)
    return force_ratio(pairs, Geometry.of(pairs, np.zeros((pairs.n, 2))), k_n)


def network_of(pairs: Pairs, g: Geometry, k_n: float, box, diameters) -> Network:
    """The rattler-free contact network of the geometry (mechanics.network's definition)."""
    t = g.overlap > 0
    return network_of_contacts(pairs.i[t], pairs.j[t], g.r[t], g.overlap[t], diameters, k_n, box)


@dataclass(frozen=True)
class Factor:
    """The LU of the pinned H + shift I (disk 0 of the network pinned), positive definite, and
    the inertia of the pinned H itself: its negative and near-zero pivots (trusted when SuperLU
    took only diagonal pivots, as it does in symmetric mode with a zero pivot threshold)."""

    lu: object  # scipy SuperLU
    shift: float  # mu of H + mu I; 0 when H is positive definite
    negative: int
    zero: int
    trusted: bool


def _lu(reduced: sp.csc_matrix):
    """SuperLU's LU with MMD ordering in symmetric mode (2-2.5x faster than its default here)
    and diagonal pivots only; None where the matrix is exactly singular."""
    try:
        return splu(
            reduced,
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options=dict(SymmetricMode=True),
        )
    except RuntimeError:
        return None


def _inertia(lu, k_n: float) -> tuple[int, int, bool]:
    """(negative pivots, near-zero pivots, trusted) of an LU of a symmetric matrix."""
    if lu is None:
        return -1, -1, False
    d = lu.U.diagonal()
    tiny = np.abs(d) <= 1e-12 * k_n
    trusted = bool(np.array_equal(lu.perm_r, lu.perm_c))
    return int(np.sum((d < 0) & ~tiny)), int(tiny.sum()), trusted


def factorise(h: sp.spmatrix, k_n: float) -> Factor | None:
    """The pinned Hessian's factor, shifted by the smallest of SHIFTS that makes it positive
    definite where it is not (None if none does); its inertia is that of H itself."""
    reduced = h[2:, 2:].tocsc()
    lu = _lu(reduced)
    negative, zero, trusted = _inertia(lu, k_n)
    if lu is not None and trusted and negative == 0 and zero == 0:
        return Factor(lu, 0.0, 0, 0, True)
    eye = sp.identity(reduced.shape[0], format="csc")
    for mu in SHIFTS * k_n:
        shifted = _lu((reduced + mu * eye).tocsc())
        neg, nil, ok = _inertia(shifted, k_n)
        if ok and neg == 0 and nil == 0:
            return Factor(shifted, float(mu), negative, zero, trusted)
    return None


@dataclass(frozen=True)
class Finish:
    """How the finish ended: positions (N, 2) wrapped into [0, L), in id order; the force ratio
    in the reference + displacement coordinates (the stored positions carry eps L of round-off
    more, a ratio of about eps L / delta); the network and the factorisation at the last point,
    for the stability check (sim.stability)."""

    positions: np.ndarray
    reason: str
    iterations: int
    residual: float
    network: Network | None
    factor: Factor | None


def newton_finish(
    positions: np.ndarray,
    diameters: np.ndarray,
    box,
    k_n: float,
    tolerance: float = 1e-12,
    max_iterations: int = 30,
) -> Finish:
    """Newton steps from `positions` (a state balanced to about 1e-6 of the mean contact force)
    to max|F_i| <= tolerance x the mean contact force (module docstring)."""
    diameters = np.asarray(diameters, float)
    x0 = np.asarray(positions, float)
    b = as_box(box)
    pairs = candidate_pairs(x0, diameters, b)
    u = np.zeros_like(x0)
    g = Geometry.of(pairs, u)
    floor = 0.1 * tolerance * _mean_force(g, k_n)  # the rattlers' own forces, absolute
    u, g = _relax_cages(pairs, u, g, k_n, None, floor)
    f = forces(pairs, g, k_n)  # at the current point, once
    residual = force_ratio(pairs, g, k_n, f)
    reason, it, net, factor = MAX_ITERATIONS, 0, None, None
    limit = MOVED * float(diameters.min())
    while True:
        net = network_of(pairs, g, k_n, b, diameters)
        if net.n < 2:
            reason, factor = NO_NETWORK, None
            break
        factor = factorise(hessian(net), k_n)
        if residual <= tolerance:
            reason = CONVERGED
            break
        if it >= max_iterations:
            break
        if factor is None:
            reason = STALLED
            break
        step = _newton_step(net, factor, f, pairs.n)
        found = _line_search(pairs, u, step, k_n, net.kept, floor, np.linalg.norm(f))
        it += 1
        if found is None:
            reason = FLOOR
            break
        u, g, f = found
        if np.abs(u).max() > limit:
            reason = STALLED
            break
        residual = force_ratio(pairs, g, k_n, f)
    out = np.mod(x0 + u, b)
    out[out >= b] = 0.0
    return Finish(out, reason, it, residual, net, factor)


def _newton_step(net: Network, factor: Factor, f: np.ndarray, n: int) -> np.ndarray:
    """(N, 2) displacement solving (H + mu I) du = F on the network (disk 0 pinned)."""
    rhs = f[net.kept].reshape(-1)[2:]
    du = np.zeros(2 * net.n)
    du[2:] = factor.lu.solve(rhs)
    step = np.zeros((n, 2))
    step[net.kept] = du.reshape(-1, 2)
    return step


def _line_search(pairs, u, step, k_n, kept, floor, before: float):
    """(u, geometry, forces) after the largest step 2^-k x `step` (cages relaxed) that takes
    |F| below `before`; None if none does."""
    for k in range(HALVINGS):
        trial = u + step * 0.5**k
        trial, gt = _relax_cages(pairs, trial, Geometry.of(pairs, trial), k_n, kept, floor)
        ft = forces(pairs, gt, k_n)
        if np.linalg.norm(ft) < before:
            return trial, gt, ft
    return None


def _relax_cages(pairs, u, g, k_n, kept, floor):
    """The rattlers (not in `kept`; None: find them) moved in their cages until their own
    forces are below `floor`, the network fixed: block-Jacobi Newton steps A_i^-1 F_i, A_i the
    stiffness of rattler i's own contacts (sum of k_n n n^T, + CAGE_SHIFT k_n I for a rattler
    whose contacts are parallel), on the pairs that touch a rattler only. Plain steps
    F / (k_n x contacts) crawl where two contacts nearly face each other (0.98 a sweep)."""
    loose = ~(kept_of(pairs, g) if kept is None else kept)
    if not loose.any():
        return u, g
    near = loose[pairs.i] | loose[pairs.j]
    cage = Pairs(
        pairs.i[near], pairs.j[near], pairs.r0[near], pairs.d0[near], pairs.gap0[near], pairs.n
    )
    u = u.copy()
    gc = Geometry.of(cage, u)
    for _ in range(CAGE_SWEEPS):
        touch = gc.overlap > 0
        f = forces(cage, gc, k_n)
        moving = loose & (np.bincount(cage.i[touch], minlength=cage.n) > 0)
        moving |= loose & (np.bincount(cage.j[touch], minlength=cage.n) > 0)
        if not moving.any() or np.hypot(f[moving, 0], f[moving, 1]).max() <= floor:
            break
        n = gc.r[touch] / gc.distance[touch][:, None]
        nn = k_n * n[:, :, None] * n[:, None, :]
        stiff = np.zeros((cage.n, 2, 2))
        np.add.at(stiff, cage.i[touch], nn)
        np.add.at(stiff, cage.j[touch], nn)
        a = stiff[moving] + CAGE_SHIFT * k_n * np.eye(2)
        u[moving] += np.linalg.solve(a, f[moving][:, :, None])[:, :, 0]
        gc = Geometry.of(cage, u)
    return u, Geometry.of(pairs, u)
