"""Neighbour search: cell list, half pair list with a skin, per-particle incidence.

A pair (i, j), i < j, is listed when the gap between the spheres is below the
skin, |x_j - x_i| < r_i + r_j + skin. The list stays valid until some particle
has moved more than skin / 2 since the build (two particles closing in by
skin / 2 each close the gap by the skin); radii may shrink meanwhile, never grow.

Cells have an edge of at least the largest cut-off, 2 r_max + skin, so that all
neighbours of a particle lie in the 27 cells around its own. Every loop writes
only its own slots and fills the lists in a fixed order (cell by cell, particle
index within a cell), so the lists do not depend on the number of threads.
"""

from __future__ import annotations


import numpy as np
from numba import njit, prange

#: At most this many cells per particle; a sparse cloud gets larger cells.
MAX_CELLS_PER_PARTICLE = 8


def cell_grid(x, cutoff_m):
    """Lower corner, cell edge and cell counts (3,) covering all particles."""
    lo = x.min(axis=0) if len(x) else np.zeros(3)
    hi = x.max(axis=0) if len(x) else np.zeros(3)
    edge = max(float(cutoff_m), 1e-12)
    while True:
        dims = np.maximum(np.floor((hi - lo) / edge).astype(np.int64) + 1, 1)
        if np.prod(dims) <= MAX_CELLS_PER_PARTICLE * max(len(x), 1):
            return lo, edge, dims
        edge *= 1.5


@njit(cache=True)
def cell_sort(x, lo, edge, dims):
    """Cell of each particle and a stable counting sort of particles by cell.

    Returns (cell (N,), order (N,), cell_start (ncells + 1,)); the particles of
    cell c are order[cell_start[c]:cell_start[c + 1]], in increasing index.
    """
    n = x.shape[0]
    ncells = dims[0] * dims[1] * dims[2]
    cell = np.empty(n, np.int64)
    count = np.zeros(ncells + 1, np.int64)
    for i in range(n):
        ix = min(int((x[i, 0] - lo[0]) / edge), dims[0] - 1)
        iy = min(int((x[i, 1] - lo[1]) / edge), dims[1] - 1)
        iz = min(int((x[i, 2] - lo[2]) / edge), dims[2] - 1)
        c = ix + dims[0] * (iy + dims[1] * iz)
        cell[i] = c
        count[c + 1] += 1
    for c in range(ncells):
        count[c + 1] += count[c]
    fill = count[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        order[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return cell, order, count


@njit(cache=True)
def _scan(i, x, radius, skin, cell, order, cell_start, dims, out_j, start):
    """Neighbours j > i of particle i; writes them from out_j[start] if out_j is
    not empty; returns how many."""
    c = cell[i]
    nxy = dims[0] * dims[1]
    cz = c // nxy
    cy = (c - cz * nxy) // dims[0]
    cx = c - cz * nxy - cy * dims[0]
    found = 0
    for kz in range(max(cz - 1, 0), min(cz + 2, dims[2])):
        for ky in range(max(cy - 1, 0), min(cy + 2, dims[1])):
            for kx in range(max(cx - 1, 0), min(cx + 2, dims[0])):
                cc = kx + dims[0] * (ky + dims[1] * kz)
                for q in range(cell_start[cc], cell_start[cc + 1]):
                    j = order[q]
                    if j <= i:
                        continue
                    cut = radius[i] + radius[j] + skin
                    dx = x[j, 0] - x[i, 0]
                    dy = x[j, 1] - x[i, 1]
                    dz = x[j, 2] - x[i, 2]
                    if dx * dx + dy * dy + dz * dz < cut * cut:
                        if out_j.shape[0] > 0:
                            out_j[start + found] = j
                        found += 1
    return found


@njit(parallel=True, cache=True)
def build_pairs(x, radius, skin, cell, order, cell_start, dims):
    """Half pair list (pair_i, pair_j), sorted by i, from a `cell_sort`."""
    n = x.shape[0]
    counts = np.zeros(n + 1, np.int64)
    none = np.zeros(0, np.int64)
    for i in prange(n):
        counts[i + 1] = _scan(i, x, radius, skin, cell, order, cell_start, dims, none, 0)
    for i in range(n):
        counts[i + 1] += counts[i]
    pair_i = np.empty(counts[n], np.int64)
    pair_j = np.empty(counts[n], np.int64)
    for i in prange(n):
        _scan(i, x, radius, skin, cell, order, cell_start, dims, pair_j, counts[i])
        for p in range(counts[i], counts[i + 1]):
            pair_i[p] = i
    return pair_i, pair_j


@njit(cache=True)
def build_incidence(n, pair_i, pair_j):
    """For each particle the pairs it is in, as CSR: (inc_start (n+1,), inc_pair,
    inc_sign), inc_sign +1 where it is the pair's first particle, -1 the second.

    A particle's pairs appear in increasing pair index: the gather sums them in
    this fixed order.
    """
    start = np.zeros(n + 1, np.int64)
    for p in range(pair_i.shape[0]):
        start[pair_i[p] + 1] += 1
        start[pair_j[p] + 1] += 1
    for i in range(n):
        start[i + 1] += start[i]
    fill = start[:-1].copy()
    inc = np.empty(start[n], np.int64)
    sign = np.empty(start[n])
    for p in range(pair_i.shape[0]):
        inc[fill[pair_i[p]]] = p
        sign[fill[pair_i[p]]] = 1.0
        fill[pair_i[p]] += 1
        inc[fill[pair_j[p]]] = p
        sign[fill[pair_j[p]]] = -1.0
        fill[pair_j[p]] += 1
    return start, inc, sign


@njit(parallel=True, cache=True)
def carry_history(new_to_old, pair_i, pair_j, old_inc_start, old_inc_pair, old_pair_i, old_pair_j,
                  old_hist, hist):
    """Copy the tangential history of pairs that survive a rebuild.

    new_to_old maps new particle indices to old ones (sorting, removal). A pair
    stored as (j, i) in the old list and as (i, j) in the new one has its history negated: the history
    is the displacement of the first particle relative to the second.
    """
    for p in prange(pair_i.shape[0]):
        a = new_to_old[pair_i[p]]
        b = new_to_old[pair_j[p]]
        hist[p, 0] = 0.0
        hist[p, 1] = 0.0
        hist[p, 2] = 0.0
        for k in range(old_inc_start[a], old_inc_start[a + 1]):
            q = old_inc_pair[k]
            if old_pair_i[q] == a and old_pair_j[q] == b:
                sign = 1.0
            elif old_pair_i[q] == b and old_pair_j[q] == a:
                sign = -1.0
            else:
                continue
            hist[p, 0] = sign * old_hist[q, 0]
            hist[p, 1] = sign * old_hist[q, 1]
            hist[p, 2] = sign * old_hist[q, 2]
            break


def pairs_brute_force(x, radius, skin):
    """Reference O(N^2) half list as a set of (i, j), i < j (for tests)."""
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=-1)
    cut = radius[:, None] + radius[None, :] + skin
    i, j = np.nonzero(np.triu(d < cut, k=1))
    return set(zip(i.tolist(), j.tolist()))


def max_cutoff(radius, skin):
    """Largest pair cut-off 2 r_max + skin [m]."""
    return 2.0 * float(radius.max()) + skin if len(radius) else skin


__all__ = ["cell_grid", "cell_sort", "build_pairs", "build_incidence", "carry_history",
           "pairs_brute_force", "max_cutoff"]
