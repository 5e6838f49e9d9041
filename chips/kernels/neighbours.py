"""Cell-list neighbour search with a skin (Verlet 1967; Allen & Tildesley 1987, s5.3).

A pair (i, j) is listed when |x_i - x_j| < r_i + r_j + skin. The list stays valid while no
particle has moved more than skin/2 since the build (then no unlisted pair can touch), so the
engine rebuilds only when max |x - x_build| > skin/2. At each rebuild the particles are re-sorted
by cell (cells are then contiguous in memory: cache-friendly pair loops) and the contact history
is carried from the old slots to the new ones (`remap_history`).

Lists are CSR: row i holds its partners in nbr[rowptr[i]:rowptr[i+1]] and the history of each
slot in hist[k]. `half` lists hold each pair once (j > i; one thread, Newton's third law);
`full` lists hold it in both rows (threads over rows without write conflicts).
"""
from __future__ import annotations

import math

import numpy as np

from .._jit import njit, pjit, prange


@njit
def cell_keys(x, lo0, lo1, lo2, inv_cell, n0, n1, n2, keys):
    """Linear cell index of each particle (x clipped into the grid)."""
    for i in range(x.shape[0]):
        c0 = min(max(int((x[i, 0] - lo0) * inv_cell), 0), n0 - 1)
        c1 = min(max(int((x[i, 1] - lo1) * inv_cell), 0), n1 - 1)
        c2 = min(max(int((x[i, 2] - lo2) * inv_cell), 0), n2 - 1)
        keys[i] = (c2 * n1 + c1) * n0 + c0


@njit
def _cell_of(x, i, lo0, lo1, lo2, inv_cell, n0, n1, n2):
    c0 = min(max(int((x[i, 0] - lo0) * inv_cell), 0), n0 - 1)
    c1 = min(max(int((x[i, 1] - lo1) * inv_cell), 0), n1 - 1)
    c2 = min(max(int((x[i, 2] - lo2) * inv_cell), 0), n2 - 1)
    return c0, c1, c2


@pjit
def scan_neighbours(x, r, skin, cellstart, lo0, lo1, lo2, inv_cell, n0, n1, n2, half, fill,
                    counts, rowptr, nbr):
    """The pair search of every particle (x must be sorted by cell; partners in ascending j):
    fill = False: counts[i] = number of partners of i; fill = True: the CSR partner array
    nbr[rowptr[i]:rowptr[i+1]] (rowptr from the counts)."""
    n = x.shape[0]
    for i in prange(n):
        c0, c1, c2 = _cell_of(x, i, lo0, lo1, lo2, inv_cell, n0, n1, n2)
        k = rowptr[i] if fill else 0
        for z in range(max(c2 - 1, 0), min(c2 + 2, n2)):
            for y in range(max(c1 - 1, 0), min(c1 + 2, n1)):
                base = (z * n1 + y) * n0
                a = cellstart[base + max(c0 - 1, 0)]
                b = cellstart[base + min(c0 + 2, n0)]
                for j in range(a, b):
                    if j == i or (half and j < i):
                        continue
                    d0 = x[i, 0] - x[j, 0]
                    d1 = x[i, 1] - x[j, 1]
                    d2 = x[i, 2] - x[j, 2]
                    cut = r[i] + r[j] + skin
                    if d0 * d0 + d1 * d1 + d2 * d2 < cut * cut:
                        if fill:
                            nbr[k] = j
                        k += 1
        if not fill:
            counts[i] = k


@pjit
def remap_history(rowptr, nbr, hist, old_rowptr, old_nbr, old_hist, perm, old_half):
    """Carry contact history into the new list. perm[new] = old index of a particle.
    The old list holds, for the pair of old indices (a, b), the history as seen from its row;
    seen from the other sphere the shear and rolling springs change sign."""
    n = rowptr.shape[0] - 1
    nh = hist.shape[1]
    for i in prange(n):
        oi = perm[i]
        for k in range(rowptr[i], rowptr[i + 1]):
            oj = perm[nbr[k]]
            if old_half and oj < oi:
                row = oj
                want = oi
                sign = -1.0
            else:
                row = oi
                want = oj
                sign = 1.0
            found = -1
            for q in range(old_rowptr[row], old_rowptr[row + 1]):
                if old_nbr[q] == want:
                    found = q
                    break
            if found >= 0:
                for c in range(nh):
                    hist[k, c] = sign * old_hist[found, c]
            else:
                for c in range(nh):
                    hist[k, c] = 0.0


def build_cells(x: np.ndarray, cell: float, max_cells: int = 1 << 24):
    """Grid over the particles' bounding box: (lo (3), inv_cell, dims (3)). The cell edge is
    enlarged if the box would need more than `max_cells` cells (memory stays bounded)."""
    lo = x.min(axis=0) - 1e-12
    hi = x.max(axis=0)
    span = np.maximum(hi - lo, cell)
    while np.prod(np.floor(span / cell) + 1.0) > max_cells:
        cell *= 2.0
    dims = (np.floor(span / cell) + 1.0).astype(np.int64)
    return lo, 1.0 / cell, dims


@njit
def sort_by_cell(x, r, lo0, lo1, lo2, inv_cell, n0, n1, n2, cellstart, perm, xs, rs):
    """Stable counting sort of the particles by linear cell index (`cell_keys`; the order of
    np.argsort(keys, kind="stable")): perm[new] = old index, cellstart[c] = first sorted
    particle of cell c (n0 n1 n2 + 1 prefix offsets), xs = x[perm], rs = r[perm]."""
    n = x.shape[0]
    nc = cellstart.shape[0] - 1
    keys = np.empty(n, dtype=np.int64)
    cell_keys(x, lo0, lo1, lo2, inv_cell, n0, n1, n2, keys)
    cellstart[:] = 0
    for i in range(n):
        cellstart[keys[i] + 1] += 1
    for c in range(nc):
        cellstart[c + 1] += cellstart[c]
    cursor = cellstart[:nc].copy()
    for i in range(n):
        k = keys[i]
        q = cursor[k]
        cursor[k] = q + 1
        perm[q] = i
        xs[q, 0] = x[i, 0]
        xs[q, 1] = x[i, 1]
        xs[q, 2] = x[i, 2]
        rs[q] = r[i]


def sorted_list(x: np.ndarray, r: np.ndarray, skin: float, cell: float, half: bool):
    """Sort the particles by cell and list their pairs (module docstring): returns (perm,
    rowptr, nbr), perm[new] = old index, the CSR list in the sorted order (of x[perm])."""
    n = x.shape[0]
    lo, inv_cell, dims = build_cells(x, cell)
    n0, n1, n2 = (int(d) for d in dims)
    perm = np.empty(n, dtype=np.int64)
    cellstart = np.empty(n0 * n1 * n2 + 1, dtype=np.int64)
    xs = np.empty((n, 3))
    rs = np.empty(n)
    sort_by_cell(x, r, lo[0], lo[1], lo[2], inv_cell, n0, n1, n2, cellstart, perm, xs, rs)
    counts = np.empty(n, dtype=np.int64)
    args = (xs, rs, skin, cellstart, lo[0], lo[1], lo[2], inv_cell, n0, n1, n2, half)
    rowptr = np.zeros(n + 1, dtype=np.int64)
    scan_neighbours(*args, False, counts, rowptr, np.zeros(0, dtype=np.int32))
    np.cumsum(counts, out=rowptr[1:])
    nbr = np.empty(int(rowptr[-1]), dtype=np.int32)
    scan_neighbours(*args, True, counts, rowptr, nbr)
    return perm, rowptr, nbr


@pjit
def gather_state(perm, x, v, w, f, t, r, mat, m, inv_m, inertia, inv_i, ids):
    """The particle state re-ordered by perm (new[i] = old[perm[i]]) in one parallel pass:
    (x, v, w, f, t, r, mat, m, inv_m, inertia, inv_i, ids)."""
    n = perm.shape[0]
    x2 = np.empty_like(x)
    v2 = np.empty_like(v)
    w2 = np.empty_like(w)
    f2 = np.empty_like(f)
    t2 = np.empty_like(t)
    r2 = np.empty_like(r)
    mat2 = np.empty_like(mat)
    m2 = np.empty_like(m)
    im2 = np.empty_like(inv_m)
    in2 = np.empty_like(inertia)
    ii2 = np.empty_like(inv_i)
    ids2 = np.empty_like(ids)
    for i in prange(n):
        o = perm[i]
        for d in range(3):
            x2[i, d] = x[o, d]
            v2[i, d] = v[o, d]
            w2[i, d] = w[o, d]
            f2[i, d] = f[o, d]
            t2[i, d] = t[o, d]
        r2[i] = r[o]
        mat2[i] = mat[o]
        m2[i] = m[o]
        im2[i] = inv_m[o]
        in2[i] = inertia[o]
        ii2[i] = inv_i[o]
        ids2[i] = ids[o]
    return x2, v2, w2, f2, t2, r2, mat2, m2, im2, in2, ii2, ids2


@pjit
def touched_slots(hist, touch):
    """touch[k] = 1 where slot k holds a non-zero history, else 0."""
    for k in prange(hist.shape[0]):
        on = 0
        for c in range(hist.shape[1]):
            if hist[k, c] != 0.0:
                on = 1
        touch[k] = on


@njit
def max_overlap_ratio(x, r, rowptr, nbr):
    """Largest overlap / smaller radius over the listed pairs, and the pair (i, j) where it is."""
    best = 0.0
    bi = -1
    bj = -1
    for i in range(x.shape[0]):
        for k in range(rowptr[i], rowptr[i + 1]):
            j = nbr[k]
            d0 = x[i, 0] - x[j, 0]
            d1 = x[i, 1] - x[j, 1]
            d2 = x[i, 2] - x[j, 2]
            ov = r[i] + r[j] - math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            q = ov / min(r[i], r[j])
            if q > best:
                best = q
                bi = i
                bj = j
    return best, bi, bj


@njit
def pairs_missing(x, r, rowptr, nbr, rowptr_ref, nbr_ref, half):
    """Number of touching pairs of the reference list (built now) absent from (rowptr, nbr)."""
    missing = 0
    for i in range(x.shape[0]):
        for k in range(rowptr_ref[i], rowptr_ref[i + 1]):
            j = nbr_ref[k]
            d0 = x[i, 0] - x[j, 0]
            d1 = x[i, 1] - x[j, 1]
            d2 = x[i, 2] - x[j, 2]
            rs = r[i] + r[j]
            if d0 * d0 + d1 * d1 + d2 * d2 >= rs * rs:
                continue
            a, b = (i, j) if (not half or i < j) else (j, i)
            ok = False
            for q in range(rowptr[a], rowptr[a + 1]):
                if nbr[q] == b:
                    ok = True
                    break
            if not ok:
                missing += 1
    return missing


@njit
def keep_inter_body(rowptr, nbr, own, keep):
    """keep[k] = partner of entry k belongs to another body; returns the kept count per row."""
    n = rowptr.shape[0] - 1
    counts = np.zeros(n, dtype=np.int64)
    for i in range(n):
        for k in range(rowptr[i], rowptr[i + 1]):
            ok = own[i] != own[nbr[k]]
            keep[k] = ok
            if ok:
                counts[i] += 1
    return counts
