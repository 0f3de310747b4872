"""ObstacleTracker: velocity and acceleration of a moving cluster, static walls, association gating, tag motion, and
the confirmation that tells a walker from static clutter."""
import dataclasses

import numpy as np
import pytest

from iapf_planner.params import default_params
from iapf_planner.pipeline import NavigationPipeline, ScanReading
from iapf_planner.potential.planner import Planner
from iapf_planner.perception.tracking import (Confirmation, ObstacleTracker, TrackedPoints, Viewpoint, assign_tag_motion,
                                             cluster_points)
from sim_world.geometry import Circle, Geometry

SCAN_PERIOD_S = 1.0 / 6.0  # Delta-1A rate


def pedestrian(center, rng):
    """The lidar-facing half of a 0.2 m radius body, with 1 cm range noise."""
    angles = np.linspace(np.pi, 2 * np.pi, 8)
    return (np.asarray(center) + 0.2 * np.column_stack([np.cos(angles), np.sin(angles)])
            + rng.normal(0.0, 0.01, (8, 2)))


def wall():
    return np.column_stack([np.linspace(-3.0, 3.0, 120), np.full(120, 4.0)])


def tracker():
    return ObstacleTracker(cluster_distance_m=0.3, gate_m=0.5, smoothing=0.5, max_extent_m=1.2)


def test_moving_cluster_velocity_and_static_wall():
    rng = np.random.default_rng(7)
    track = tracker()
    velocity = np.array([0.3, -0.1])
    for k in range(30):
        person = pedestrian(np.array([0.0, 1.0]) + velocity * k * SCAN_PERIOD_S, rng)
        result = track.update(k * SCAN_PERIOD_S, np.vstack([person, wall()]))
    estimated = result.velocity_xy[:8].mean(axis=0)
    assert np.linalg.norm(estimated - velocity) < 0.1
    assert np.all(result.velocity_xy[8:] == 0.0)
    assert np.linalg.norm(result.accel_xy[:8].mean(axis=0)) < 1.0


def test_first_scan_and_jumps_beyond_the_gate_give_zero_velocity():
    track = tracker()
    assert np.all(track.update(0.0, np.array([[0.0, 0.0], [0.1, 0.0]])).velocity_xy == 0.0)
    assert np.all(track.update(0.2, np.array([[2.0, 0.0], [2.1, 0.0]])).velocity_xy == 0.0)


def test_non_finite_rows_keep_their_place_with_zero_velocity():
    track = tracker()
    track.update(0.0, np.array([[0.0, 0.0], [0.1, 0.0]]))
    result = track.update(0.5, np.array([[0.1, 0.0], [np.nan, 0.0], [0.2, 0.0]]))
    assert result.velocity_xy.shape == (3, 2) and result.cluster[1] == -1
    np.testing.assert_allclose(result.velocity_xy[[0, 2]], [[0.1, 0.0], [0.1, 0.0]])
    assert np.all(result.velocity_xy[1] == 0.0)


def test_clusters_split_at_the_cluster_distance():
    labels = cluster_points(np.array([[0.0, 0.0], [0.25, 0.0], [0.9, 0.0]]), 0.3)
    assert labels[0] == labels[1] != labels[2]


def test_accelerating_cluster_acceleration_is_estimated():
    rng = np.random.default_rng(11)
    track = tracker()
    start_xy, start_velocity, accel = np.array([-1.0, 1.0]), np.array([0.1, 0.0]), np.array([0.4, -0.2])
    for k in range(25):  # 4 s; the last step moves 0.28 m, inside the 0.5 m gate
        t_s = k * SCAN_PERIOD_S
        person = pedestrian(start_xy + start_velocity * t_s + 0.5 * accel * t_s ** 2, rng)
        result = track.update(t_s, np.vstack([person, wall()]))
    assert np.linalg.norm(result.accel_xy[:8].mean(axis=0) - accel) < 0.15  # |accel| = 0.45 m/s^2
    assert np.all(result.accel_xy[8:] == 0.0)


def test_tag_velocity_and_acceleration_are_given_to_points_near_the_tag():
    points = np.array([[1.0, 1.0], [1.3, 1.0], [3.0, 1.0]])
    tracked = TrackedPoints(np.full((3, 2), 0.1), np.full((3, 2), -0.2), np.array([0, 0, 1]))
    result = assign_tag_motion(points, tracked, np.array([1.1, 1.0]), np.array([0.3, 0.0]), np.array([0.0, 0.5]),
                               0.5)
    np.testing.assert_allclose(result.velocity_xy, [[0.3, 0.0], [0.3, 0.0], [0.1, 0.1]])
    np.testing.assert_allclose(result.accel_xy, [[0.0, 0.5], [0.0, 0.5], [-0.2, -0.2]])
    np.testing.assert_array_equal(result.cluster, [0, 0, 1])
    np.testing.assert_allclose(tracked.accel_xy, -0.2)  # the input is not modified


class RecordingPlanner(Planner):
    """The pipeline's planner, keeping every PlannerInput it was given."""

    def __init__(self, params):
        super().__init__(params)
        self.inputs = []

    def step(self, inputs):
        self.inputs.append(inputs)
        return super().step(inputs)


def disc_scan(t_s, center_xy, radius_m, angles_rad):
    """Ranges from the origin (yaw 0) to a disc (inf where a beam misses it)."""
    directions = np.column_stack([np.cos(angles_rad), np.sin(angles_rad)])
    along = directions @ center_xy
    miss_sq = float(center_xy @ center_xy) - along ** 2
    with np.errstate(invalid="ignore"):
        ranges = along - np.sqrt(radius_m ** 2 - miss_sq)
    ranges[~(miss_sq <= radius_m ** 2) | (along <= 0.0)] = np.inf
    return ScanReading(t_s, ranges, 0.0, float(angles_rad[1] - angles_rad[0]), 0.15, 5.0)


def test_points_near_an_accelerating_tag_reach_the_planner_with_its_acceleration():
    # The tracker's gate (1 cm) is shorter than the pedestrian's step, so the tracker never associates it
    # (zero velocity and acceleration): the points' motion can only come from Tag1's fixes.
    planners = []

    def make_planner(params):
        planners.append(RecordingPlanner(params))
        return planners[-1]

    pipeline = NavigationPipeline(default_params(profile="paper", tracker_gate_m=0.01), make_planner)
    angles_rad = np.deg2rad(np.arange(0.0, 360.0, 0.5))
    start_xy, start_velocity, accel = np.array([2.0, -1.5]), np.array([0.0, 0.1]), np.array([0.0, 0.4])
    for k in range(31):
        t_s = 0.1 * k
        pedestrian_xy = start_xy + start_velocity * t_s + 0.5 * accel * t_s ** 2
        pipeline.on_odometry(t_s, (0.0, 0.0), 0.0, 0.0)
        pipeline.on_tag0_fix(t_s, (0.0, 0.0), np.eye(2) * 1e-4)
        pipeline.on_goal(t_s, (-5.0, 0.0))
        pipeline.on_tag1_fix(t_s, pedestrian_xy)
        pipeline.on_scan(disc_scan(t_s, pedestrian_xy, 0.3, angles_rad))
        result = pipeline.step(t_s)
    assert result.faults == () and result.output is not None
    inputs = planners[-1].inputs[-1]
    near = np.hypot(*(inputs.obstacle_points_xy - pedestrian_xy).T) <= 0.3 + 1e-6
    assert np.count_nonzero(near) >= 10 and len(near) == np.count_nonzero(near)
    np.testing.assert_allclose(inputs.obstacle_accel_xy[near], accel[None, :].repeat(len(near), axis=0), atol=0.02)
    np.testing.assert_array_equal(inputs.obstacle_velocity_xy[near],
                                  pipeline.tag1.velocity_xy[None, :].repeat(len(near), axis=0))


def brute_force_single_linkage(points, cluster_distance_m):
    """Labels from the full distance matrix: flood fill over links <= cluster_distance_m, first point first."""
    linked = np.hypot(*(points[:, None, :] - points[None, :, :]).transpose(2, 0, 1)) <= cluster_distance_m
    labels = np.full(len(points), -1)
    for seed in range(len(points)):
        if labels[seed] >= 0:
            continue
        labels[seed], frontier = labels.max() + 1, [seed]
        while frontier:
            members = np.flatnonzero(linked[frontier].any(axis=0) & (labels < 0))
            labels[members] = labels[seed]
            frontier = list(members)
    return labels


def test_cluster_points_is_single_linkage_for_any_point_order():
    rng = np.random.default_rng(3)
    scan_like = np.vstack([pedestrian([0.0, 1.0], rng), wall(), pedestrian([1.5, 3.9], rng)])
    cases = [scan_like, scan_like[rng.permutation(len(scan_like))], rng.uniform(-2.0, 2.0, (300, 2)),
             np.repeat(rng.uniform(0.0, 1.0, (15, 2)), 2, axis=0), np.array([[0.0, 0.0], [0.0, 0.3], [0.0, 0.6]])]
    for points in cases:
        for distance_m in (0.05, 0.3, 1.0):
            np.testing.assert_array_equal(cluster_points(points, distance_m),
                                          brute_force_single_linkage(points, distance_m))


def test_cluster_points_links_non_consecutive_points_of_one_object():
    # beams 0 and 2 hit the far wall 0.14 m apart with a near one-beam object in between (beam 1)
    points = np.array([[4.0, 0.0], [1.0, 0.07], [4.0, 0.14], [1.0, 3.0]])
    np.testing.assert_array_equal(cluster_points(points, 0.3), [0, 1, 0, 2])


def test_cluster_points_across_grid_cells_and_negative_coordinates():
    # links of exactly the cluster distance, and points on and beside multiples of it, either sign
    grid = 0.3 * np.array([[i, j] for i in range(-3, 4) for j in (-2, 0, 1)], dtype=float)
    rng = np.random.default_rng(5)
    cases = [grid, grid + rng.uniform(-1e-9, 1e-9, grid.shape), 0.3 * rng.integers(-5, 5, (60, 2)) * 1.5,
             rng.uniform(-3.0, 3.0, (200, 2))]
    for points in cases:
        for distance_m in (0.3, 0.45):
            np.testing.assert_array_equal(cluster_points(points, distance_m),
                                          brute_force_single_linkage(points, distance_m))


def test_cluster_points_rejects_non_finite_points_and_non_positive_distances():
    for points, distance_m in (([[0.0, 0.0], [np.nan, 1.0]], 0.3), ([[0.0, 0.0]], 0.0), ([[0.0, 0.0]], -0.1)):
        with pytest.raises(ValueError):
            cluster_points(np.array(points), distance_m)
    assert cluster_points(np.zeros((0, 2)), 0.3).shape == (0,)


CONFIRMED = Confirmation(scans=4)
BEAM_ANGLES_RAD = np.deg2rad(np.arange(-180.0, 180.0, 1.0))


def clutter(rng):
    """Thin static cylinders (radius 0.075 m) 0.2-0.35 m apart in a band 1-3 m ahead of the sensor's route."""
    centres = np.column_stack([np.arange(-1.0, 6.0, 0.27), np.zeros(26)]) + rng.uniform(-0.04, 0.04, (26, 2))
    rows = [centres + [0.0, offset] for offset in (1.2, 1.5, 2.4, 2.7)]
    return [Circle(centre, 0.075) for centre in np.vstack(rows)]


def scan_from(shapes, sensor_pose, rng):
    """Points of a 360-beam scan from ``sensor_pose`` (x, y, yaw) with 1 % range noise, and its viewpoint."""
    ranges = Geometry.from_shapes(shapes).raycast(sensor_pose[:2], sensor_pose[2] + BEAM_ANGLES_RAD, 5.0)
    hit = np.isfinite(ranges)
    ranges = ranges[hit] * (1.0 + 0.01 * rng.standard_normal(hit.sum()))
    bearing = sensor_pose[2] + BEAM_ANGLES_RAD[hit]
    points = np.asarray(sensor_pose[:2]) + ranges[:, None] * np.column_stack([np.cos(bearing), np.sin(bearing)])
    return points, Viewpoint((float(sensor_pose[0]), float(sensor_pose[1])), float(np.deg2rad(1.0)), 5.0)


def drive_past(confirmation, walker_velocity=None, scans=36):
    """Scans of the clutter from a sensor driving along it at 1 m/s while weaving (yaw rate up to 2 rad/s),
    optionally with a 0.3 m walker crossing in front of the sensor; the points read as moving in each scan and
    the walker's points (none without a walker)."""
    rng = np.random.default_rng(5)
    static = clutter(rng)
    track = ObstacleTracker(0.3, 0.5, 0.5, 1.2, confirmation)
    moving, walker_points = [], []
    for k in range(scans):
        t_s = k * SCAN_PERIOD_S
        sensor_pose = np.array([t_s, 0.0, 0.6 * np.sin(3.3 * t_s)])
        shapes = list(static)
        if walker_velocity is not None:
            walker_xy = np.array([4.0, -1.5]) + np.asarray(walker_velocity) * t_s
            shapes.append(Circle(walker_xy, 0.3))
        points, viewpoint = scan_from(shapes, sensor_pose, rng)
        result = track.update(t_s, points, viewpoint)
        moving.append(np.hypot(*result.velocity_xy.T) > 0.0)
        on_walker = (np.hypot(*(points - walker_xy).T) < 0.35 if walker_velocity is not None
                     else np.zeros(len(points), bool))
        walker_points.append((on_walker, result.velocity_xy))
    return moving, walker_points


def test_static_clutter_seen_from_a_weaving_sensor_is_never_confirmed_moving():
    """Occlusion behind thin cylinders moves the visible part of a static cluster, and its centroid with it;
    the centroid test alone confirms some of them (the scene exercises the failure), the free-space test none."""
    centroid_only, _ = drive_past(dataclasses.replace(CONFIRMED, free_fraction=0.0))
    assert sum(flags.any() for flags in centroid_only) >= 3
    moving, _ = drive_past(CONFIRMED)
    assert not any(flags.any() for flags in moving)


def test_a_walker_crossing_toward_the_clutter_is_confirmed_moving_and_nothing_else_is():
    velocity = np.array([0.0, 0.4])
    _, walker = drive_past(CONFIRMED, walker_velocity=velocity, scans=20)
    for on_walker, velocity_xy in walker[8:]:  # 1.3-3.2 s: the window is full; the walker 1-2.5 m ahead
        assert on_walker.sum() >= 5
        assert np.all(velocity_xy[on_walker] @ velocity > 0.5 * velocity @ velocity)
        assert np.all(velocity_xy[~on_walker] == 0.0)


def test_confirmation_needs_the_viewpoint():
    with pytest.raises(ValueError, match="viewpoint"):
        ObstacleTracker(0.3, 0.5, 0.5, 1.2, CONFIRMED).update(0.0, np.zeros((3, 2)))
