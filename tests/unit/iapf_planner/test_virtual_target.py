"""Symmetric dynamic virtual target (Section 4.3): tangent geometry, mirror, trap array, side, release."""
import math

import numpy as np
import pytest

from iapf_planner.potential.virtual_target import (LEFT, RIGHT, VirtualTarget, mirrored_target, segment_clearance,
                                         tangent_point, trap_members)

S, RHO0 = 1.0, 2.0


@pytest.mark.parametrize("side", [LEFT, RIGHT])
@pytest.mark.parametrize("robot, center", [((0.0, 0.0), (1.8, 0.0)), ((1.0, -2.0), (-0.5, 0.7))])
def test_tangent_geometry(side, robot, center):
    robot, center = np.array(robot), np.array(center)
    tangent = tangent_point(robot, center, S, side)
    distance = np.hypot(*(center - robot))
    assert np.hypot(*(tangent - robot)) == pytest.approx(math.sqrt(distance**2 - S**2))
    assert np.hypot(*(tangent - center)) == pytest.approx(S)
    assert (tangent - center) @ (tangent - robot) == pytest.approx(0.0, abs=1e-12)
    target = mirrored_target(robot, center, S, side)
    np.testing.assert_allclose((target + robot) / 2.0, tangent)


def test_left_and_right_tangents_mirror_each_other_about_the_centre_line():
    robot, center = np.zeros(2), np.array([1.8, 0.0])
    left, right = tangent_point(robot, center, S, LEFT), tangent_point(robot, center, S, RIGHT)
    np.testing.assert_allclose(left, right * [1.0, -1.0])
    assert left[1] > 0.0


def test_inside_the_safety_circle_the_target_follows_the_circle():
    robot, center = np.array([0.5, 0.0]), np.zeros(2)
    assert tangent_point(robot, center, S, LEFT) is None
    # facing the centre (-x), the left tangent direction tends to -y as the robot reaches the circle
    np.testing.assert_allclose(mirrored_target(robot, center, S, LEFT), [0.5, -2.0 * S])
    np.testing.assert_allclose(mirrored_target(robot, center, S, RIGHT), [0.5, 2.0 * S])
    outside = tangent_point(np.array([S + 1e-6, 0.0]), center, S, LEFT)
    assert outside[1] < 0.0


def test_segment_clearance():
    points = np.array([[1.0, 0.5], [3.0, 0.0], [-1.0, 0.0]])
    assert segment_clearance(np.zeros(2), np.array([2.0, 0.0]), points) == pytest.approx(0.5)
    assert segment_clearance(np.zeros(2), np.array([2.0, 0.0]), np.zeros((0, 2))) == math.inf


def test_trap_array_grows_while_neighbour_gap_is_below_two_rho0():
    robot = np.zeros(2)
    # an arc of obstacles 1 m apart, then one more than 2 rho0 from both ends
    arc = [(2.0 * math.cos(a), 2.0 * math.sin(a)) for a in np.radians([-60, -30, 0, 30, 60])]
    lone = (-2.8, 0.0)
    obstacles = np.array(arc + [lone])
    members = trap_members(robot, obstacles, RHO0)
    np.testing.assert_allclose(obstacles[members], np.array(arc))
    assert min(np.hypot(*(np.array(lone) - np.array([arc[0], arc[-1]])).T)) > 2 * RHO0


def test_gap_just_below_two_rho0_joins_the_trap():
    robot = np.zeros(2)
    obstacles = np.array([[1.0, 0.0], [1.5, 2.4], [1.5, -2.4]])  # neighbours 2.45 m apart, 4.8 m across
    members = trap_members(robot, obstacles, RHO0)
    assert len(members) == 3 and members[0] == 2 and members[-1] == 1


def test_a_closed_ring_is_cut_at_the_widest_opening():
    robot = np.zeros(2)
    angles = np.radians([0, 40, 80, 120, 160, 200, 240, 320])   # widest opening 240 -> 320 deg
    obstacles = np.column_stack([np.cos(angles), np.sin(angles)]) * 1.5
    members = trap_members(robot, obstacles, RHO0)
    np.testing.assert_allclose(np.degrees(np.arctan2(*obstacles[members][[0, -1]].T[::-1])) % 360, [320, 240])


def test_single_obstacle_side_is_kept_while_the_robot_moves():
    vt = VirtualTarget(RHO0, S, 0.5)
    goal, obstacle = np.array([10.0, 0.0]), np.array([[5.0, 0.0]])
    robot = np.array([3.2, 0.0])
    vt.engage(robot, goal, obstacle)
    assert vt.mode == "virtual_single"
    sides = set()
    for step in range(25):
        target = vt.target(robot, goal, obstacle)
        if not vt.active:
            break
        sides.add(vt.side)
        np.testing.assert_allclose(target, mirrored_target(robot, obstacle[0], S, vt.side))
        robot = robot + 0.1 * (target - robot) / np.hypot(*(target - robot))
    assert len(sides) == 1


def test_release_when_the_segment_to_the_goal_is_clear():
    vt = VirtualTarget(RHO0, S, 0.5)
    goal, obstacle = np.array([10.0, 0.0]), np.array([[5.0, 0.0]])
    vt.engage(np.array([3.2, 0.0]), goal, obstacle)
    assert vt.active
    np.testing.assert_allclose(vt.target(np.array([5.0, 1.5]), goal, obstacle), goal)
    assert vt.mode == "goal"


def test_no_engagement_when_the_path_is_clear_or_no_obstacle_is_near():
    vt = VirtualTarget(RHO0, S, 0.5)
    vt.engage(np.zeros(2), np.array([10.0, 0.0]), np.array([[0.0, 1.5]]))
    assert vt.mode == "goal"
    vt.engage(np.zeros(2), np.array([10.0, 0.0]), np.array([[2.3, 0.0]]))
    assert vt.mode == "goal"


def u_trap(spacing=0.5):
    arms = [(x, s * 2.5) for x in np.arange(4.0, 7.0 + 1e-9, spacing) for s in (1, -1)]
    bottom = [(7.0, y) for y in np.arange(-2.0, 2.0 + 1e-9, spacing)]
    return np.array(arms + bottom)


def test_trap_grows_along_the_chosen_side_as_obstacles_enter_rho0():
    vt = VirtualTarget(RHO0, S, 0.5)
    everything = u_trap()
    goal = np.array([10.0, 0.0])
    robot = np.array([5.9, 0.0])
    in_range = everything[np.hypot(*(everything - robot).T) <= 2.5]
    vt.engage(robot, goal, in_range)
    assert vt.mode == "virtual_trap"
    first = vt.trap_xy
    side = vt.side
    robot = np.array([4.6, 0.9 * side])
    in_range = everything[np.hypot(*(everything - robot).T) <= 2.5]
    vt.target(robot, goal, in_range)
    grown = vt.trap_xy
    assert vt.side == side and len(grown) > len(first)
    end = grown[-1] if side == LEFT else grown[0]
    assert end[0] < (first[-1] if side == LEFT else first[0])[0]  # the new end is closer to the opening
