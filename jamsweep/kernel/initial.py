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
    out. Works for any nc >= 1 (images are checked explicitly when nc < 3)."""
    n = x.shape[0]
    used = 0
    m = cand_x.shape[0]
    reach = 1 if nc >= 3 else nc  # with < 3 cells every cell is a neighbour
    while n_placed < n and used < m:
        px = cand_x[used]
        py = cand_y[used]
        used += 1
        ri = r[n_placed]
        cx = min(int(px * nc / L), nc - 1)
        cy = min(int(py * nc / L), nc - 1)
        ok = True
        for oy in range(-reach, reach + 1):
            if not ok:
                break
            for ox in range(-reach, reach + 1):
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
        if ok and nc < 3:
            # tiny box: the disk must not overlap its own images either
            ok = 2.0 * ri <= L
        if ok:
            x[n_placed] = px
            y[n_placed] = py
            c = cx + nc * cy
            cell_members[c, cell_count[c]] = n_placed
            cell_count[c] += 1
            n_placed += 1
    return n_placed, used


def rsa_cells(L, dmax, dmin):
    """An empty RSA grid: (nc, cell_count, cell_members)."""
    nc, cap = rsa_grid(L, dmax, dmin)
    return nc, np.zeros(nc * nc, np.int64), np.empty((nc * nc, cap), np.int64)
