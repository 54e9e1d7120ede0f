"""Connectivity expansion pinned to IQR (docs/iqr.md §4.1–4.3, §11.3–11.4).

Hand-computed answers first, then a slow pure-Python port of IQR's loops
(``ClsFEConnection::calculateArbPattern`` and ``ClsTopologyRect/Sparse``) that the vectorised
:func:`expand` must equal exactly, checked with Hypothesis over random small systems.
"""

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from neurosim.errors import BuildError
from neurosim.types.connectivity import (
    ArbAll,
    ArbEllipse,
    ArbEllipseWindow,
    ArbRandom,
    ArbRect,
    ArbRectWindow,
    PatternAllToAll,
    PatternForeach,
    PatternMapped,
    PatternOneToOne,
    PatternTuples,
    Synapses,
    ellipse_cells,
    expand,
    rect_cells,
)
from neurosim.types.registry import ARBORIZATIONS, PATTERNS
from neurosim.types.topology import Topology

R = Topology.rect


def run(pattern, pp, arb, ap, src, tgt, seed=0) -> Synapses:
    return expand(pattern, pp, arb, ap, src, tgt, np.random.default_rng(seed))


def triples(s: Synapses):
    return list(zip(s.pre.tolist(), s.post.tolist(), s.dist.tolist(), strict=True))


def cells(fn, cx, cy, w, h):
    pair, x, y = fn(np.array([cx], float), np.array([cy], float), float(w), float(h))
    assert (pair == 0).all()
    return list(zip(x.tolist(), y.tolist(), strict=True))


# =============================================================================================
# Registry and parameter models
# =============================================================================================


def test_registered_names():
    assert {"mapped", "foreach", "tuples", "one_to_one", "all_to_all"} <= set(PATTERNS.names())
    assert {"rect", "ellipse", "rect_window", "ellipse_window", "random", "all"} <= set(
        ARBORIZATIONS.names()
    )
    assert PATTERNS.get("mapped") is PatternMapped and ARBORIZATIONS.get("all") is ArbAll


def test_param_defaults_are_iqrs():
    m = PatternMapped.Params()
    assert m.mode == "center" and m.source.kind == "all" and m.target.kind == "all"
    r = ArbRect.Params()
    assert (r.width, r.height, r.direction, r.initialization_probability) == (1, 1, "RF", 1.0)
    w = ArbRectWindow.Params()
    assert (w.inner_width, w.inner_height, w.outer_width, w.outer_height) == (0, 0, 1, 1)
    assert ArbRandom.Params().count == 1
    assert ArbEllipse.Params().width == 1


@pytest.mark.parametrize(
    "cls,data",
    [
        (ArbRect, {"width": 0}),
        (ArbEllipse, {"height": 0}),
        (ArbRectWindow, {"inner_width": -1}),
        (ArbEllipseWindow, {"outer_width": 0}),
        (ArbRandom, {"count": -1}),
        (ArbAll, {"initialization_probability": 1.5}),
        (ArbAll, {"initialization_probability": -0.1}),
        (ArbRect, {"direction": "XF"}),
        (ArbRect, {"widht": 3}),
        (PatternMapped, {"mode": "some"}),
        (PatternMapped, {"source": {"points": [[1, 1]]}}),
        (PatternMapped, {"source": {"region": [0, 1, 1, 1]}}),
        (PatternMapped, {"source": {"region": [1, 1, 1]}}),
        (PatternForeach, {"source": {"points": []}}),
        (PatternForeach, {"source": {"points": [[1, 0]]}}),
        (PatternForeach, {"source": {"points": [[1, 2, 3]]}}),
        (PatternForeach, {"source": {"region": [1, 1, 1, 1], "points": [[1, 1]]}}),
        (PatternForeach, {"source": "everything"}),
        (PatternForeach, {"source": {}}),
        (PatternForeach, {"source": 3}),
        (PatternTuples, {"tuples": []}),
        (PatternTuples, {}),
        (PatternTuples, {"tuples": [{"source": [[1, 1]]}]}),
        (PatternOneToOne, {"x": 1}),
        (PatternAllToAll, {"source": "all"}),
    ],
)
def test_params_reject_bad_values(cls, data):
    with pytest.raises(ValidationError):
        cls.Params.model_validate(data)


def test_params_from_yaml_in_strict_mode_and_round_trip():
    # the spec layer validates with strict=True: YAML lists must be accepted
    cases = [
        (PatternMapped, {"mode": "center", "source": "all", "target": {"region": [1, 2, 3, 4]}}),
        (PatternForeach, {"source": {"points": [[1, 1], [2, 1]]}, "target": "all"}),
        (PatternTuples, {"tuples": [{"source": [[1, 1]], "target": [[2, 1], [3, 1]]}]}),
        (ArbRect, {"width": 3, "height": 1, "direction": "RF", "initialization_probability": 1}),
        (ArbRectWindow, {"inner_width": 1, "outer_width": 3, "direction": "PF"}),
    ]
    for cls, data in cases:
        p = cls.Params.model_validate(data, strict=True)
        dumped = p.model_dump()
        for k, v in data.items():
            assert dumped[k] == v
        assert cls.Params.model_validate(dumped, strict=True) == p


def test_mapped_rejects_points_with_a_hint():
    with pytest.raises(ValidationError, match="foreach"):
        PatternMapped.Params.model_validate({"source": {"points": [[1, 1]]}})


def test_expand_accepts_mappings_and_none():
    s = run(PatternForeach, {"source": "all"}, ArbRect, None, R(2, 1), R(1, 1))
    assert s.pre.tolist() == [0, 1]
    with pytest.raises(BuildError, match="arborization 'rect'"):
        run(PatternForeach, None, ArbRect, {"width": 0}, R(2, 1), R(1, 1))


# =============================================================================================
# Cell sets (§4.3)
# =============================================================================================


def test_rect_1x1_at_integer_centre_is_one_cell():
    assert cells(rect_cells, 3, 2, 1, 1) == [(3, 2)]


def test_rect_1x1_at_half_integer_centre_is_2x2_x_outermost():
    assert cells(rect_cells, 1.5, 1.5, 1, 1) == [(1, 1), (1, 2), (2, 1), (2, 2)]


def test_rect_even_width_at_integer_centre_spans_w_plus_one():
    got = cells(rect_cells, 5, 5, 2, 2)
    assert got == [(x, y) for x in (4, 5, 6) for y in (4, 5, 6)]
    assert len(cells(rect_cells, 5, 5, 4, 1)) == 5


def test_rect_width_zero():
    assert cells(rect_cells, 4, 4, 0, 0) == [(4, 4)]
    assert cells(rect_cells, 4.5, 4, 0, 0) == []


def test_rect_3x1_and_non_integer_centre():
    assert cells(rect_cells, 2, 1, 3, 1) == [(1, 1), (2, 1), (3, 1)]
    # x in [ceil(0.75), floor(3.75)] = [1, 3]; y in [ceil(0.25), floor(1.25)] = [1, 1]
    assert cells(rect_cells, 2.25, 0.75, 3, 1) == [(1, 1), (2, 1), (3, 1)]


def test_ellipse_sizes():
    assert len(cells(ellipse_cells, 5, 5, 3, 3)) == 9
    assert cells(ellipse_cells, 5, 5, 3, 3) == cells(rect_cells, 5, 5, 3, 3)
    five = cells(ellipse_cells, 5, 5, 5, 5)
    assert len(five) == 21
    # columns 3 and 7 have η = 1.5 (3 cells), 4..6 have η >= 2.29 (5 cells)
    assert [sum(1 for x, _ in five if x == c) for c in range(3, 8)] == [3, 5, 5, 5, 3]


def test_ellipse_2x2_at_integer_centre_is_a_cross():
    assert cells(ellipse_cells, 5, 5, 2, 2) == [(4, 5), (5, 4), (5, 5), (5, 6), (6, 5)]


def test_ellipse_width_zero_is_empty_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert cells(ellipse_cells, 5, 5, 0, 3) == []
        assert cells(ellipse_cells, 5, 5, 0, 0) == []


def test_ellipse_xi_is_measured_from_the_middle_of_the_integer_range():
    # 1x2 at (1.25, 3): x in [ceil(0.75), floor(1.75)] = [1]; its middle is 1, so ξ = 0 and
    # η = b = 1: y in [2, 4]. (Measured from c_x, ξ = -0.25 would give y = 3 only.)
    assert cells(ellipse_cells, 1.25, 3, 1, 2) == [(1, 2), (1, 3), (1, 4)]


def window(cls, cx, cy, **p):
    pair, x, y = cls.cells(
        cls.Params(**p), np.array([cx], float), np.array([cy], float), R(9, 9), None
    )
    return list(zip(x.tolist(), y.tolist(), strict=True))


def test_rect_window():
    # default inner 0x0 removes the centre at a lattice point ...
    got = window(ArbRectWindow, 5, 5, outer_width=3, outer_height=3)
    assert len(got) == 8 and (5, 5) not in got
    assert got == [c for c in cells(rect_cells, 5, 5, 3, 3) if c != (5, 5)]
    # ... and nothing at a half-integer centre
    assert window(ArbRectWindow, 2.5, 2.5, outer_width=2, outer_height=2) == [
        (2, 2),
        (2, 3),
        (3, 2),
        (3, 3),
    ]
    ring = window(ArbRectWindow, 5, 5, outer_width=5, outer_height=5, inner_width=3, inner_height=3)
    assert len(ring) == 16 and all(max(abs(x - 5), abs(y - 5)) == 2 for x, y in ring)
    assert (
        window(ArbRectWindow, 5, 5, outer_width=3, outer_height=3, inner_width=4, inner_height=4)
        == []
    )


def test_ellipse_window():
    assert len(window(ArbEllipseWindow, 5, 5, outer_width=5, outer_height=5)) == 21
    ring = window(
        ArbEllipseWindow, 5, 5, outer_width=5, outer_height=5, inner_width=3, inner_height=3
    )
    assert len(ring) == 12
    assert set(ring) == set(cells(ellipse_cells, 5, 5, 5, 5)) - set(
        cells(ellipse_cells, 5, 5, 3, 3)
    )
    # inner width 0 removes nothing; inner height 0 removes the centre row of the inner x-range
    assert len(window(ArbEllipseWindow, 5, 5, outer_width=5, outer_height=5, inner_height=3)) == 21
    line = window(ArbEllipseWindow, 5, 5, outer_width=5, outer_height=5, inner_width=3)
    assert len(line) == 18 and not {(4, 5), (5, 5), (6, 5)} & set(line)


# =============================================================================================
# PatternMapped (§4.2)
# =============================================================================================


def test_mapped_2_to_4_center_rf():
    # projection points 1.5 and 3.5; the post cells are rint: 2 and 4
    s = run(PatternMapped, {}, ArbRect, {}, R(2, 1), R(4, 1))
    assert triples(s) == [(0, 1, 0.0), (1, 3, 0.0)]


def test_mapped_2_to_4_center_pf():
    # 1x1 around (1.5, 1) in the target: x in [1, 2], y = 1, each 0.5 away
    s = run(PatternMapped, {}, ArbRect, {"direction": "PF"}, R(2, 1), R(4, 1))
    assert triples(s) == [(0, 0, 0.5), (0, 1, 0.5), (1, 2, 0.5), (1, 3, 0.5)]


def test_mapped_2_to_4_all():
    # round(2) = 2 wide rectangles around 1.5 and 3.5: [1, 2] and [3, 4]
    s = run(PatternMapped, {"mode": "all"}, ArbRect, {}, R(2, 1), R(4, 1))
    assert triples(s) == [(0, 0, 0.0), (0, 1, 0.0), (1, 2, 0.0), (1, 3, 0.0)]


def test_mapped_4_to_2_center():
    # the source is larger: source points 1.5 and 3.5, iteration over the target
    rf = run(PatternMapped, {}, ArbRect, {}, R(4, 1), R(2, 1))
    assert triples(rf) == [(0, 0, 0.5), (1, 0, 0.5), (2, 1, 0.5), (3, 1, 0.5)]
    pf = run(PatternMapped, {}, ArbRect, {"direction": "PF"}, R(4, 1), R(2, 1))
    assert triples(pf) == [(1, 0, 0.0), (3, 1, 0.0)]  # pre = rint(1.5) = 2, rint(3.5) = 4


def test_mapped_4_to_2_all():
    s = run(PatternMapped, {"mode": "all"}, ArbRect, {}, R(4, 1), R(2, 1))
    assert triples(s) == [(0, 0, 0.0), (1, 0, 0.0), (2, 1, 0.0), (3, 1, 0.0)]


def test_mapped_3_to_6_and_6_to_3():
    s = run(PatternMapped, {}, ArbRect, {}, R(3, 1), R(6, 1))
    assert triples(s) == [(0, 1, 0.0), (1, 3, 0.0), (2, 5, 0.0)]
    s = run(PatternMapped, {"mode": "all"}, ArbRect, {}, R(3, 1), R(6, 1))
    assert s.pre.tolist() == [0, 0, 1, 1, 2, 2] and s.post.tolist() == [0, 1, 2, 3, 4, 5]
    s = run(PatternMapped, {}, ArbRect, {"direction": "PF"}, R(3, 1), R(6, 1))
    assert s.post.tolist() == [0, 1, 2, 3, 4, 5] and set(s.dist.tolist()) == {0.5}
    s = run(PatternMapped, {}, ArbRect, {}, R(6, 1), R(3, 1))
    assert s.pre.tolist() == [0, 1, 2, 3, 4, 5] and s.post.tolist() == [0, 0, 1, 1, 2, 2]


def test_mapped_2_to_3_non_integer_ratio():
    # r = 1.5: X = 1.25, 2.75 -> rint 1, 3
    s = run(PatternMapped, {}, ArbRect, {}, R(2, 1), R(3, 1))
    assert triples(s) == [(0, 0, 0.0), (1, 2, 0.0)]
    # round(1.5) = 2 wide: [ceil(0.25), floor(2.25)] = [1, 2] and [2, 3]
    s = run(PatternMapped, {"mode": "all"}, ArbRect, {}, R(2, 1), R(3, 1))
    assert s.pre.tolist() == [0, 0, 1, 1] and s.post.tolist() == [0, 1, 1, 2]


def test_mapped_2d_2x2_to_4x4():
    s = run(PatternMapped, {}, ArbRect, {}, R(2, 2), R(4, 4))
    # (1.5, 1.5) -> (2, 2); (3.5, 1.5) -> (4, 2); (1.5, 3.5) -> (2, 4); (3.5, 3.5) -> (4, 4)
    assert s.post.tolist() == [5, 7, 13, 15]
    s = run(PatternMapped, {"mode": "all"}, ArbRect, {}, R(2, 2), R(4, 4))
    assert len(s) == 16
    assert sorted(s.post[s.pre == 3].tolist()) == [10, 11, 14, 15]
    s = run(PatternMapped, {}, ArbRect, {"direction": "PF"}, R(2, 2), R(4, 4))
    assert s.post[s.pre == 0].tolist() == [0, 4, 1, 5]  # 2x2 block, x outermost
    assert np.allclose(s.dist, math.sqrt(0.5))


def test_mapped_equal_sizes_is_one_to_one():
    s = run(PatternMapped, {}, ArbRect, {}, R(3, 2), R(3, 2))
    assert triples(s) == [(i, i, 0.0) for i in range(6)]
    s = run(PatternMapped, {"mode": "all"}, ArbRect, {}, R(3, 2), R(3, 2))
    assert triples(s) == [(i, i, 0.0) for i in range(6)]


def test_mapped_equal_areas_different_shapes():
    # 2x3 -> 3x2: equal sizes go to the "target larger" branch: r = (3/2, 2/3);
    # X = 1.25, 2.75 -> 1, 3; Y = 0.83, 1.5, 2.17 -> 1, 2, 2
    s = run(PatternMapped, {}, ArbRect, {}, R(2, 3), R(3, 2))
    assert s.pre.tolist() == [0, 1, 2, 3, 4, 5]
    assert s.post.tolist() == [0, 2, 3, 5, 3, 5]


def test_mapped_into_region_with_offset():
    # target region [3, 1, 4, 1]: X = (k - 1/2)·2 + 1/2 + 2 = 3.5, 5.5 -> cells 4, 6
    s = run(PatternMapped, {"target": {"region": [3, 1, 4, 1]}}, ArbRect, {}, R(2, 1), R(8, 1))
    assert triples(s) == [(0, 3, 0.0), (1, 5, 0.0)]


def test_mapped_into_2d_region_with_offsets():
    p = {"target": {"region": [2, 3, 4, 4]}}
    # X = 2.5, 4.5 (offset 1) and Y = 3.5, 5.5 (offset 2); rint -> x 2, 4 and y 4, 6
    s = run(PatternMapped, p, ArbRect, {}, R(2, 2), R(6, 6))
    assert s.post.tolist() == [19, 21, 31, 33]
    s = run(PatternMapped, p, ArbRect, {"direction": "PF"}, R(2, 2), R(6, 6))
    assert s.post[s.pre == 0].tolist() == [13, 19, 14, 20]  # (2,3) (2,4) (3,3) (3,4)


def test_mapped_from_larger_source_region():
    # source region [2, 1, 4, 1] (4 cells) onto 2: source points 2.5, 4.5
    s = run(PatternMapped, {"source": {"region": [2, 1, 4, 1]}}, ArbRect, {}, R(6, 1), R(2, 1))
    assert triples(s) == [(1, 0, 0.5), (2, 0, 0.5), (3, 1, 0.5), (4, 1, 0.5)]


def test_mapped_iterated_region_is_relative_to_its_first_cell():
    # source region x = 2, 3 onto a 4-wide target: x' = 1, 2 -> X = 1.5, 3.5 -> cells 2, 4
    s = run(PatternMapped, {"source": {"region": [2, 1, 2, 1]}}, ArbRect, {}, R(4, 1), R(4, 1))
    assert triples(s) == [(1, 1, 0.0), (2, 3, 0.0)]


def test_mapped_uses_the_shifted_region():
    # [7, 1, 4, 1] overhangs an 8-wide group: xstart becomes 5, so X = 5.5, 7.5 -> 6, 8
    s = run(PatternMapped, {"target": {"region": [7, 1, 4, 1]}}, ArbRect, {}, R(2, 1), R(8, 1))
    assert s.post.tolist() == [5, 7]


# =============================================================================================
# Sub-populations (§4.1), Foreach, Tuples, one_to_one, all_to_all
# =============================================================================================


def foreach_src(sub, topo):
    """Source cells a foreach sub-population selects (target: one cell)."""
    return run(PatternForeach, {"source": sub}, ArbRect, {}, topo, R(1, 1)).pre.tolist()


def test_region_is_row_major():
    assert foreach_src({"region": [2, 2, 2, 2]}, R(4, 3)) == [5, 6, 9, 10]


def test_region_shift_and_shrink():
    assert foreach_src({"region": [5, 1, 4, 1]}, R(6, 1)) == [2, 3, 4, 5]  # xstart -> 3
    assert foreach_src({"region": [1, 1, 10, 1]}, R(6, 1)) == list(range(6))  # width -> 6
    # both axes: [3, 3, 3, 3] on 4x4 -> x, y in 2..4
    got = foreach_src({"region": [3, 3, 3, 3]}, R(4, 4))
    assert got == [(y - 1) * 4 + x - 1 for y in (2, 3, 4) for x in (2, 3, 4)]
    assert foreach_src({"region": [2, 1, 3, 9]}, R(4, 2)) == [1, 2, 3, 5, 6, 7]


def test_region_starting_outside_is_an_error():
    with pytest.raises(BuildError, match="starts outside the group"):
        foreach_src({"region": [7, 1, 1, 1]}, R(6, 1))
    with pytest.raises(BuildError, match="starts outside the group"):
        foreach_src({"region": [1, 3, 1, 1]}, R(6, 2))


def test_point_list_in_index_order_with_repeats_collapsed():
    assert foreach_src({"points": [[3, 1], [1, 1], [3, 1], [2, 2]]}, R(3, 2)) == [0, 2, 4]


def test_point_list_drops_points_beyond_the_group():
    with pytest.warns(UserWarning, match=r"dropped 2 point.*\(4, 1\)"):
        assert foreach_src({"points": [[4, 1], [2, 1], [1, 3]]}, R(3, 2)) == [1]
    with pytest.warns(UserWarning), pytest.raises(BuildError, match="none of them"):
        foreach_src({"points": [[4, 1]]}, R(3, 2))


def test_foreach_is_the_product_source_outermost():
    s = run(
        PatternForeach,
        {"source": {"points": [[1, 1], [2, 1]]}, "target": {"region": [2, 1, 2, 1]}},
        ArbRect,
        {},
        R(2, 1),
        R(3, 1),
    )
    assert list(zip(s.pre.tolist(), s.post.tolist(), strict=True)) == [
        (0, 1),
        (0, 2),
        (1, 1),
        (1, 2),
    ]


def test_foreach_with_larger_arborization_adds_synapses_per_pair():
    # RF rect 3x1 around each source cell of a 3-wide group: 2 + 3 + 2 synapses per target
    s = run(PatternForeach, {}, ArbRect, {"width": 3}, R(3, 1), R(2, 1))
    assert len(s) == 14
    # pairs (1,1)->(1,1), (1,1)->(2,1), ...; around x = 1 the cells 0 (outside), 1, 2
    assert triples(s)[:4] == [(0, 0, 0.0), (1, 0, 1.0), (0, 1, 0.0), (1, 1, 1.0)]


def test_tuples_keep_order_and_repeats():
    p = {
        "tuples": [
            {"source": [[1, 1]], "target": [[2, 1], [3, 1]]},
            {"source": [[2, 1], [2, 1]], "target": [[1, 1]]},
        ]
    }
    s = run(PatternTuples, p, ArbRect, {}, R(3, 1), R(3, 1))
    assert list(zip(s.pre.tolist(), s.post.tolist(), strict=True)) == [
        (0, 1),
        (0, 2),
        (1, 0),
        (1, 0),
    ]


def test_tuples_drop_points_and_empty_tuples():
    p = {
        "tuples": [
            {"source": [[1, 1], [5, 1]], "target": [[2, 1]]},
            {"source": [[1, 1]], "target": [[9, 9]]},
        ]
    }
    with pytest.warns(UserWarning):
        s = run(PatternTuples, p, ArbRect, {}, R(3, 1), R(3, 1))
    assert triples(s) == [(0, 1, 0.0)]
    with pytest.warns(UserWarning), pytest.raises(BuildError, match="no tuple"):
        run(PatternTuples, {"tuples": [p["tuples"][1]]}, ArbRect, {}, R(3, 1), R(3, 1))


def test_one_to_one_matches_indices_across_shapes():
    s = run(PatternOneToOne, {}, ArbRect, {}, R(8, 1), R(2, 4))
    assert s.pre.tolist() == list(range(8)) and s.post.tolist() == list(range(8))
    assert s.dist.tolist() == [0.0] * 8
    with pytest.raises(BuildError, match="equal size"):
        run(PatternOneToOne, {}, ArbRect, {}, R(3, 1), R(2, 1))


def test_all_to_all_is_foreach_all_by_all():
    a = run(PatternAllToAll, None, ArbRect, None, R(3, 2), R(2, 2))
    b = run(PatternForeach, {}, ArbRect, {}, R(3, 2), R(2, 2))
    assert triples(a) == triples(b)
    assert a.pre.tolist() == [i for i in range(6) for _ in range(4)]
    assert a.post.tolist() == list(range(4)) * 6


# =============================================================================================
# Direction, order, wrap, sparse
# =============================================================================================


def test_rf_versus_pf():
    one = {"source": {"points": [[1, 1]]}}
    # RF: the 3x1 arborization lies in the 1-cell source: one synapse per target cell
    rf = run(PatternForeach, one, ArbRect, {"width": 3}, R(1, 1), R(5, 1))
    assert rf.pre.tolist() == [0] * 5 and rf.post.tolist() == [0, 1, 2, 3, 4]
    # PF: around every target cell in the target: 2 + 3 + 3 + 3 + 2
    pf = run(PatternForeach, one, ArbRect, {"width": 3, "direction": "PF"}, R(1, 1), R(5, 1))
    assert len(pf) == 13 and pf.post.tolist()[:5] == [0, 1, 0, 1, 2]


def test_synapse_order_is_pair_then_cell_with_x_outermost():
    p = {"source": {"points": [[1, 1]]}, "target": {"points": [[3, 3]]}}
    s = run(
        PatternForeach, p, ArbRect, {"width": 3, "height": 3, "direction": "PF"}, R(1, 1), R(5, 5)
    )
    assert s.post.tolist() == [6, 11, 16, 7, 12, 17, 8, 13, 18]


def test_cylinder_wrap_x_with_unwrapped_distances():
    src = R(5, 1, wrap_x=True)
    s = run(PatternOneToOne, {}, ArbRect, {"width": 3}, src, R(5, 1))
    # around (1, 1): x = 0, 1, 2 -> 0 wraps to 5, still 1 away
    assert triples(s)[:3] == [(4, 0, 1.0), (0, 0, 0.0), (1, 0, 1.0)]
    assert len(s) == 15
    plain = run(PatternOneToOne, {}, ArbRect, {"width": 3}, R(5, 1), R(5, 1))
    assert triples(plain)[:2] == [(0, 0, 0.0), (1, 0, 1.0)] and len(plain) == 13


def test_cylinder_wrap_y_and_both():
    s = run(PatternOneToOne, {}, ArbRect, {"height": 3}, R(1, 4, wrap_y=True), R(1, 4))
    assert triples(s)[:3] == [(3, 0, 1.0), (0, 0, 0.0), (1, 0, 1.0)]
    p = {"source": {"points": [[1, 1]]}, "target": {"points": [[1, 1]]}}
    s = run(PatternForeach, p, ArbRect, {"width": 3, "height": 3}, R(3, 3, True, True), R(1, 1))
    assert len(s) == 9 and s.pre[0] == 8 and s.dist[0] == pytest.approx(math.sqrt(2))


def test_cylinder_wrap_is_a_single_wrap():
    p = {"source": {"points": [[2, 1]]}}
    s = run(PatternForeach, p, ArbRect, {"width": 11}, R(3, 1, wrap_x=True), R(1, 1))
    # x in [-3, 7]: -3 -> 0 and 7 -> 4 stay outside after one wrap
    assert s.pre.tolist() == [0, 1, 2] * 3
    assert s.dist.tolist() == [4.0, 3.0, 2.0, 1.0, 0.0, 1.0, 2.0, 3.0, 4.0]


def test_sparse_arborization_keeps_sites_in_arborization_order():
    tgt = Topology.sparse([[1, 1], [3, 1], [2, 2]])
    s = run(PatternForeach, {}, ArbRect, {"width": 3, "height": 3, "direction": "PF"}, R(1, 1), tgt)
    r2 = math.sqrt(2)
    assert triples(s) == [
        (0, 0, 0.0),
        (0, 2, r2),  # around (1, 1)
        (0, 2, r2),
        (0, 1, 0.0),  # around (3, 1)
        (0, 0, r2),
        (0, 2, 0.0),
        (0, 1, r2),  # around (2, 2)
    ]


def test_mapped_onto_sparse_drops_pairs_without_a_cell():
    # target sites x = 1, 3, 4: rint(1.5) = 2 is not a site, rint(3.5) = 4 is
    tgt = Topology.sparse([[1, 1], [3, 1], [4, 1]])
    s = run(PatternMapped, {}, ArbRect, {}, R(2, 1), tgt)
    assert triples(s) == [(1, 2, 0.0)]


def test_sparse_region_and_points():
    t = Topology.sparse([[1, 1], [3, 1], [2, 2], [3, 2]])
    assert foreach_src({"region": [2, 1, 2, 2]}, t) == [1, 2, 3]
    with pytest.warns(UserWarning, match="not sites"):
        assert foreach_src({"points": [[2, 1], [3, 2]]}, t) == [3]
    with pytest.raises(BuildError, match="holds no cell"):
        foreach_src({"region": [2, 1, 1, 1]}, t)


def test_arb_all_is_every_cell_with_distances_to_the_centre():
    s = run(PatternForeach, {"target": {"points": [[1, 1]]}}, ArbAll, {}, R(2, 2), R(1, 1))
    assert s.pre.tolist() == [0, 1, 2, 3] * 4
    assert s.dist.tolist()[:4] == [0.0, 1.0, 1.0, pytest.approx(math.sqrt(2))]
    sp = Topology.sparse([[5, 5], [2, 3]])
    s = run(
        PatternForeach, {"source": {"points": [[1, 1]]}}, ArbAll, {"direction": "PF"}, R(1, 1), sp
    )
    assert s.post.tolist() == [0, 1, 0, 1]


# =============================================================================================
# Randomness: initialization_probability and ArbRandom
# =============================================================================================


def fraction_kept(p, n=200_000, seed=1):
    big = R(500, n // 500)
    one = {"source": {"points": [[1, 1]]}, "target": {"points": [[1, 1]]}}
    s = run(
        PatternForeach,
        one,
        ArbAll,
        {"initialization_probability": p, "direction": "PF"},
        R(1, 1),
        big,
        seed,
    )
    return len(s) / n


def test_initialization_probability_statistics():
    # keep if rint(100 U) <= 100 p: P = (100 p + 0.5) / 100 for integral 100 p
    assert fraction_kept(0.5) == pytest.approx(0.505, abs=0.004)
    assert fraction_kept(0.0) == pytest.approx(0.005, abs=0.001)  # p = 0 keeps ~0.5 %
    assert fraction_kept(1.0) == 1.0
    # IQR's float quirk: 0.29 * 100 = 28.999999999999996, so r <= 28: P = 0.285
    assert fraction_kept(0.29) == pytest.approx(0.285, abs=0.004)


def test_probability_one_draws_nothing():
    rng = np.random.default_rng(5)
    expand(PatternAllToAll, None, ArbRect, None, R(3, 3), R(3, 3), rng)
    assert rng.random() == np.random.default_rng(5).random()


def test_initialization_probability_is_reproducible_per_seed():
    a = run(
        PatternAllToAll, None, ArbAll, {"initialization_probability": 0.3}, R(5, 5), R(4, 1), seed=9
    )
    b = run(
        PatternAllToAll, None, ArbAll, {"initialization_probability": 0.3}, R(5, 5), R(4, 1), seed=9
    )
    assert triples(a) == triples(b)


def test_random_count_distinct_cells_per_pair():
    s = run(PatternAllToAll, None, ArbRandom, {"count": 5}, R(10, 1), R(30, 1), seed=3)
    assert len(s) == 30 * 10 * 5
    for k in range(300):
        chunk = s.pre[k * 5 : (k + 1) * 5]
        assert len(set(chunk.tolist())) == 5
    assert set(s.post[:5].tolist()) == {0}


def test_random_count_n_is_a_permutation_and_count_zero_is_empty():
    s = run(PatternAllToAll, None, ArbRandom, {"count": 7}, R(7, 1), R(3, 1), seed=2)
    for k in range(21):
        assert sorted(s.pre[k * 7 : (k + 1) * 7].tolist()) == list(range(7))
    assert len(run(PatternAllToAll, None, ArbRandom, {"count": 0}, R(7, 1), R(3, 1))) == 0


def test_random_count_above_group_size_is_an_error():
    with pytest.raises(BuildError, match="exceeds the group size 7"):
        run(PatternAllToAll, None, ArbRandom, {"count": 8}, R(7, 1), R(3, 1))


def test_random_end_cells_are_half_as_likely():
    # count 1 of 5 cells: rint(4 U) -> P = 1/8, 1/4, 1/4, 1/4, 1/8
    big = run(PatternAllToAll, None, ArbRandom, {"count": 1}, R(5, 1), R(200, 200), seed=4)
    freq = np.bincount(big.pre, minlength=5) / (5 * 40000)
    assert freq == pytest.approx([1 / 8, 1 / 4, 1 / 4, 1 / 4, 1 / 8], abs=0.005)


def test_random_distances_are_to_the_centre():
    s = run(
        PatternForeach,
        {"target": {"points": [[1, 1]]}, "source": {"points": [[2, 2]]}},
        ArbRandom,
        {"count": 9},
        R(3, 3),
        R(1, 1),
    )
    xy = R(3, 3).coords()[s.pre]
    assert np.allclose(s.dist, np.hypot(xy[:, 0] - 2, xy[:, 1] - 2))


# =============================================================================================
# Reference: a direct port of IQR's loops, pair by pair, in pure Python
# =============================================================================================


class RefError(Exception):
    pass


def ref_all(topo):
    if topo.points is not None:
        return [tuple(p) for p in topo.points.tolist()]
    return [(x, y) for y in range(1, topo.height + 1) for x in range(1, topo.width + 1)]


def ref_index(topo, x, y):
    if topo.points is not None:
        pts = ref_all(topo)
        return pts.index((x, y)) if (x, y) in pts else -1
    if 1 <= x <= topo.width and 1 <= y <= topo.height:
        return (y - 1) * topo.width + x - 1
    return -1


def ref_rect(cx, cy, w, h):
    out = []
    fx = math.ceil(-w / 2.0 + cx)
    while fx <= math.floor(w / 2.0 + cx):
        fy = math.ceil(-h / 2.0 + cy)
        while fy <= math.floor(h / 2.0 + cy):
            out.append((fx, fy))
            fy += 1
        fx += 1
    return out


def ref_ellipse(cx, cy, w, h):
    out = []
    fa, fb = w / 2.0, h / 2.0
    lo, hi = math.ceil(-w / 2.0 + cx), math.floor(w / 2.0 + cx)
    for fx in range(lo, hi + 1):
        fxx = fx - lo - (hi - lo) / 2.0
        try:
            yp = math.sqrt(fb**2 - (fxx**2 * fb**2) / fa**2)
        except (ZeroDivisionError, ValueError):
            continue  # NaN in C: the y loop does not run
        for fy in range(math.ceil(-yp + cy), math.floor(yp + cy) + 1):
            out.append((fx, fy))
    return out


def ref_subpop(sub, topo, allow_points=True):
    kind = sub if isinstance(sub, str) else next(iter(sub))
    if kind == "all":
        return ref_all(topo), topo.width, topo.height, 0, 0
    if kind == "region":
        xs, ys, w, h = sub["region"]
        if xs > topo.width or ys > topo.height:
            raise RefError("region outside")
        if xs - 1 + w > topo.width:
            xs = topo.width - w + 1
            if xs < 1:
                xs, w = 1, topo.width
        if ys - 1 + h > topo.height:
            ys = topo.height - h + 1
            if ys < 1:
                ys, h = 1, topo.height
        box = [(x, y) for y in range(ys, ys + h) for x in range(xs, xs + w)]
        pts = box if topo.points is None else [p for p in ref_all(topo) if p in box]
        if not pts:
            raise RefError("empty region")
        return pts, w, h, xs - 1, ys - 1
    wanted = [tuple(p) for p in sub["points"]]
    pts = [c for c in ref_all(topo) if c in wanted]  # AndLists(all cells, list)
    if not pts:
        raise RefError("empty list")
    return pts, topo.width, topo.height, 0, 0


def ref_pairs(kind, pp, src, tgt):
    if kind == "mapped":
        sp, sw, sh, sox, soy = ref_subpop(pp.get("source", "all"), src)
        tp, tw, th, tox, toy = ref_subpop(pp.get("target", "all"), tgt)
        ball = pp.get("mode", "center") == "all"
        out = []
        if sw * sh > tw * th:
            fw, fh = sw / tw, sh / th
            x0, y0 = tp[0]
            for xt, yt in tp:
                X = ((xt - x0 + 1 - 0.5) * fw) + 0.5 + sox
                Y = ((yt - y0 + 1 - 0.5) * fh) + 0.5 + soy
                if ball:
                    for c in ref_rect(X, Y, float(round(fw)), float(round(fh))):
                        if src.points is None or ref_index(src, *c) >= 0:
                            out.append((c, (xt, yt)))
                else:
                    out.append(((X, Y), (xt, yt)))
        else:
            fw, fh = tw / sw, th / sh
            x0, y0 = sp[0]
            for xs, ys in sp:
                X = ((xs - x0 + 1 - 0.5) * fw) + 0.5 + tox
                Y = ((ys - y0 + 1 - 0.5) * fh) + 0.5 + toy
                if ball:
                    for c in ref_rect(X, Y, float(round(fw)), float(round(fh))):
                        if tgt.points is None or ref_index(tgt, *c) >= 0:
                            out.append(((xs, ys), c))
                else:
                    out.append(((xs, ys), (X, Y)))
        return out
    if kind == "foreach":
        sp = ref_subpop(pp.get("source", "all"), src)[0]
        tp = ref_subpop(pp.get("target", "all"), tgt)[0]
        return [(s, t) for s in sp for t in tp]
    if kind == "tuples":
        out = []
        for tup in pp["tuples"]:
            s = [tuple(p) for p in tup["source"] if ref_index(src, *p) >= 0]
            t = [tuple(p) for p in tup["target"] if ref_index(tgt, *p) >= 0]
            out += [(a, b) for a in s for b in t]
        if not out:
            raise RefError("no tuples")
        return out
    if kind == "one_to_one":
        if src.size != tgt.size:
            raise RefError("sizes")
        return list(zip(ref_all(src), ref_all(tgt), strict=True))
    return [(s, t) for s in ref_all(src) for t in ref_all(tgt)]


def ref_expand(kind, pp, arb, ap, src, tgt, rng):
    pairs = ref_pairs(kind, pp, src, tgt)
    pf = ap.get("direction", "RF") == "PF"
    home = tgt if pf else src
    rows = []  # (centre, fixed index)
    for s, t in pairs:
        centre, end, other = (t, s, src) if pf else (s, t, tgt)
        fixed = ref_index(other, round(end[0]), round(end[1]))  # round() is half-even
        if fixed >= 0:
            rows.append((centre, fixed))
    n = home.size
    if arb == "random":
        count = ap.get("count", 1)
        if count > n:
            raise RefError("count")
        lists = [[] for _ in rows]
        seen = [set() for _ in rows]
        active = [i for i in range(len(rows)) if count > 0]
        while active:
            draws = [i for i in active for _ in range(count - len(lists[i]))]
            for i in draws:
                v = round(rng.random() * (n - 1))
                if v not in seen[i]:
                    seen[i].add(v)
                    lists[i].append(v)
            active = [i for i in active if len(lists[i]) < count]
        allc = ref_all(home) if home.points is not None else None
    out = []
    cands = []
    for k, ((cx, cy), fixed) in enumerate(rows):
        if arb == "rect":
            cs = ref_rect(cx, cy, float(ap.get("width", 1)), float(ap.get("height", 1)))
        elif arb == "ellipse":
            cs = ref_ellipse(cx, cy, float(ap.get("width", 1)), float(ap.get("height", 1)))
        elif arb in ("rect_window", "ellipse_window"):
            f = ref_rect if arb == "rect_window" else ref_ellipse
            outer = f(cx, cy, float(ap.get("outer_width", 1)), float(ap.get("outer_height", 1)))
            inner = f(cx, cy, float(ap.get("inner_width", 0)), float(ap.get("inner_height", 0)))
            cs = [c for c in outer if c not in inner]  # XOrLists
        elif arb == "random":
            cs = [
                allc[v] if allc else ((v % home.width) + 1, v // home.width + 1) for v in lists[k]
            ]
        else:
            cs = ref_all(home)
        if home.points is not None:
            cs = [c for c in cs if ref_index(home, *c) >= 0]
        cands += [(cx, cy, fixed, c) for c in cs]
    p = ap.get("initialization_probability", 1.0)
    for cx, cy, fixed, (x, y) in cands:
        if p < 1.0 and not round(rng.random() * 100.0) <= p * 100.0:
            continue
        dist = math.sqrt((cx - x) ** 2 + (cy - y) ** 2)
        if home.points is None:
            if home.wrap_x:
                x = x if x <= home.width else x - home.width
                x = x if x > 0 else home.width + x
            if home.wrap_y:
                y = y if y <= home.height else y - home.height
                y = y if y > 0 else home.height + y
        idx = ref_index(home, x, y)
        if idx < 0:
            continue
        out.append((fixed, idx, dist) if pf else (idx, fixed, dist))
    return out


PATTERN_CLS = {
    "mapped": PatternMapped,
    "foreach": PatternForeach,
    "tuples": PatternTuples,
    "one_to_one": PatternOneToOne,
    "all_to_all": PatternAllToAll,
}
ARB_CLS = {
    "rect": ArbRect,
    "ellipse": ArbEllipse,
    "rect_window": ArbRectWindow,
    "ellipse_window": ArbEllipseWindow,
    "random": ArbRandom,
    "all": ArbAll,
}


@st.composite
def topologies(draw):
    if draw(st.booleans()):
        return Topology.rect(
            draw(st.integers(1, 6)),
            draw(st.integers(1, 5)),
            draw(st.booleans()),
            draw(st.booleans()),
        )
    x0, y0 = draw(st.integers(1, 3)), draw(st.integers(1, 2))
    grid = [(x, y) for y in range(y0, y0 + 4) for x in range(x0, x0 + 5)]
    sites = draw(st.lists(st.sampled_from(grid), min_size=1, max_size=12, unique=True))
    return Topology.sparse(sites)


@st.composite
def topology_pairs(draw):
    src = draw(topologies())
    # self-connections (and equal sizes for one_to_one) a third of the time
    return src, (src if draw(st.integers(0, 2)) == 0 else draw(topologies()))


# mostly inside the groups, sometimes beyond (dropped points, shifted or rejected regions)
point = st.tuples(st.integers(1, 7), st.integers(1, 6)).map(list)
region = st.tuples(st.integers(1, 4), st.integers(1, 3), st.integers(1, 7), st.integers(1, 5)).map(
    list
)


@st.composite
def subpops(draw, allow_points=True):
    kinds = ["all", "region"] + (["points"] if allow_points else [])
    kind = draw(st.sampled_from(kinds))
    if kind == "all":
        return "all"
    if kind == "region":
        return {"region": draw(region)}
    return {"points": draw(st.lists(point, min_size=1, max_size=5))}


@st.composite
def patterns(draw):
    kind = draw(
        st.sampled_from(
            ["mapped", "mapped", "foreach", "foreach", "tuples", "one_to_one", "all_to_all"]
        )
    )
    if kind == "mapped":
        pp = {
            "mode": draw(st.sampled_from(["center", "all"])),
            "source": draw(subpops(False)),
            "target": draw(subpops(False)),
        }
    elif kind == "foreach":
        pp = {"source": draw(subpops()), "target": draw(subpops())}
    elif kind == "tuples":
        tup = st.fixed_dictionaries(
            {
                "source": st.lists(point, min_size=1, max_size=3),
                "target": st.lists(point, min_size=1, max_size=3),
            }
        )
        pp = {"tuples": draw(st.lists(tup, min_size=1, max_size=3))}
    else:
        pp = {}
    return kind, pp


@st.composite
def arborizations(draw):
    kind = draw(st.sampled_from(sorted(ARB_CLS)))
    ap = {
        "direction": draw(st.sampled_from(["RF", "PF"])),
        "initialization_probability": draw(st.sampled_from([1.0, 1.0, 0.5, 0.0])),
    }
    size = st.integers(1, 5)
    if kind in ("rect", "ellipse"):
        ap.update(width=draw(size), height=draw(size))
    elif kind in ("rect_window", "ellipse_window"):
        inner = st.integers(0, 4)
        ap.update(
            inner_width=draw(inner),
            inner_height=draw(inner),
            outer_width=draw(size),
            outer_height=draw(size),
        )
    elif kind == "random":
        ap["count"] = draw(st.integers(0, 8))
    return kind, ap


@settings(max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(topology_pairs(), patterns(), arborizations(), st.integers(0, 2**32 - 1))
def test_vectorised_expand_equals_the_reference_loops(groups, pat, arb, seed):
    (src, tgt), (pkind, pp), (akind, ap) = groups, pat, arb
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            want = ref_expand(pkind, pp, akind, ap, src, tgt, np.random.default_rng(seed))
        except RefError:
            with pytest.raises(BuildError):
                run(PATTERN_CLS[pkind], pp, ARB_CLS[akind], ap, src, tgt, seed)
            return
        got = run(PATTERN_CLS[pkind], pp, ARB_CLS[akind], ap, src, tgt, seed)
    assert got.pre.dtype == np.int64 and got.post.dtype == np.int64
    assert got.dist.dtype == np.float64
    assert triples(got) == want  # exact, including float distances and order


def test_reference_agrees_on_a_larger_mapped_case():
    # a fixed mid-size case the random search may not reach: 5x4 -> 9x7 region, ellipse PF
    pp = {"mode": "all", "target": {"region": [2, 2, 8, 6]}}
    ap = {"width": 3, "height": 4, "direction": "PF", "initialization_probability": 0.5}
    src, tgt = R(5, 4), R(9, 7, wrap_x=True)
    want = ref_expand("mapped", pp, "ellipse", ap, src, tgt, np.random.default_rng(11))
    got = run(PatternMapped, pp, ArbEllipse, ap, src, tgt, seed=11)
    assert len(want) > 50 and triples(got) == want
