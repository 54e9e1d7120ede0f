"""Topology: IQR's 1-based row-major rectangles and sorted sparse site lists (docs/iqr.md §1.3)."""

import numpy as np
import pytest

from neurosim.errors import BuildError
from neurosim.types.topology import Topology


def test_rect_coords_are_one_based_row_major():
    t = Topology.rect(3, 2)
    assert t.size == 6
    assert t.coords().tolist() == [[1, 1], [2, 1], [3, 1], [1, 2], [2, 2], [3, 2]]
    assert not t.is_sparse


def test_rect_index_is_y_minus_one_times_w_plus_x_minus_one():
    t = Topology.rect(4, 3)
    x, y = np.meshgrid(np.arange(1, 5), np.arange(1, 4))
    assert np.array_equal(t.index_of(x, y), (y - 1) * 4 + x - 1)
    assert np.array_equal(t.index_of(t.coords()[:, 0], t.coords()[:, 1]), np.arange(12))


def test_rect_index_of_outside_or_non_integral_is_minus_one():
    t = Topology.rect(4, 3)
    got = t.index_of([0, 5, 1, 1, 2.0, 2.5, np.nan], [1, 1, 0, 4, 2.0, 1, 1])
    assert got.tolist() == [-1, -1, -1, -1, 5, -1, -1]
    assert got.dtype == np.int64
    assert t.index_of(2, 3).shape == ()
    assert int(t.index_of(2, 3)) == 9


def test_index_of_does_not_wrap():
    # Wrapping belongs to the arborization step only (docs/iqr.md §4.3).
    t = Topology.rect(4, 3, wrap_x=True, wrap_y=True)
    assert t.index_of([0, 5], [1, 4]).tolist() == [-1, -1]


@pytest.mark.parametrize("w,h", [(0, 1), (1, 0), (-2, 3), (1.5, 2)])
def test_rect_needs_positive_integer_sizes(w, h):
    with pytest.raises(BuildError):
        Topology.rect(w, h)


def test_rect_accepts_numpy_integers():
    t = Topology.rect(np.int64(3), np.int32(2))
    assert (t.width, t.height) == (3, 2) and type(t.width) is int


def test_sparse_sorts_by_iqr_key_which_is_row_major():
    t = Topology.sparse([[3, 2], [2, 1], [1, 3], [1, 2], [4, 1]])
    assert t.is_sparse
    assert t.coords().tolist() == [[2, 1], [4, 1], [1, 2], [3, 2], [1, 3]]
    assert t.size == 5
    # IQR's GUI reports the extents
    assert (t.width, t.height) == (4, 3)
    assert t.index_of([4, 1, 2, 3], [1, 3, 2, 1]).tolist() == [1, 4, -1, -1]


def test_sparse_with_offset_extents_and_lookup():
    t = Topology.sparse([[7, 5], [5, 4], [6, 5]])
    assert (t.width, t.height) == (3, 2)
    assert t.coords().tolist() == [[5, 4], [6, 5], [7, 5]]
    assert t.index_of([5, 6, 7, 1, 8], [4, 5, 5, 1, 5]).tolist() == [0, 1, 2, -1, -1]


def test_sparse_drops_non_positive_sites_with_a_warning():
    with pytest.warns(UserWarning, match="dropped 2 site"):
        t = Topology.sparse([[0, 1], [2, 2], [1, -1], [1, 1]])
    assert t.coords().tolist() == [[1, 1], [2, 2]]
    assert (t.width, t.height) == (2, 2)


def test_sparse_errors():
    with pytest.raises(BuildError, match="at least one site"):
        Topology.sparse([])
    with pytest.warns(UserWarning), pytest.raises(BuildError, match="at least one site"):
        Topology.sparse([[0, 0]])
    with pytest.raises(BuildError, match=r"\(2, 1\) is listed twice"):
        Topology.sparse([[2, 1], [1, 1], [2, 1]])
    with pytest.raises(BuildError, match="integers"):
        Topology.sparse([[1.5, 1]])
    with pytest.raises(BuildError, match="pairs"):
        Topology.sparse([1, 2, 3])


def test_sparse_cannot_wrap_and_direct_construction_must_be_canonical():
    pts = np.array([[1, 1], [2, 1]])
    assert Topology(2, 1, points=pts) == Topology.sparse(pts)
    with pytest.raises(BuildError, match="cannot wrap"):
        Topology(2, 1, wrap_x=True, points=pts)
    with pytest.raises(BuildError, match="Topology.sparse"):
        Topology(2, 1, points=pts[::-1])
    with pytest.raises(BuildError, match="Topology.sparse"):
        Topology(3, 1, points=pts)


def test_topologies_are_immutable_hashable_values():
    a = Topology.sparse([[1, 1], [3, 1]])
    b = Topology.sparse([[3, 1], [1, 1]])
    assert a == b and hash(a) == hash(b)
    assert a != Topology.rect(3, 1)
    assert Topology.rect(3, 1) == Topology.rect(3, 1)
    assert Topology.rect(3, 1) != Topology.rect(3, 1, wrap_x=True)
    assert len({a, b, Topology.rect(3, 1)}) == 2
    with pytest.raises(ValueError):
        a.points[0, 0] = 5
    with pytest.raises(ValueError):
        Topology.rect(2, 2).coords()[0, 0] = 5
    with pytest.raises(AttributeError):
        a.width = 4
    assert "sparse" in repr(a)
    assert repr(Topology.rect(2, 3, wrap_y=True)) == "Topology.rect(2, 3, wrap_y=True)"
