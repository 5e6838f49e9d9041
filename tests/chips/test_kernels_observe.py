"""The observers' kernels (chips.kernels.observe) against the numpy code they replaced, written
out here as the reference: the same figures to the bit on random states (the summaries'
v_max_m_s and max_overlap_ratio and the crushing they may trigger keep their bits), and a
closed-form case (tests/chips/test_transport_resume.py checks `deepest_overlap` on one)."""
import math

import numpy as np
import pytest

from chips.scenes.transport import observe as O


def _numpy_overlaps(x, r, rowptr, nbr, live, r_hole, z_wall):
    n = r.size
    q = np.zeros(n)
    what = np.zeros(n, dtype=np.int8)
    rows = np.repeat(np.arange(n), np.diff(rowptr))
    if rows.size:
        cols = np.asarray(nbr, dtype=np.int64)
        d = np.sqrt(np.sum((x[rows] - x[cols]) ** 2, axis=1))
        delta = np.where(live[rows] & live[cols], r[rows] + r[cols] - d, 0.0)
        np.maximum.at(q, rows, delta / r[rows])
        np.maximum.at(q, cols, delta / r[cols])
    on_wall = (x[:, 2] >= z_wall[0]) & (x[:, 2] <= z_wall[1])
    for code, qc in ((1, (r - x[:, 2]) / r),
                     (2, np.where(on_wall, (np.hypot(x[:, 0], x[:, 1]) + r - r_hole) / r, 0.0))):
        deeper = qc > q
        q[deeper] = qc[deeper]
        what[deeper] = code
    q[~live] = 0.0
    return q, what


def _numpy_fastest(v, live):
    if not np.any(live):
        return 0.0, -1
    s = np.where(live, np.sqrt(np.sum(v ** 2, axis=1)), -1.0)
    k = int(np.argmax(s))
    return float(s[k]), k


@pytest.mark.parametrize("seed", range(6))
def test_kernels_equal_the_numpy_observers_to_the_bit(seed):
    rng = np.random.default_rng(seed)
    n = 300
    x = rng.uniform(-2e-3, 2e-3, (n, 3))
    x[:, 2] = rng.uniform(-1e-4, 3e-3, n)
    r = rng.uniform(1e-4, 4e-4, n)
    rowptr = np.zeros(n + 1, np.int64)
    np.cumsum(rng.integers(0, 6, n), out=rowptr[1:])
    nbr = rng.integers(0, n, rowptr[-1]).astype(np.int32)
    live = rng.uniform(size=n) > 0.2
    v = rng.normal(size=(n, 3))
    for zw in ((-math.inf, math.inf), (-1.0, 2e-3)):
        q, what = O.overlap_ratios(x, r, rowptr, nbr, live, 1.65e-3, zw)
        q_ref, what_ref = _numpy_overlaps(x, r, rowptr, nbr, live, 1.65e-3, zw)
        np.testing.assert_array_equal(q, q_ref)
        np.testing.assert_array_equal(what, what_ref)
        assert (what == 0).any() and (what == 1).any() and (what == 2).any()
    assert O.fastest(v, live) == _numpy_fastest(v, live)
    assert O.fastest(v, np.zeros(n, bool)) == (0.0, -1)


def test_two_touching_spheres_closed_form():
    """Radii 0.3 and 0.5 mm, centres 0.7 mm apart, high above the bottom and on the axis:
    overlap 0.1 mm, ratios 1/3 and 1/5 with "chip"; the first of two equal speeds wins."""
    x = np.array([[0.0, 0.0, 1.0e-2], [0.0, 0.0, 1.07e-2]])
    r = np.array([0.3e-3, 0.5e-3])
    live = np.ones(2, bool)
    q, what = O.overlap_ratios(x, r, np.array([0, 1, 1]), np.array([1], np.int32), live, 5e-3)
    assert q == pytest.approx([0.1 / 0.3, 0.1 / 0.5], rel=1e-9) and list(what) == [0, 0]
    assert O.fastest(np.array([[0.0, 3.0, 4.0], [5.0, 0.0, 0.0]]), live) == (5.0, 0)
