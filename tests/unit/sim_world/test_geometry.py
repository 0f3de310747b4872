import math

import numpy as np
import pytest

from sim_world.geometry import Circle, Geometry, Polygon, Wall, box


def test_distance_to_circle_outside_and_inside():
    geometry = Geometry.from_shapes([Circle([0.0, 0.0], 1.0)])
    np.testing.assert_allclose(geometry.distance([[3.0, 4.0], [0.5, 0.0], [0.0, 0.0]]), [4.0, -0.5, -1.0])


def test_distance_to_segment_interior_and_endpoint():
    geometry = Geometry.from_shapes([Wall([[0.0, 0.0], [4.0, 0.0]])])
    np.testing.assert_allclose(geometry.distance([[2.0, 3.0], [7.0, 4.0], [-1.0, 0.0], [1.0, 0.0]]),
                               [3.0, 5.0, 1.0, 0.0])


def test_distance_to_polygon_is_negative_inside():
    geometry = Geometry.from_shapes([box([0.0, 0.0], [4.0, 2.0])])
    np.testing.assert_allclose(geometry.distance([[0.0, 0.0], [1.5, 0.5], [5.0, 0.0], [5.0, 4.0]]),
                               [-1.0, -0.5, 3.0, 3.0 * math.sqrt(2.0)])


def test_rotated_box_corners():
    polygon = box([1.0, 2.0], [2.0, 1.0], math.pi / 2)
    np.testing.assert_allclose(np.sort(polygon.vertices_xy[:, 0]), [0.5, 0.5, 1.5, 1.5])
    np.testing.assert_allclose(np.sort(polygon.vertices_xy[:, 1]), [1.0, 1.0, 3.0, 3.0])


def test_inside_polygon_concave():
    l_shape = Polygon([[0, 0], [3, 0], [3, 1], [1, 1], [1, 3], [0, 3]])
    geometry = Geometry.from_shapes([l_shape])
    np.testing.assert_array_equal(geometry.inside_polygon([[0.5, 0.5], [2.0, 2.0], [0.5, 2.5], [2.5, 0.5]]),
                                  [True, False, True, True])


def test_empty_geometry_distance_and_raycast():
    geometry = Geometry.from_shapes([])
    assert np.all(np.isinf(geometry.distance([[1.0, 2.0]])))
    assert np.all(np.isinf(geometry.raycast([0.0, 0.0], [0.0, 1.0], 10.0)))
    assert not geometry.blocked([0.0, 0.0], [5.0, 5.0])


def test_raycast_circle_segment_polygon_and_no_hit():
    geometry = Geometry.from_shapes([
        Circle([5.0, 0.0], 1.0),                     # east: hit at 4
        Wall([[-1.0, 3.0], [1.0, 3.0]]),             # north: hit at 3
        box([-6.0, 0.0], [2.0, 2.0]),                # west: face at x = -5
    ])
    ranges = geometry.raycast([0.0, 0.0], [0.0, math.pi / 2, math.pi, -math.pi / 2], 20.0)
    np.testing.assert_allclose(ranges[:3], [4.0, 3.0, 5.0])
    assert math.isinf(ranges[3])


def test_raycast_oblique_hit_and_max_range():
    geometry = Geometry.from_shapes([Wall([[2.0, -10.0], [2.0, 10.0]])])
    ranges = geometry.raycast([0.0, 0.0], [math.pi / 4, math.pi / 3], 3.0)
    assert ranges[0] == pytest.approx(2.0 * math.sqrt(2.0))
    assert math.isinf(ranges[1])  # 4.0 m > max range 3.0 m


def test_raycast_from_inside_circle_reports_exit():
    geometry = Geometry.from_shapes([Circle([0.0, 0.0], 2.0)])
    assert geometry.raycast([1.0, 0.0], [0.0], 10.0)[0] == pytest.approx(1.0)


def test_with_circles_adds_moving_discs_only_to_the_copy():
    static = Geometry.from_shapes([Wall([[0.0, -1.0], [0.0, 1.0]])])
    moved = static.with_circles(np.array([[3.0, 0.0, 0.5]]))
    assert moved.distance([[3.0, 2.0]])[0] == pytest.approx(1.5)
    assert static.distance([[3.0, 2.0]])[0] == pytest.approx(math.hypot(3.0, 1.0))


def test_blocked_line_of_sight():
    geometry = Geometry.from_shapes([Wall([[2.0, -1.0], [2.0, 1.0]]), Circle([0.0, 5.0], 1.0)])
    assert geometry.blocked([0.0, 0.0], [4.0, 0.0])
    assert not geometry.blocked([0.0, 0.0], [1.9, 0.0])
    assert not geometry.blocked([0.0, 0.0], [4.0, 2.0 * 2.0])  # passes above the wall end (y = 2 at x = 2)
    assert geometry.blocked([-3.0, 5.0], [3.0, 5.0])
    assert not geometry.blocked([-3.0, 6.5], [3.0, 6.5])
    np.testing.assert_array_equal(geometry.blocked_pairs([0.0, 0.0], [[4.0, 0.0], [1.0, 0.0]]), [True, False])


def test_bad_input_is_rejected():
    geometry = Geometry.from_shapes([Circle([0.0, 0.0], 1.0)])
    with pytest.raises(ValueError, match="shape"):
        geometry.distance(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="finite"):
        geometry.distance([[np.nan, 0.0]])
    with pytest.raises(ValueError, match="max_range_m"):
        geometry.raycast([0.0, 0.0], [0.0], -1.0)
    with pytest.raises(ValueError, match="radius"):
        Circle([0.0, 0.0], -1.0)
    with pytest.raises(ValueError, match="zero area"):
        Polygon([[0, 0], [1, 1], [2, 2]])


def test_raycast_matches_brute_force_marching():
    rng = np.random.default_rng(4)
    shapes = [box(rng.uniform(-8, 8, 2), rng.uniform(0.5, 2.0, 2), rng.uniform(-3, 3)) for _ in range(6)]
    shapes += [Circle(rng.uniform(-8, 8, 2), rng.uniform(0.2, 1.0)) for _ in range(4)]
    geometry = Geometry.from_shapes(shapes)
    origin = np.array([0.0, 0.0])
    if geometry.distance([origin])[0] <= 0.0:
        origin = np.array([9.5, 9.5])
    angles = np.linspace(-math.pi, math.pi, 72, endpoint=False)
    ranges = geometry.raycast(origin, angles, 30.0)
    steps = np.arange(0.0, 30.0, 0.002)
    for angle, measured in zip(angles, ranges):
        points = origin + steps[:, None] * np.array([math.cos(angle), math.sin(angle)])
        inside = np.nonzero(geometry.distance(points) <= 0.0)[0]
        expected = steps[inside[0]] if len(inside) else math.inf
        assert measured == pytest.approx(expected, abs=0.003)


def test_a_scan_of_evenly_spaced_beams_is_bit_identical_to_casting_each_beam_alone():
    # A whole evenly spaced scan takes the broad phase (each circle tested only against the beams within its
    # angular extent); a single beam tests every circle. Origins far from, near, on and inside the circles,
    # scans wrapped round +-pi by the yaw, ranges short and long: every reading must agree to the bit.
    rng = np.random.default_rng(8)
    circles = [Circle(rng.uniform(-4, 4, 2), radius) for radius in rng.choice([0.01, 0.075, 0.3, 1.5], 120)]
    geometry = Geometry.from_shapes(circles + [box([6.0, 0.0], [0.5, 3.0], 0.3), Wall([[-6, -6], [6, -6]])])
    origins = [rng.uniform(-5, 5, 2) for _ in range(20)]
    origins += [c.center_xy + c.radius_m * f * np.array([math.cos(a), math.sin(a)])
                for c, f, a in zip(circles[:12], [0.0, 0.5, 1.0, 1.5, 2.0, 2.0 + 1e-12] * 2, rng.uniform(-4, 4, 12))]
    hits = 0
    for origin in origins:
        for count, yaw, range_m in ((360, rng.uniform(-20, 20), 5.0), (1440, math.pi, 30.0), (37, -0.3, 2.0)):
            angles = yaw + np.linspace(-math.pi, math.pi, count, endpoint=False)
            scan = geometry.raycast(origin, angles, range_m)
            alone = np.array([geometry.raycast(origin, [angle], range_m)[0] for angle in angles])
            assert np.array_equal(scan, alone)
            hits += int(np.isfinite(scan).sum())
    assert hits > 10000


def test_zero_length_pieces_act_as_points():
    geometry = Geometry.from_shapes([Wall([[1.0, 1.0], [1.0, 1.0], [3.0, 1.0]]), Circle([0.0, 5.0], 1.0)])
    np.testing.assert_allclose(geometry.distance([[1.0, 2.5], [0.0, 1.0], [0.0, 3.5]]), [1.5, 1.0, 0.5])
    np.testing.assert_array_equal(geometry.blocked_pairs([[0.0, 4.5], [0.0, 2.0], [2.0, 1.0]],
                                                         [[0.0, 4.5], [0.0, 2.0], [2.0, 1.0]]),
                                  [True, False, False])


def test_single_point_inside_test_agrees_with_the_batch_near_polygon_boxes():
    geometry = Geometry.from_shapes([box([2.0, 1.0], [2.0, 1.0], 0.4), Polygon([[5, 0], [7, 0], [6, 1], [7, 2], [5, 2]])])
    rng = np.random.default_rng(2)
    points = np.vstack([rng.uniform([0.0, -1.0], [8.0, 3.0], (400, 2)),
                        [[5.0, 1.0], [6.0, 1.0], [5.0 - 1e-12, 1.0], [7.0, 2.0], [4.0, 1.0]]])
    batch = geometry.inside_polygon(points)
    assert [geometry.inside_polygon(point)[0] for point in points] == batch.tolist()
    assert [geometry.distance(point)[0] for point in points] == geometry.distance(points).tolist()
    assert 50 < np.count_nonzero(batch) < 200
