"""Split weighted tasks into N bins of nearly equal total weight (job-array shards).

Longest processing time first, then pairwise refinement: LPT alone leaves the bins of a few
more tasks than the others about one task heavier (it does not look at counts), which is the
whole imbalance when there are a few tasks per bin. The refinement moves a task from the
heaviest bin to the lightest, or swaps one for a lighter one, whichever lowers the heavier of
the two most; each step lowers the sum of squared loads, so it ends. Integer weights and
index-ordered ties make it deterministic.
"""

from __future__ import annotations

import heapq

import numpy as np


def balanced_bins(weights: list[int], count: int) -> list[list[int]]:
    """Indices of `weights` in `count` bins; each bin's indices ascending."""
    order = sorted(range(len(weights)), key=lambda i: (-weights[i], i))
    bins: list[list[int]] = [[] for _ in range(count)]
    heap = [(0, k) for k in range(count)]
    for i in order:
        load, k = heapq.heappop(heap)
        bins[k].append(i)
        heapq.heappush(heap, (load + weights[i], k))
    loads = np.array([sum(weights[i] for i in b) for b in bins], dtype=np.int64)
    w = np.asarray(weights, dtype=np.int64)
    for _ in range(50 * count + 100):  # a safety cap; it stops long before
        if not _improve(bins, loads, w):
            break
    return [sorted(b) for b in bins]


def _improve(bins: list[list[int]], loads: np.ndarray, w: np.ndarray) -> bool:
    """One move or swap between the heaviest and the lightest bin; False if none helps."""
    hi, lo = int(np.argmax(loads)), int(np.argmin(loads))
    gap = loads[hi] - loads[lo]
    if gap <= 0:
        return False
    a, b = np.asarray(bins[hi]), np.asarray(bins[lo])
    # shift d of weight from hi to lo; 0 < d < gap lowers both the pair's max and the squares
    moves = np.concatenate([w[a], (w[a][:, None] - w[b][None, :]).ravel()]) if len(b) else w[a]
    useful = (moves > 0) & (moves < gap)
    if not useful.any():
        return False
    after = np.where(
        useful, np.maximum(loads[hi] - moves, loads[lo] + moves), np.iinfo(np.int64).max
    )
    best = int(np.argmin(after))
    if after[best] >= loads[hi]:
        return False
    if best < len(a):
        give, take = int(a[best]), None
    else:
        pa, pb = divmod(best - len(a), len(b))
        give, take = int(a[pa]), int(b[pb])
    bins[hi].remove(give)
    bins[lo].append(give)
    loads[hi] -= w[give]
    loads[lo] += w[give]
    if take is not None:
        bins[lo].remove(take)
        bins[hi].append(take)
        loads[lo] -= w[take]
        loads[hi] += w[take]
    return True
