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
    """One move or swap between the heaviest and the lightest bin; False if none helps.

    Shifting d of weight from the heavy bin (load h) to the light one (l) leaves the heavier of
    the two at max(h - d, l + d) = (h + l)/2 + |d - (h - l)/2|, so for each task of the heavy
    bin the best partner is the light bin's task whose weight is nearest w_a - (h - l)/2: a
    sorted search, O(n log n) in memory O(n), not all pairs."""
    hi, lo = int(np.argmax(loads)), int(np.argmin(loads))
    h, l = loads[hi], loads[lo]
    gap = h - l
    if gap <= 0:
        return False
    a, b = np.asarray(bins[hi]), np.asarray(bins[lo], dtype=np.int64)
    never = np.iinfo(np.int64).max

    def value(d):  # the pair's new max; only 0 < d < gap lowers it (and the sum of squares)
        return np.where((d > 0) & (d < gap), np.maximum(h - d, l + d), never)

    wa = w[a]
    options, partners = [value(wa)], [np.full(len(a), -1)]  # moves of one task
    if len(b):
        order = np.argsort(w[b], kind="stable")
        wb = w[b][order]
        k = np.searchsorted(wb, wa - gap / 2)
        near = np.stack([np.clip(k - 1, 0, len(b) - 1), np.clip(k, 0, len(b) - 1)])
        swap = value(wa[None, :] - wb[near])
        pick = np.argmin(swap, axis=0)
        columns = np.arange(len(a))
        options.append(swap[pick, columns])
        partners.append(b[order[near[pick, columns]]])
    after, partner = np.concatenate(options), np.concatenate(partners)
    best = int(np.argmin(after))
    if after[best] >= h:
        return False
    give, take = int(a[best % len(a)]), int(partner[best])
    bins[hi].remove(give)
    bins[lo].append(give)
    loads[hi] -= w[give]
    loads[lo] += w[give]
    if take >= 0:
        bins[lo].remove(take)
        bins[hi].append(take)
        loads[lo] -= w[take]
        loads[hi] += w[take]
    return True
