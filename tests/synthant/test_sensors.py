"""Pure sensing functions against hand-computed answers (synthant.sensors)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from synthant import sensors as S

R = 0.04
DEG = math.pi / 180


def one_circle_camera(d, bearing, heading=0.0, radius=R, pixels=180):
    """Camera image of one landmark at distance d and egocentric bearing, robot at origin."""
    dirs = S.world_directions(S.unit_vectors(S.pixel_angles(pixels)), heading)
    a = heading + bearing
    c = np.array([[d * math.cos(a), d * math.sin(a)]])
    key = S.ray_circle_key(0.0, 0.0, dirs, c, np.array([radius]))
    return S.camera_image(key, np.zeros((0, pixels)), np.array([0.5]))


# --------------------------------------------------------------------------- angles


def test_wrap_angle_scalar_and_array():
    assert S.wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert S.wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert S.wrap_angle(math.pi) == pytest.approx(math.pi)
    a = S.wrap_angle(np.array([0.0, 2 * math.pi + 0.1, -7.0]))
    np.testing.assert_allclose(a, [0.0, 0.1, -7.0 + 2 * math.pi])


def test_pixel_angles_cover_the_circle_symmetrically():
    a = S.pixel_angles(180)
    assert a.shape == (180,)
    np.testing.assert_allclose(np.diff(a), 2 * DEG)
    assert a[0] == pytest.approx(-math.pi + DEG)
    assert a[89] == pytest.approx(-DEG) and a[90] == pytest.approx(DEG)  # straddle ahead
    np.testing.assert_allclose(a + a[::-1], 0.0, atol=1e-12)


# --------------------------------------------------------------------------- circles


def test_ray_circle_depth_straight_ahead_tangent_and_behind():
    dirs = S.unit_vectors([0.0, math.pi, math.asin(R / 1.0), math.asin(R / 1.0) + 1e-6])
    t = S.ray_circle_depth(0.0, 0.0, dirs, np.array([[1.0, 0.0]]), np.array([R]))
    assert t[0, 0] == pytest.approx(1.0 - R)
    assert t[0, 1] == np.inf  # behind
    assert t[0, 2] == pytest.approx(math.sqrt(1 - R * R), abs=1e-6)  # tangent point
    assert t[0, 3] == np.inf  # just past the tangent


@pytest.mark.parametrize("d, expected", [(0.5, 4), (0.3, 8), (0.1, 24)])
def test_landmark_ahead_covers_its_angular_width(d, expected):
    # half-width asin(R/d): 4.59 deg at 0.5 m (centres +-1, +-3), 7.66 deg at 0.3 m, 23.6 at 0.1
    lm, hue, occ = one_circle_camera(d, 0.0)
    covered = np.flatnonzero(lm)
    assert len(covered) == expected
    assert len(covered) == np.sum(np.abs(S.pixel_angles(180)) <= math.asin(R / d))
    np.testing.assert_array_equal(covered, np.arange(90 - expected // 2, 90 + expected // 2))
    np.testing.assert_array_equal(occ, lm)
    np.testing.assert_allclose(hue[covered], 0.5)
    assert hue.sum() == pytest.approx(0.5 * expected)


@settings(max_examples=200, deadline=None)
@given(d=st.floats(0.09, 3.0), bearing=st.floats(-math.pi, math.pi),
       heading=st.floats(-math.pi, math.pi))
def test_coverage_is_exactly_the_pixels_within_asin_r_over_d(d, bearing, heading):
    half = math.asin(R / d)
    off = np.abs(S.wrap_angle(S.pixel_angles(180) - bearing))
    if np.min(np.abs(off - half)) < 1e-7:  # a pixel centre on the boundary: ambiguous
        return
    lm, _, _ = one_circle_camera(d, bearing, heading)
    np.testing.assert_array_equal(lm.astype(bool), off <= half)


def test_nearer_landmark_occludes_farther_one():
    pixels = 180
    dirs = S.unit_vectors(S.pixel_angles(pixels))
    # far landmark straight ahead at 0.6 m (pixels at +-1, +-3 deg), near one at 0.4 m and
    # 6 deg to the left (covering 0.26 .. 11.7 deg): it hides the far one's left half
    centres = np.array([[0.6, 0.0], [0.4 * math.cos(6 * DEG), 0.4 * math.sin(6 * DEG)]])
    radii = np.array([R, R])
    key = S.ray_circle_key(0.0, 0.0, dirs, centres, radii)
    lm, hue, _ = S.camera_image(key, np.zeros((0, pixels)), np.array([0.25, 0.75]))
    far_alone = np.abs(S.pixel_angles(pixels)) <= math.asin(R / 0.6)
    near_alone = np.abs(S.pixel_angles(pixels) - 6 * DEG) <= math.asin(R / 0.4)
    np.testing.assert_array_equal(lm.astype(bool), far_alone | near_alone)
    np.testing.assert_allclose(hue[near_alone], 0.75)  # the near one wins where both are
    np.testing.assert_allclose(hue[far_alone & ~near_alone], 0.25)
    np.testing.assert_array_equal(np.flatnonzero(far_alone & ~near_alone), [88, 89])
    # the same landmark pair with exact depths gives the same image
    depth = S.ray_circle_depth(0.0, 0.0, dirs, centres, radii)
    lm2, hue2, _ = S.camera_image(depth, np.zeros((0, pixels)), np.array([0.25, 0.75]))
    np.testing.assert_array_equal(lm, lm2)
    np.testing.assert_array_equal(hue, hue2)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(0.01, 0.3)),
                min_size=2, max_size=6))
def test_occlusion_key_orders_disjoint_circles_like_depth(circles):
    c = np.array([[x, y] for x, y, _ in circles])
    r = np.array([rr for _, _, rr in circles])
    d = np.hypot(c[:, 0], c[:, 1])
    gaps = np.hypot(*(c[:, None] - c[None]).transpose(2, 0, 1)) - r[:, None] - r[None]
    np.fill_diagonal(gaps, 1.0)
    if (gaps <= 1e-6).any() or (d <= r + 1e-6).any():
        return  # only disjoint circles, origin outside all
    dirs = S.unit_vectors(np.linspace(-math.pi, math.pi, 721))
    key = S.ray_circle_key(0.0, 0.0, dirs, c, r)
    depth = S.ray_circle_depth(0.0, 0.0, dirs, c, r)
    np.testing.assert_array_equal(np.isinf(key), np.isinf(depth))
    hit = np.isfinite(depth).any(axis=0)
    np.testing.assert_array_equal(key.argmin(0)[hit], depth.argmin(0)[hit])


# --------------------------------------------------------------------------- segments, walls


SQUARE = [[1.0, -0.1], [1.2, -0.1], [1.2, 0.1], [1.0, 0.1]]


def test_polygon_edges_orient_counter_clockwise():
    a, b, owner = S.polygon_edges([SQUARE[::-1], SQUARE])
    e = b - a
    # signed area of each polygon from its edges is positive
    area = 0.5 * (a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1])
    assert area[owner == 0].sum() > 0 and area[owner == 1].sum() > 0
    assert e.shape == (8, 2)


def test_ray_hits_obstacle_front_face_at_known_distance():
    seg = S.Segments(*S.polygon_edges([SQUARE])[:2])
    dirs = S.unit_vectors([0.0, math.atan2(0.1, 1.0) - 1e-9, math.atan2(0.1, 1.0) + 1e-3,
                           math.pi, math.pi / 2])
    t = S.ray_segment_depth(0.0, 0.0, dirs, seg).min(axis=0)
    assert t[0] == pytest.approx(1.0)  # front face x = 1
    assert t[1] == pytest.approx(math.hypot(1.0, 0.1), rel=1e-6)  # the corner
    assert t[2] == np.inf  # just above the corner
    assert t[3] == np.inf and t[4] == np.inf  # away from it, parallel to faces


def test_back_faces_are_invisible_and_obstacle_occludes_landmark():
    pixels = 180
    dirs = S.unit_vectors(S.pixel_angles(pixels))
    seg = S.Segments(*S.polygon_edges([SQUARE])[:2])
    t_ob = S.ray_segment_depth(0.0, 0.0, dirs, seg)
    # only front faces hit: every finite depth is on the face x = 1 at y in [-0.1, 0.1]
    rows = np.isfinite(t_ob).any(axis=1)
    assert rows.sum() == 1
    behind = np.array([[2.0, 0.0]])  # a landmark hidden behind the block
    front = np.array([[0.5, 0.3]])  # one beside it, in front
    for centre, visible in ((behind, False), (front, True)):
        key = S.ray_circle_key(0.0, 0.0, dirs, centre, np.array([R]))
        lm, hue, occ = S.camera_image(key, t_ob, np.array([0.3]))
        assert bool(lm.any()) is visible
        block = np.abs(S.pixel_angles(pixels)) <= math.atan2(0.1, 1.0)
        assert occ[block].all()  # the block occupies its pixels, carrying no landmark
        assert not lm[block].any()


def test_box_depth_to_walls():
    dirs = S.unit_vectors([0.0, math.pi / 2, math.pi / 4, math.pi, -math.pi / 2])
    t = S.box_depth(1.0, 0.5, dirs, 3.0, 3.0)
    np.testing.assert_allclose(t, [2.0, 2.5, 2.0 * math.sqrt(2), 1.0, 0.5])
    # exactly axis-parallel rays (zero direction components) are handled
    t = S.box_depth(0.5, 0.25, np.array([[1.0, 0.0], [0.0, 1.0]]), 3.0, 1.2)
    np.testing.assert_allclose(t, [2.5, 0.95])


def test_proximity_values():
    r, rng = 0.035, 0.1
    d = np.array([r, r + 0.05, r + rng, r + 0.2, np.inf, 0.0])
    np.testing.assert_allclose(S.proximity_values(d, r, rng), [1.0, 0.5, 0.0, 0.0, 0.0, 1.0])


# --------------------------------------------------------------------------- odour, compass


def test_odour_concentration_at_known_points():
    f = (2.0, 1.0)
    pts = np.array([[2.0, 1.0], [2.25, 1.0], [2.0, 0.5], [0.0, 0.0]])
    c = S.odour_concentration(pts, f, 0.25)
    np.testing.assert_allclose(c, [1.0, math.exp(-0.5), math.exp(-2.0), math.exp(-5 / 0.125)])


def test_odour_sensors_left_and_right():
    pos = S.odour_sensor_positions(1.0, 1.0, 0.0, 0.03)
    np.testing.assert_allclose(pos, [[1.0, 1.03], [1.0, 0.97]])  # facing +x: left is +y
    pos = S.odour_sensor_positions(1.0, 1.0, math.pi / 2, 0.03, 0.01)
    np.testing.assert_allclose(pos, [[0.97, 1.01], [1.03, 1.01]], atol=1e-12)
    # the feeder to the robot's left smells stronger on the left
    left, right = S.odour_pair(1.0, 1.0, 0.0, 0.03, 0.0, 1.0, 1.3, 0.25)
    assert left > right
    np.testing.assert_allclose([left, right],
                               S.odour_concentration(S.odour_sensor_positions(
                                   1.0, 1.0, 0.0, 0.03), (1.0, 1.3), 0.25))


def test_step_length_is_displacement_on_heading():
    assert S.step_length(0.005, 0.0, 0.0) == pytest.approx(0.005)
    assert S.step_length(0.0, 0.005, 0.0) == pytest.approx(0.0)  # sliding sideways
    assert S.step_length(-0.003, 0.0, 0.0) == pytest.approx(-0.003)  # reversing
    assert S.step_length(0.003, 0.004, math.atan2(4, 3)) == pytest.approx(0.005)


def test_discs_touch():
    assert S.discs_touch((0.0, 0.0), 0.035, (0.085, 0.0), 0.05)
    assert not S.discs_touch((0.0, 0.0), 0.035, (0.0851, 0.0), 0.05)
