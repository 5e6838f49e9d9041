"""Cell-list neighbour search (chips.kernels.neighbours) against brute force over all pairs:
the list must hold exactly the pairs with |x_i - x_j| < r_i + r_j + skin (module docstring of
the kernel), each once (half list) or in both rows (full list)."""
import numpy as np
import pytest

from chips.kernels import neighbours as kn


def _cloud(n=300, seed=3):
    """Polydisperse spheres in a flat box (uneven cell occupancy, empty cells, clipped edges)."""
    rng = np.random.default_rng(seed)
    x = rng.uniform([0.0, 0.0, 0.0], [4e-3, 3e-3, 1e-3], size=(n, 3))
    r = rng.uniform(0.05e-3, 0.2e-3, size=n)
    return x, r


def _brute(x, r, skin):
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    cut = r[:, None] + r[None, :] + skin
    i, j = np.nonzero((d < cut) & ~np.eye(x.shape[0], dtype=bool))
    return {(a, b) for a, b in zip(i.tolist(), j.tolist())}


def _listed(perm, rowptr, nbr):
    """The listed (row, partner) pairs in the input numbering."""
    out = []
    for i in range(rowptr.size - 1):
        for k in range(rowptr[i], rowptr[i + 1]):
            out.append((int(perm[i]), int(perm[nbr[k]])))
    return out


@pytest.mark.parametrize("skin", [0.0, 0.05e-3])
@pytest.mark.parametrize("cell_factor", [1.0, 3.0])
def test_full_list_equals_brute_force(skin, cell_factor):
    x, r = _cloud()
    cell = cell_factor * (2 * r.max() + skin)
    perm, rowptr, nbr = kn.sorted_list(x, r, skin, cell, False)
    got = _listed(perm, rowptr, nbr)
    assert len(got) == len(set(got))            # no slot listed twice
    assert set(got) == _brute(x, r, skin)


@pytest.mark.parametrize("skin", [0.0, 0.05e-3])
def test_half_list_holds_each_pair_once(skin):
    x, r = _cloud(seed=4)
    perm, rowptr, nbr = kn.sorted_list(x, r, skin, 2 * r.max() + skin, True)
    got = _listed(perm, rowptr, nbr)
    unordered = [tuple(sorted(p)) for p in got]
    assert len(unordered) == len(set(unordered))
    assert {tuple(sorted(p)) for p in _brute(x, r, skin)} == set(unordered)
    # rows hold only later partners (in the sorted order: j > i)
    for i in range(rowptr.size - 1):
        assert np.all(nbr[rowptr[i]:rowptr[i + 1]] > i)


def test_sorted_by_cell_and_capped_grid():
    """The particles come out sorted by cell; a grid over the cap on cells (a far outlier)
    is coarsened and still lists every pair."""
    x, r = _cloud(n=120, seed=5)
    x[0] = [1.0, 1.0, 1.0]      # 1 m away: ~1e13 cells of 0.4 mm
    perm, rowptr, nbr = kn.sorted_list(x, r, 0.0, 2 * r.max(), False)
    assert set(_listed(perm, rowptr, nbr)) == _brute(x, r, 0.0)
    lo, inv_cell, dims = kn.build_cells(x, 2 * r.max())
    assert np.prod(dims) <= 1 << 24
    keys = np.empty(x.shape[0], dtype=np.int64)
    kn.cell_keys(x[perm], lo[0], lo[1], lo[2], inv_cell, *(int(d) for d in dims), keys)
    assert np.all(np.diff(keys) >= 0)


def test_counting_sort_is_the_stable_argsort():
    """sort_by_cell gives the order of a stable sort of the cell keys, the cell offsets of a
    histogram, and the sorted copies of x and r."""
    x, r = _cloud(n=300, seed=7)
    x[::7] = x[3]               # ties: several particles in one cell keep their input order
    lo, inv_cell, dims = kn.build_cells(x, 2 * r.max())
    d = [int(v) for v in dims]
    keys = np.empty(x.shape[0], dtype=np.int64)
    kn.cell_keys(x, lo[0], lo[1], lo[2], inv_cell, *d, keys)
    perm = np.empty(x.shape[0], dtype=np.int64)
    cellstart = np.empty(int(np.prod(d)) + 1, dtype=np.int64)
    xs, rs = np.empty_like(x), np.empty_like(r)
    kn.sort_by_cell(x, r, lo[0], lo[1], lo[2], inv_cell, *d, cellstart, perm, xs, rs)
    assert np.array_equal(perm, np.argsort(keys, kind="stable"))
    assert np.array_equal(np.diff(cellstart), np.bincount(keys, minlength=cellstart.size - 1))
    assert np.array_equal(xs, x[perm]) and np.array_equal(rs, r[perm])


def test_gather_state_is_fancy_indexing():
    rng = np.random.default_rng(3)
    n = 50
    perm = rng.permutation(n).astype(np.int64)
    vec = [rng.normal(size=(n, 3)) for _ in range(5)]
    sca = [rng.normal(size=n), rng.integers(0, 3, n).astype(np.int32)] + \
        [rng.normal(size=n) for _ in range(4)] + [np.arange(n, dtype=np.int64)]
    out = kn.gather_state(perm, *vec, *sca)
    for a, b in zip(out, vec + sca):
        assert a.dtype == b.dtype and np.array_equal(a, b[perm])
    hist = np.zeros((6, 6))
    hist[1, 5] = -1e-9
    hist[4, 0] = 2.0
    touch = np.empty(6, dtype=np.uint8)
    kn.touched_slots(hist, touch)
    assert touch.tolist() == [0, 1, 0, 0, 1, 0]
