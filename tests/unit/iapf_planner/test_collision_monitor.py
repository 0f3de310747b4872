"""Collision monitor zones on raw scans: stop, slowdown, clear; direction of travel; -inf; mount; min points."""
import math

import numpy as np
import pytest

from iapf_planner.safety.collision_monitor import (APPROACH, CLEAR, SLOWDOWN, STOP, CollisionZones, StoppingBound,
                                            free_distance_m, limit_twist, points_in_sector, raw_scan_points_base,
                                            stopping_speed_mps, zone_state)

ZONES = CollisionZones(robot_radius_m=0.5, stop_margin_m=0.1, slowdown_margin_m=0.3, slowdown_ratio=0.5,
                       half_angle_rad=math.pi / 2, min_points=3)
INCREMENT = math.radians(1.0)


def scan_with_post(bearing_deg, range_m, width_beams=5):
    """360 beams of +inf with a post of ``width_beams`` returns at ``range_m`` around ``bearing_deg``."""
    ranges = np.full(360, np.inf)
    ranges[(bearing_deg + np.arange(width_beams) - width_beams // 2) % 360] = range_m
    return ranges


def base_points(ranges, mount=(0.0, 0.0, 0.0)):
    return raw_scan_points_base(ranges, 0.0, INCREMENT, 0.15, 5.0, mount)


@pytest.mark.parametrize("range_m, state, v_out", [(0.55, STOP, 0.0), (0.7, SLOWDOWN, 0.1), (0.9, CLEAR, 0.2)])
def test_a_post_ahead_stops_slows_or_leaves_the_robot(range_m, state, v_out):
    v, omega, found = limit_twist(0.2, 0.4, base_points(scan_with_post(0, range_m)), ZONES)
    assert found == state and v == pytest.approx(v_out) and omega == 0.4  # turning stays allowed


def test_a_post_behind_does_not_stop_forward_travel_but_stops_backing_up():
    points = base_points(scan_with_post(180, 0.55))
    assert limit_twist(0.2, 0.0, points, ZONES)[2] == CLEAR
    assert limit_twist(-0.1, 0.0, points, ZONES) == (0.0, 0.0, STOP)


def test_fewer_points_than_the_threshold_do_not_activate_a_zone():
    assert zone_state(base_points(scan_with_post(0, 0.55, width_beams=2)), ZONES, 1.0) == CLEAR
    assert zone_state(base_points(scan_with_post(0, 0.55, width_beams=3)), ZONES, 1.0) == STOP


def test_too_close_returns_count_as_obstacles_and_nan_or_inf_as_none():
    ranges = np.full(360, np.nan)
    ranges[[0, 1, 2]] = -np.inf
    points = base_points(ranges)
    np.testing.assert_allclose(np.hypot(*points.T), 0.15)
    assert zone_state(points, ZONES, 1.0) == STOP
    assert len(base_points(np.where(np.arange(360) % 2, np.inf, np.nan))) == 0


def test_the_laser_mount_moves_points_into_base_link():
    points = base_points(scan_with_post(0, 1.0, width_beams=1), mount=(0.3, 0.1, math.pi))
    np.testing.assert_allclose(points, [[-0.7, 0.1]], atol=1e-12)


def test_the_zone_is_a_sector_of_the_half_angle():
    beside = np.array([[0.0, 0.55], [0.01, -0.55], [0.02, 0.55]])
    assert points_in_sector(beside, 0.6, 1.0, math.pi / 2) == 3
    assert points_in_sector(beside, 0.6, 1.0, math.radians(60.0)) == 0


@pytest.mark.parametrize("decel_mps2, reaction_s, speed_mps", [(1.0, 0.0, 1.0), (1.0, 0.3, 2.0), (3.0, 0.3, 2.0),
                                                                (0.5, 0.5, 0.4), (8.0, 0.1, 5.0)])
def test_the_stopping_bound_stops_within_the_free_distance(decel_mps2, reaction_s, speed_mps):
    """At the bound speed for a free distance d, reacting for t and braking at a covers exactly d; any faster
    speed covers more (the bound is the largest safe speed)."""
    stopping = StoppingBound(decel_mps2, reaction_s)
    distance_m = speed_mps * reaction_s + speed_mps**2 / (2.0 * decel_mps2)
    assert stopping_speed_mps(distance_m, decel_mps2, reaction_s) == pytest.approx(speed_mps)
    zones = CollisionZones(0.3, 0.05, 0.05, 1.0, math.pi / 2, 1, stopping)
    post = np.array([[distance_m + 0.35, 0.0]])   # the disc of 0.35 m touches it after distance_m
    v, omega, state = limit_twist(speed_mps * 1.5, 0.0, post, zones)
    assert v == pytest.approx(speed_mps) and state == APPROACH
    assert limit_twist(speed_mps * 0.9, 0.2, post, zones)[0] == speed_mps * 0.9
    assert stopping_speed_mps(0.0, decel_mps2, reaction_s) == 0.0


def test_the_free_distance_follows_the_commanded_arc():
    """A post on the left of the straight line is hit only when turning left into it, after the exact arc."""
    post = np.array([[2.0, 2.0]])
    assert free_distance_m(post, 0.5, 1.0, 0.0) == math.inf
    path_radius = 2.0
    expected = (math.pi / 2 - 2.0 * math.asin(0.5 / (2.0 * path_radius))) * path_radius
    assert free_distance_m(post, 0.5, 1.0, 1.0 / path_radius) == pytest.approx(expected)
    assert free_distance_m(post * [1.0, -1.0], 0.5, 1.0, -1.0 / path_radius) == pytest.approx(expected)
    assert free_distance_m(post * [-1.0, 1.0], 0.5, -1.0, -1.0 / path_radius) == pytest.approx(expected)
    touching = np.array([[0.4, 0.0], [-0.4, 0.0]])
    assert free_distance_m(touching[:1], 0.5, 1.0, 0.0) == 0.0 and free_distance_m(touching[1:], 0.5, 1.0, 0.0) == math.inf


def test_a_turn_the_robot_could_not_stop_on_from_its_speed_is_held_back():
    """At 2 m/s through a gap, the planner turns hard right toward a cylinder beside it (issue 11,
    ``dense_100099``). Capping the speed on the new arc is not enough: from 2 m/s at 3 m/s^2 the robot needs
    0.67 m to stop, the right arc has about 0.3 m. The monitor keeps the turn to the sharpest arc it can still
    stop on (here a gentler right turn); from rest, or where the commanded arc is long enough, the command's
    turn stands."""
    zones = CollisionZones(0.3, 0.05, 0.05, 1.0, math.pi / 2, 1, StoppingBound(3.0, 0.0))
    cylinder = 0.075 * np.column_stack([np.cos(np.linspace(0, 2 * np.pi, 24)), np.sin(np.linspace(0, 2 * np.pi, 24))])
    points = np.vstack([cylinder + [0.8, -0.5], cylinder + [0.8, 0.55]])   # a gap of about 0.9 m ahead
    v, omega, state = limit_twist(2.0, -3.0, points, zones, current_twist=(2.0, 0.0))
    assert state == APPROACH and -3.0 < omega <= 0.0
    assert free_distance_m(points, zones.stop_radius_m, 2.0, omega) >= 2.0 ** 2 / (2 * 3.0)
    assert free_distance_m(points, zones.stop_radius_m, 2.0, -3.0) < 2.0 ** 2 / (2 * 3.0)   # the command's arc
    assert limit_twist(2.0, -3.0, points, zones)[1] == -3.0                                 # from rest
    assert limit_twist(2.0, -0.2, points, zones, current_twist=(2.0, 0.0))[1] == -0.2        # a stoppable turn
