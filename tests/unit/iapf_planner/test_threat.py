"""Threat weighting (threat.py): obstacles beside the path push only sideways, obstacles on it in full, and a
gap of 2 r + 0.15 m between thin cylinders stays open to the IAPF in the paper's point model."""
import math

import numpy as np
import pytest

from iapf_common.robot import load_robot_values
from iapf_planner.params import default_params
from iapf_planner.potential.planner import Planner, PlannerInput
from iapf_planner.potential.threat import influence_ranges, threat_weights, weighted_repulsion

RADIUS_M, SAFETY_M = 0.3, 0.6


def test_obstacles_on_the_path_threaten_and_those_beyond_the_corridor_do_not():
    robot, target = np.zeros(2), np.array([4.0, 0.0])
    obstacles = np.array([[2.0, 0.1], [2.0, 2.0], [-1.0, 0.0], [5.0, 0.0]])
    weights, half_width_m = threat_weights(robot, target, obstacles, RADIUS_M, SAFETY_M)
    assert weights[0] == 1.0 and weights[1] == 0.0          # on the path; far beside it (no passage: c = S)
    assert weights[2] == 0.0 and weights[3] == 0.0          # behind the robot, beyond the target
    assert half_width_m == math.inf                         # nothing on the right: no passage
    assert threat_weights(robot, target, np.array([[2.0, 0.45]]), RADIUS_M, SAFETY_M)[0][0] == pytest.approx(0.5)


def test_the_corridor_shrinks_to_the_passage_half_width():
    """In a gap 0.75 m wide (centre 0.375 m from each side) a centred robot sees no threat; one off centre sees
    the nearer side threaten a little."""
    gap = np.array([[2.0, 0.375], [2.0, -0.375]])
    centred, half_width_m = threat_weights(np.zeros(2), np.array([4.0, 0.0]), gap, RADIUS_M, SAFETY_M)
    assert np.all(centred == 0.0) and half_width_m == pytest.approx(0.375)
    assert influence_ranges(centred, half_width_m, 1.2) == pytest.approx([0.375, 0.375])
    off_centre, _ = threat_weights(np.array([0.0, 0.03]), np.array([4.0, 0.03]), gap, RADIUS_M, SAFETY_M)
    assert off_centre[0] == pytest.approx(0.4) and off_centre[1] == 0.0
    assert influence_ranges(off_centre, 0.375, 1.2) == pytest.approx([0.375, 0.375])
    assert influence_ranges(np.array([1.0, 0.4]), 0.375, 1.2) == pytest.approx([1.2, 0.375])
    assert influence_ranges(off_centre, 2.0, 1.2) == pytest.approx([1.2, 1.2])


def test_weighting_removes_only_the_part_along_the_path():
    forces = np.array([[-3.0, 4.0], [-3.0, 4.0]])
    weighted = weighted_repulsion(forces, np.array([0.0, 1.0]), np.zeros(2), np.array([1.0, 0.0]))
    assert weighted[0] == pytest.approx([0.0, 4.0]) and weighted[1] == pytest.approx([-3.0, 4.0])


def cylinder_row(x_m, gap_m, cylinder_radius_m=0.075, half_length_m=3.0, points_per_cylinder=8):
    """Surface points of touching cylinders across y in [-half_length, half_length] at x = x_m, with one gap of
    ``gap_m`` between surfaces centred on y = 0."""
    centre_offset = 0.5 * gap_m + cylinder_radius_m
    ys = np.arange(centre_offset, half_length_m, 2.0 * cylinder_radius_m)
    centres = [(x_m, s * y) for y in ys for s in (1.0, -1.0)]
    angles = np.linspace(0.0, 2.0 * math.pi, points_per_cylinder, endpoint=False)
    ring = cylinder_radius_m * np.column_stack([np.cos(angles), np.sin(angles)])
    return np.vstack([np.asarray(c) + ring for c in centres])


def run_point_robot_through(points, threat_weighting, start=(0.0, 0.2), goal=(6.0, -0.3), speed_mps=0.5,
                            t_max_s=40.0, dt_s=0.1):
    """The paper's harness (holonomic point moving speed * dt along the force) with the compact robot's derived
    field; returns (reached, smallest distance from the centre to an obstacle point)."""
    params = default_params(**load_robot_values("compact"), threat_weighting=threat_weighting)
    planner, x, goal = Planner(params), np.array(start, float), np.array(goal, float)
    nearest = math.inf
    for k in range(int(t_max_s / dt_s)):
        out = planner.step(PlannerInput(k * dt_s, x, 0.0, np.zeros(2), np.zeros(2), goal, np.zeros(2), np.zeros(2),
                                        points))
        if out.mode == "reached":
            return True, nearest
        x = x + speed_mps * dt_s * out.force_total_xy / np.hypot(*out.force_total_xy)
        nearest = min(nearest, float(np.min(np.hypot(*(points - x).T))))
    return False, nearest


def test_a_gap_of_two_radii_plus_15_cm_stays_open_with_threat_weighting_only():
    points = cylinder_row(3.0, 2.0 * RADIUS_M + 0.15)
    reached, nearest = run_point_robot_through(points, threat_weighting=True)
    assert reached and nearest > RADIUS_M
    reached, nearest = run_point_robot_through(points, threat_weighting=False)
    assert not reached and nearest > RADIUS_M
