"""Cell list + Verlet list with a skin, for a periodic square box of side L.

The Verlet list is a half list of pairs k = 0 .. nb_start[N]-1: pairs[0, k] = i <= pairs[1, k] = j
(uint32, sorted by i, so nb_start is also its CSR index), each with an integer image shift
shift[:, k] (int8) so that the separation is x_i - x_j + shift[0, k] * L. Pair loops run flat over
k: about 2.7 pairs per particle in a dense packing make per-particle inner loops too short, and
unsigned indices spare numba's negative-index wraparound test (measured: -35 % force time).
A pair is listed when its distance at build time is below s_b (R_i + R_j) + skin (per-pair cutoff),
s_b the growth scale at build time.

Validity (never miss a contact): between builds a pair's distance shrinks by at most
disp_i + disp_j and its contact distance grows by (s - s_b)(R_i + R_j), so the list is rebuilt
as soon as 2 max|disp| + 2 (s - s_b) R_max >= skin (checked in `integrate.md_steps`).

Boxes with fewer than 3 cells per side (tiny N) use an O(N^2) build that enumerates every image,
including a particle's own images (stored once, with a positive shift): the same list format.
"""

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _wrap(v, L):
    if 0.0 <= v < L:
        return v
    v -= L * math.floor(v / L)
    if v >= L:  # floor rounding at the upper edge
        v -= L
    return v + L if v < 0.0 else v


@njit(cache=True)
def wrap_positions(x, y, L):
    """Map positions into [0, L) in place. x, y: (N,) float64."""
    for i in range(x.shape[0]):
        x[i] = _wrap(x[i], L)
        y[i] = _wrap(y[i], L)


@njit(cache=True)
def _cell_of(v, nc, L):
    """Cell index of a wrapped coordinate, clamped to [0, nc) so that it can never index out of
    bounds (the drivers stop a run before non-finite positions get here)."""
    return min(max(int(v * nc / L), 0), nc - 1)


@njit(cache=True)
def cells_per_side(L, cutoff):
    return int(math.floor(L / cutoff))


@njit(cache=True)
def cell_order(x, y, L, nc):
    """Stable counting sort of particles by cell. Returns (perm, cell_start).

    perm[k] = old index of the particle that goes to position k; cell_start: (nc*nc + 1,)."""
    n = x.shape[0]
    ncell = nc * nc
    cell = np.empty(n, np.int64)
    count = np.zeros(ncell + 1, np.int64)
    for i in range(n):
        c = _cell_of(x[i], nc, L) + nc * _cell_of(y[i], nc, L)
        cell[i] = c
        count[c + 1] += 1
    for c in range(ncell):
        count[c + 1] += count[c]
    cell_start = count.copy()
    fill = count[:ncell].copy()
    perm = np.empty(n, np.int64)
    for i in range(n):
        c = cell[i]
        perm[fill[c]] = i
        fill[c] += 1
    return perm, cell_start


@njit(cache=True)
def permute(a, perm, tmp):
    """a[:] = a[perm] using the scratch array tmp (same dtype and shape)."""
    for k in range(perm.shape[0]):
        tmp[k] = a[perm[k]]
    a[:] = tmp


@njit(cache=True)
def build_cell_list(x, y, R, L, s_b, skin, nc, cell_start, nb_start, pairs, shift):
    """Half Verlet list from particles already sorted by cell (nc >= 3 per side).

    Fills nb_start and as many pairs as fit; returns the number of pairs found (if it exceeds
    the arrays' length the caller must enlarge them and call again). The arrays are never
    reassigned inside the loop: that would cost numba a reference-count update per pair."""
    n = x.shape[0]
    half = 0.5 * L
    cap = pairs.shape[1]
    k = 0
    for i in range(n):
        nb_start[i] = k
        xi = x[i]
        yi = y[i]
        ri = s_b * R[i] + skin
        cx = _cell_of(xi, nc, L)
        cy = _cell_of(yi, nc, L)
        for oy in range(-1, 2):
            ccy = (cy + oy) % nc
            for ox in range(-1, 2):
                c = (cx + ox) % nc + nc * ccy
                for j in range(max(cell_start[c], i + 1), cell_start[c + 1]):
                    dx = xi - x[j]
                    dy = yi - y[j]
                    sx = 0
                    sy = 0
                    if dx > half:
                        sx = -1
                    elif dx < -half:
                        sx = 1
                    if dy > half:
                        sy = -1
                    elif dy < -half:
                        sy = 1
                    dx += sx * L
                    dy += sy * L
                    cut = ri + s_b * R[j]
                    if dx * dx + dy * dy < cut * cut:
                        if k < cap:
                            pairs[0, k] = i
                            pairs[1, k] = j
                            shift[0, k] = sx
                            shift[1, k] = sy
                        k += 1
    nb_start[n] = k
    return k


@njit(cache=True)
def build_image_list(x, y, R, L, s_b, skin, nb_start, pairs, shift):
    """Half Verlet list over all pairs and all periodic images (tiny boxes). O(N^2 images^2).

    Same contract as build_cell_list: returns the number of pairs found."""
    n = x.shape[0]
    rmax = 0.0
    for i in range(n):
        rmax = max(rmax, R[i])
    nimg = int(math.ceil((2.0 * s_b * rmax + skin) / L)) + 1
    cap = pairs.shape[1]
    k = 0
    for i in range(n):
        nb_start[i] = k
        for j in range(i, n):
            cut = s_b * (R[i] + R[j]) + skin
            for sx in range(-nimg, nimg + 1):
                for sy in range(-nimg, nimg + 1):
                    if j == i and not (sx > 0 or (sx == 0 and sy > 0)):
                        continue  # a self-image bond is stored once, never the particle itself
                    dx = x[i] - x[j] + sx * L
                    dy = y[i] - y[j] + sy * L
                    if dx * dx + dy * dy < cut * cut:
                        if k < cap:
                            pairs[0, k] = i
                            pairs[1, k] = j
                            shift[0, k] = sx
                            shift[1, k] = sy
                        k += 1
    nb_start[n] = k
    return k


@njit(cache=True)
def _cells_for(L, R, s_b, skin):
    rmax = 0.0
    for i in range(R.shape[0]):
        rmax = max(rmax, R[i])
    return cells_per_side(L, 2.0 * s_b * rmax + skin)


@njit(cache=True)
def build_list(x, y, R, L, s_b, skin, nb_start, pairs, shift):
    """The Verlet list of particles that are wrapped and already sorted by cell (as `rebuild`
    leaves them, or as a checkpoint stored xb, yb): the same list, bit for bit, as the one built
    at that time. Returns the (possibly reallocated) (pairs, shift)."""
    nc = _cells_for(L, R, s_b, skin)
    cell_start = np.zeros(1, np.int64)
    if nc >= 3:
        _, cell_start = cell_order(x, y, L, nc)  # a stable sort of sorted data: identity
    return _build_sorted(x, y, R, L, s_b, skin, nc, cell_start, nb_start, pairs, shift)


@njit(cache=True)
def _build_sorted(x, y, R, L, s_b, skin, nc, cell_start, nb_start, pairs, shift):
    """build_list with the cell boundaries already known; grows the arrays when needed."""
    while True:
        if nc >= 3:
            k = build_cell_list(x, y, R, L, s_b, skin, nc, cell_start, nb_start, pairs, shift)
        else:
            k = build_image_list(x, y, R, L, s_b, skin, nb_start, pairs, shift)
        if k <= pairs.shape[1]:
            return pairs, shift
        cap = k + k // 4 + 16  # room to grow before the next reallocation
        pairs = np.empty((2, cap), pairs.dtype)
        shift = np.empty((2, cap), shift.dtype)


@njit(cache=True)
def rebuild(x, y, L, R, s_b, skin, xb, yb, particle_arrays, id_array, nb_start, pairs, shift):
    """Wrap, sort by cell, permute every per-particle array, rebuild the list, store xb, yb.

    particle_arrays: (K, N) float64 view of the arrays that move with particles (velocities,
    forces, masses, ...; x, y and R are permuted separately); id_array: (N,) int64.
    Returns the (possibly reallocated) (pairs, shift)."""
    n = x.shape[0]
    wrap_positions(x, y, L)
    nc = _cells_for(L, R, s_b, skin)
    if nc >= 3:
        perm, cell_start = cell_order(x, y, L, nc)
        tmp = np.empty(n, np.float64)
        permute(x, perm, tmp)
        permute(y, perm, tmp)
        permute(R, perm, tmp)
        for a in range(particle_arrays.shape[0]):
            permute(particle_arrays[a], perm, tmp)
        itmp = np.empty(n, np.int64)
        permute(id_array, perm, itmp)
    else:
        cell_start = np.zeros(1, np.int64)
    # the permutation keeps each cell's count, so the sort's cell boundaries hold for sorted x
    pairs, shift = _build_sorted(x, y, R, L, s_b, skin, nc, cell_start, nb_start, pairs, shift)
    xb[:] = x
    yb[:] = y
    return pairs, shift
