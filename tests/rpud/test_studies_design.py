"""L27(3^13): orthogonality, the standard table, and the documented column assignment."""
from __future__ import annotations

import itertools

import numpy as np

from rpud.studies import design as D


def test_l27_every_pair_of_columns_is_balanced():
    a = D.l27()
    assert a.shape == (27, 13)
    for j in range(13):
        assert np.bincount(a[:, j], minlength=3).tolist() == [9, 9, 9]
    for i, j in itertools.combinations(range(13), 2):
        counts = np.zeros((3, 3), int)
        np.add.at(counts, (a[:, i], a[:, j]), 1)
        assert (counts == 3).all(), (i + 1, j + 1, counts)


def test_l27_matches_the_standard_table_rows():
    # rows 1, 10 and 27 of Taguchi's standard L27 (levels 1..3), e.g. Roy, "A Primer on the
    # Taguchi Method", appendix; typed from the table, not produced by the generator
    a = D.l27() + 1
    assert a[0].tolist() == [1] * 13
    assert a[9].tolist() == [2, 1, 2, 3, 1, 2, 3, 1, 2, 3, 1, 2, 3]
    assert a[26].tolist() == [3, 3, 2, 1, 3, 2, 1, 2, 1, 3, 1, 3, 2]


def test_interaction_table_of_the_basic_columns():
    # standard L27 interaction table: (1,2) -> 3,4; (1,5) -> 6,7; (2,5) -> 8,11
    assert D.interaction_columns(1, 2) == (3, 4)
    assert D.interaction_columns(1, 5) == (6, 7)
    assert D.interaction_columns(2, 5) == (8, 11)


def test_interaction_columns_carry_exactly_the_cell_means():
    # a pure A x B interaction w[lA, lB] (zero row and column means) must show up in the two
    # interaction columns and nowhere else among the assigned main-effect columns
    a = D.l27()
    w = np.array([[1.0, -2.0, 1.0], [-2.0, 4.0, -2.0], [1.0, -2.0, 1.0]])
    y = w[a[:, 0], a[:, 1]]
    def ss(col):
        return 9 * sum((y[a[:, col - 1] == l].mean() - y.mean()) ** 2 for l in range(3))
    inter = sum(ss(c) for c in D.interaction_columns(1, 2))
    assert np.isclose(inter, np.sum((y - y.mean()) ** 2))
    for col in D.COLUMNS.values():
        assert ss(col) < 1e-12


def test_column_assignment_keeps_main_effects_off_the_kept_interactions():
    D.check_assignment()
    assert D.COLUMNS == {"A": 1, "B": 2, "C": 5, "D": 9, "E": 10}
    cols = [c for pair in D.interaction_map().values() for c in pair]
    assert len(set(cols)) == 6 and not set(cols) & set(D.COLUMNS.values())
    assert D.empty_columns() == [12, 13]
    al = D.aliases()
    assert al["AxB"] == [] and al["AxC"] == [] and al["BxC"] == []
    assert any("(E)" in s for s in al["AxD"])      # the documented price of 27 runs
