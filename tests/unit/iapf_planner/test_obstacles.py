"""Obstacle grouping: only points within R0, one obstacle per voxel, repulsion independent of scan density."""
import numpy as np

from iapf_planner.potential import fields
from iapf_planner.potential.obstacles import group_obstacles

ROBOT = np.array([0.0, 0.0])


def wall_points(count):
    y = np.linspace(-3.0, 3.0, count)
    return np.column_stack([np.full(count, 1.2), y])


def grouped(points, velocity=None, detection_range_m=2.5, resolution_m=0.5):
    velocity = np.zeros_like(points) if velocity is None else velocity
    return group_obstacles(ROBOT, points, velocity, np.zeros_like(points), detection_range_m, resolution_m)


def test_only_points_within_detection_range_are_kept():
    obstacles = grouped(np.array([[2.4, 0.1], [2.6, 0.0], [0.0, -3.0]]))
    np.testing.assert_allclose(obstacles.xy, [[2.4, 0.1]])


def test_repulsion_does_not_grow_with_scan_density():
    forces = []
    for count in (90, 360, 1440):
        obstacles = grouped(wall_points(count))
        forces.append(fields.apf_repulsive_forces(ROBOT, obstacles.xy, 1000.0, 2.0).sum(axis=0))
    raw_sparse = fields.apf_repulsive_forces(ROBOT, wall_points(90), 1000.0, 2.0).sum(axis=0)
    raw_dense = fields.apf_repulsive_forces(ROBOT, wall_points(1440), 1000.0, 2.0).sum(axis=0)
    assert np.linalg.norm(raw_dense) > 10 * np.linalg.norm(raw_sparse)
    for force in forces[1:]:
        assert abs(np.linalg.norm(force) / np.linalg.norm(forces[0]) - 1.0) < 0.1


def test_voxel_means_of_position_and_velocity():
    points = np.array([[1.1, 0.1], [1.3, 0.3], [0.2, 1.2]])
    velocity = np.array([[0.2, 0.0], [0.4, 0.0], [0.0, 0.0]])
    obstacles = grouped(points, velocity)
    order = np.argsort(obstacles.xy[:, 0])
    np.testing.assert_allclose(obstacles.xy[order], [[0.2, 1.2], [1.2, 0.2]])
    np.testing.assert_allclose(obstacles.velocity_xy[order], [[0.0, 0.0], [0.3, 0.0]])


def test_no_points_give_no_obstacles():
    assert len(grouped(np.zeros((0, 2)))) == 0
    assert len(grouped(np.array([[10.0, 10.0]]))) == 0


def test_voxel_means_match_a_unique_based_grouping():
    rng = np.random.default_rng(7)
    points = rng.uniform(-3.0, 3.0, size=(300, 2))
    points[::17] = np.inf  # non-finite rows fail the range test
    velocity, accel = rng.normal(size=(300, 2)), rng.normal(size=(300, 2))
    obstacles = group_obstacles(ROBOT, points, velocity, accel, 2.5, 0.5)
    near = np.hypot(*points.T) <= 2.5
    cells = np.floor(points[near] / 0.5)
    _, group = np.unique(cells, axis=0, return_inverse=True)
    group = group.ravel()
    expected_xy = np.array([points[near][group == g].mean(axis=0) for g in range(group.max() + 1)])
    order, expected_order = np.lexsort(obstacles.xy.T), np.lexsort(expected_xy.T)
    for name, values in (("xy", points), ("velocity_xy", velocity), ("accel_xy", accel)):
        expected = np.array([values[near][group == g].mean(axis=0) for g in range(group.max() + 1)])
        np.testing.assert_allclose(getattr(obstacles, name)[order], expected[expected_order], rtol=1e-12, atol=1e-12)
