"""Force -> unicycle twist: heading P control, turn in place, V_rob * cos(err), limits, stop."""
import math

import numpy as np
import pytest

from iapf_planner.potential.twist_control import SpeedRegulation, TwistController, regulated_speed


def controller():
    return TwistController(speed_mps=0.2, heading_gain=2.0, turn_in_place_rad=1.0, max_turn_rate_radps=1.5,
                           max_linear_accel_mps2=1.0, max_angular_accel_radps2=6.0, period_s=0.1)


def settled(force, yaw, steps=20):
    c = controller()
    for _ in range(steps):
        command = c.follow(np.asarray(force, float), yaw)
    return command


def test_aligned_force_drives_at_robot_speed():
    v, omega = settled([300.0, 0.0], 0.0)
    assert v == pytest.approx(0.2) and omega == pytest.approx(0.0)


def test_small_heading_error_slows_by_cosine_and_turns_toward_the_force():
    v, omega = settled([math.cos(0.4), math.sin(0.4)], 0.0)
    assert v == pytest.approx(0.2 * math.cos(0.4)) and omega == pytest.approx(0.8)


def test_large_heading_error_turns_in_place_at_the_rate_limit():
    v, omega = settled([-1.0, -0.1], 0.0)
    assert v == 0.0 and omega == pytest.approx(-1.5)


def test_acceleration_limits_apply():
    c = controller()
    v, omega = c.follow(np.array([0.0, 1.0]), 0.0)
    assert v == 0.0 and omega == pytest.approx(0.6)
    v, _ = controller().follow(np.array([1.0, 0.0]), 0.0)
    assert v == pytest.approx(0.1)


def test_zero_force_and_stop_decelerate_to_rest():
    c = controller()
    for _ in range(5):
        c.follow(np.array([1.0, 0.0]), 0.0)
    assert c.follow(np.zeros(2), 0.0)[0] == pytest.approx(0.1)
    assert c.stop() == (0.0, 0.0)


REGULATION = SpeedRegulation(min_speed_mps=0.2, proximity_slowdown_m=0.5, max_lateral_accel_mps2=1.0,
                             approach_decel_mps2=0.5)


@pytest.mark.parametrize("omega, clearance_m, goal_m, expected", [
    (0.0, math.inf, math.inf, 2.0),              # open space: the cruise speed
    (1.0, math.inf, math.inf, 1.0),              # curvature: v |omega| <= 1 m/s^2
    (0.0, 0.25, math.inf, 1.0),                  # proximity: half the slowdown clearance, half the speed
    (0.0, math.inf, 1.0, 1.0),                   # approach: sqrt(2 * 0.5 * 1)
    (0.0, 0.01, math.inf, 0.2),                  # the floor
    (0.0, -0.1, 0.0, 0.2),                       # even touching: the floor (the stopping bound acts after)
])
def test_regulated_speed_slows_for_curvature_proximity_and_the_goal(omega, clearance_m, goal_m, expected):
    assert regulated_speed(2.0, omega, clearance_m, goal_m, REGULATION) == pytest.approx(expected)


def test_regulated_controller_cruises_in_the_open_and_brakes_at_its_braking_limit():
    c = TwistController(2.0, 2.0, 1.0, 3.0, max_linear_accel_mps2=2.0, max_angular_accel_radps2=8.0, period_s=0.1,
                        max_linear_decel_mps2=3.0, regulation=REGULATION)
    for _ in range(20):
        v, _ = c.follow(np.array([1.0, 0.0]), 0.0)
    assert v == pytest.approx(2.0)
    v, _ = c.follow(np.array([1.0, 0.0]), 0.0, clearance_m=0.05)
    assert v == pytest.approx(2.0 - 0.3)  # braking 3 m/s^2 for 0.1 s toward 0.2 m/s
    assert c.follow(np.array([1.0, 0.0]), 0.0, goal_distance_m=0.0)[0] == pytest.approx(1.4)
