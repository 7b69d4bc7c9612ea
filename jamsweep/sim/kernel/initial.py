"""Random sequential addition (RSA) of disks without overlap in a periodic box.

The random numbers come from the caller (numpy's Generator, seeded from the run's content) as
batches of candidate positions, so the placement is exactly reproducible and independent of
numba's own generator.
"""

import math

import numpy as np
from numba import njit


@njit(cache=True)
def rsa_grid(L, dmax, dmin):
    """Cells per side (cells >= dmax) and how many disks of diameter dmin fit in one cell."""
    nc = max(1, int(math.floor(L / dmax)))
    side = L / nc + dmin
    cap = int(math.ceil(side * side / (0.25 * math.pi * dmin * dmin))) + 4
    return nc, cap


@njit(cache=True)
def rsa_place(x, y, r, n_placed, cand_x, cand_y, L, nc, cell_count, cell_members):
    """Place particles n_placed, n_placed+1, ... (radii r) at the first non-overlapping candidates.

    x, y, r: (N,); cand_x, cand_y: (M,) in [0, L); cell_count: (nc*nc,) int64;
    cell_members: (nc*nc, cap) int64. Returns (n_placed, candidates_used); stops when either runs
    out. Works for any nc >= 1 (with nc < 3 every image is checked)."""
    n = x.shape[0]
    used = 0
    m = cand_x.shape[0]
    while n_placed < n and used < m:
        px = cand_x[used]
        py = cand_y[used]
        used += 1
        ri = r[n_placed]
        cx = min(int(px * nc / L), nc - 1)
        cy = min(int(py * nc / L), nc - 1)
        ok = True
        if nc < 3:
            # tiny box: every image of every placed disk, and the disk's own images
            ok = _fits_tiny_box(px, py, ri, x, y, r, n_placed, L)
        else:
            for oy in range(-1, 2):
                if not ok:
                    break
                for ox in range(-1, 2):
                    if not ok:
                        break
                    c = (cx + ox) % nc + nc * ((cy + oy) % nc)
                    for q in range(cell_count[c]):
                        j = cell_members[c, q]
                        dx = px - x[j]
                        dy = py - y[j]
                        dx -= L * round(dx / L)
                        dy -= L * round(dy / L)
                        cut = ri + r[j]
                        if dx * dx + dy * dy < cut * cut:
                            ok = False
                            break
        if ok:
            x[n_placed] = px
            y[n_placed] = py
            c = cx + nc * cy
            cell_members[c, cell_count[c]] = n_placed
            cell_count[c] += 1
            n_placed += 1
    return n_placed, used


@njit(cache=True)
def _fits_tiny_box(px, py, ri, x, y, r, n_placed, L):
    """No overlap with any image of the disks placed so far, nor with the disk's own images."""
    if 2.0 * ri > L:
        return False
    nimg = int(math.ceil(2.0 * r.max() / L)) + 1
    for j in range(n_placed):
        cut = ri + r[j]
        for sx in range(-nimg, nimg + 1):
            for sy in range(-nimg, nimg + 1):
                dx = px - x[j] + sx * L
                dy = py - y[j] + sy * L
                if dx * dx + dy * dy < cut * cut:
                    return False
    return True


def rsa_cells(L, dmax, dmin):
    """An empty RSA grid: (nc, cell_count, cell_members)."""
    nc, cap = rsa_grid(L, dmax, dmin)
    return nc, np.zeros(nc * nc, np.int64), np.empty((nc * nc, cap), np.int64)
