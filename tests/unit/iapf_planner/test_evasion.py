"""Evasion (evasion.py): predicted times to collision on motion primitives, and the twist that leaves a moving
obstacle's lane instead of stopping in it."""
import dataclasses
import math

import numpy as np
import pytest

from iapf_planner.safety.evasion import EvasionLimits, evasive_twist, times_to_collision

LIMITS = EvasionLimits(radius_m=0.7, max_speed_mps=0.5, max_accel_mps2=1.0, max_decel_mps2=1.0,
                       max_turn_rate_radps=2.0, max_angular_accel_radps2=4.0, horizon_s=4.0,
                       velocity_uncertainty_mps=0.0)


def walker(center_xy, velocity_xy, radius_m=0.3, points=12):
    """Surface points of a walker and their velocity (base_link)."""
    angles = np.linspace(0.0, 2.0 * math.pi, points, endpoint=False)
    xy = np.asarray(center_xy, float) + radius_m * np.column_stack([np.cos(angles), np.sin(angles)])
    return xy, np.tile(np.asarray(velocity_xy, float), (points, 1))


def test_times_to_collision_of_a_stopped_robot_and_a_walker_on_its_line():
    points, velocity = walker((3.0, 0.0), (-1.0, 0.0))
    ttc, clearance = times_to_collision(np.array([[0.0, 0.0]]), 0.0, 0.0, points, velocity, LIMITS)
    assert ttc[0] == pytest.approx(2.0, abs=0.15)         # 3 m - 0.3 m - 0.7 m closed at 1 m/s
    assert clearance[0] < 0.0
    passing, _ = walker((3.0, 2.0), (-1.0, 0.0))
    assert math.isinf(times_to_collision(np.array([[0.0, 0.0]]), 0.0, 0.0, passing, velocity, LIMITS)[0][0])


@pytest.mark.parametrize("center, velocity", [((0.0, -3.0), (0.0, 0.8)),     # from the right, across the lane
                                              ((-2.5, 0.0), (0.9, 0.0)),     # from behind, faster than the robot
                                              ((2.5, 0.0), (-0.5, 0.0))])    # head-on
def test_a_robot_held_in_a_walkers_lane_moves_out_of_it(center, velocity):
    """The command is to stand still (the planner holds); stopping would be hit, so the evasion drives."""
    points, point_velocity = walker(center, velocity)
    v, omega, evaded = evasive_twist(0.0, 0.0, 0.0, 0.0, points, point_velocity, np.zeros((0, 2)), LIMITS, 1.0, 0.3)
    assert evaded and (v != 0.0 or omega != 0.0)
    ttc, _ = times_to_collision(np.array([[0.0, 0.0]]), 0.0, 0.0, points, point_velocity, LIMITS)
    assert ttc[0] < LIMITS.horizon_s


def test_a_safe_command_is_kept():
    points, velocity = walker((3.0, 3.0), (0.0, 0.5))
    assert evasive_twist(0.4, 0.1, 0.4, 0.1, points, velocity, np.zeros((0, 2)), LIMITS, 1.0, 0.3) == (0.4, 0.1,
                                                                                                      False)
    assert evasive_twist(0.4, 0.1, 0.4, 0.1, np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2)), LIMITS, 1.0,
                         0.3) == (0.4, 0.1, False)


def test_the_evasion_takes_over_only_within_the_takeover_time():
    """Head-on at 1 m/s closing, the command meets the walker about 3 s ahead: a takeover time of 2 s keeps
    the command until the contact comes within it; the default (the horizon) evades at once."""
    points, velocity = walker((4.0, 0.0), (-0.5, 0.0))
    late = dataclasses.replace(LIMITS, takeover_s=2.0)
    assert evasive_twist(0.5, 0.0, 0.5, 0.0, points, velocity, np.zeros((0, 2)), late, 1.0, 0.3) == (0.5, 0.0, False)
    assert evasive_twist(0.5, 0.0, 0.5, 0.0, points, velocity, np.zeros((0, 2)), LIMITS, 1.0, 0.3)[2]
    nearer, _ = walker((2.5, 0.0), (-0.5, 0.0))
    assert evasive_twist(0.5, 0.0, 0.5, 0.0, nearer, velocity, np.zeros((0, 2)), late, 1.0, 0.3)[2]


def closed_loop(center, velocity, steps=80, dt_s=0.1, limits=LIMITS, command=(0.5, 0.0), wall_xy=np.zeros((0, 2))):
    """The robot commanded to drive ``command`` (default +x at 0.5 m/s), the evasion between command and unicycle;
    the walker moves on, static points ``wall_xy`` (world frame) stay. Returns the smallest clearance between the
    body (0.5 m) and the walker (0.3 m), and the smallest clearance between the body and a static point."""
    x = np.zeros(3)
    v = omega = 0.0
    walker_xy, walker_velocity = np.asarray(center, float), np.asarray(velocity, float)
    nearest = nearest_static = math.inf
    for k in range(steps):
        c, s = math.cos(x[2]), math.sin(x[2])
        to_base = np.array([[c, -s], [s, c]])
        points, point_velocity = walker(walker_xy, walker_velocity)
        points_base = (points - x[:2]) @ to_base
        v, omega, _ = evasive_twist(*command, v, omega, points_base, point_velocity @ to_base, (wall_xy - x[:2]) @ to_base,
                                    limits, 1.0, 0.3)
        x = x + dt_s * np.array([v * c, v * s, omega])
        walker_xy = walker_xy + dt_s * walker_velocity
        nearest = min(nearest, float(np.hypot(*(walker_xy - x[:2]))) - 0.8)
        if len(wall_xy):
            nearest_static = min(nearest_static, float(np.min(np.hypot(*(wall_xy - x[:2]).T))) - 0.5)
    return nearest, nearest_static


@pytest.mark.parametrize("center, velocity", [((-3.0, 0.0), (0.9, 0.0)),      # overtaking from behind
                                              ((5.0, 0.0), (-0.5, 0.0)),      # head-on
                                              ((3.0, -3.0), (0.0, 0.6))])     # crossing at right angles
def test_the_evasion_keeps_the_body_clear_of_a_walker(center, velocity):
    assert closed_loop(center, velocity)[0] > 0.0


def test_an_evasion_at_the_platforms_top_speed_escapes_a_walker_the_cruise_speed_cannot():
    """Cruising at 0.5 m/s, a walker at 1.2 m/s 2 m behind: primitives capped at the cruise speed are caught,
    primitives up to the platform's 1 m/s (``evasion_max_speed_mps``) leave its lane in time."""
    center, velocity = (-2.0, 0.0), (1.2, 0.0)
    assert closed_loop(center, velocity)[0] < 0.0
    assert closed_loop(center, velocity, limits=dataclasses.replace(LIMITS, max_speed_mps=1.0))[0] > 0.1


def wall_points(start_xy, end_xy, count=101):
    return np.linspace(start_xy, end_xy, count)


@pytest.mark.parametrize("wall, center, velocity", [
    (wall_points((-4.0, -1.2), (6.0, -1.2)), (-3.0, 0.0), (1.2, 0.0)),     # wall on the right, walker from behind
    (wall_points((-4.0, 1.5), (6.0, 1.5)), (-3.0, 0.0), (0.9, 0.0)),       # wall on the left, walker from behind
    (wall_points((-4.0, -1.2), (6.0, -1.2)), (4.0, 0.0), (-0.9, 0.0)),     # wall on the right, head-on walker
    (np.vstack([wall_points((-4.0, 1.2), (6.0, 1.2)), wall_points((1.7, -3.0), (1.7, 3.0), 61)]),
     (-3.0, 0.0), (0.9, 0.0)),                                              # a corner ahead and left, from behind
    (wall_points((1.2, -5.0), (1.2, 5.0)), (0.0, -3.0), (0.0, 0.7))])      # wall ahead, walker from the right
def test_an_evasion_at_top_speed_does_not_flee_into_a_wall(wall, center, velocity):
    """Held (command: stand still) near a wall in a walker's lane, with primitives up to 1 m/s. Primitives
    rolled out against the walker alone, the static points only capping their speed along the first arc, pick
    an escape that runs into the wall beyond that arc, stall there and are hit (each of these cases, measured
    before the static points entered the rollouts); rolled out against the wall too, the escape leaves the lane
    on the open side."""
    limits = dataclasses.replace(LIMITS, max_speed_mps=1.0, static_radius_m=0.6)
    to_walker, to_wall = closed_loop(center, velocity, command=(0.0, 0.0), limits=limits, wall_xy=wall)
    assert to_walker > 0.1 and to_wall > 0.1
