import math

import numpy as np
import pytest

from sim_world.motion import BackAndForthMotion, CircleMotion, LinearMotion, StaticMotion
from sim_world.robot import RobotLimits, RobotState, UnicycleRobot


def test_static_and_linear_motion():
    np.testing.assert_allclose(StaticMotion([1.0, 2.0]).position(5.0), [1.0, 2.0])
    linear = LinearMotion([1.0, 2.0], [0.1, -0.2])
    np.testing.assert_allclose(linear.position(10.0), [2.0, 0.0])
    np.testing.assert_allclose(linear.velocity(3.0), [0.1, -0.2])
    np.testing.assert_allclose(linear.acceleration(3.0), [0.0, 0.0])
    np.testing.assert_allclose(linear.position(np.array([0.0, 10.0])), [[1.0, 2.0], [2.0, 0.0]])


def test_back_and_forth_reverses_at_the_ends():
    walk = BackAndForthMotion([0.0, 0.0], [3.0, 0.0], 0.3)  # 10 s out, 10 s back
    assert walk.period_s == pytest.approx(20.0)
    np.testing.assert_allclose(walk.position(5.0), [1.5, 0.0])
    np.testing.assert_allclose(walk.position(10.0), [3.0, 0.0])
    np.testing.assert_allclose(walk.position(15.0), [1.5, 0.0])
    np.testing.assert_allclose(walk.position(20.0), [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(walk.position(25.0), [1.5, 0.0])
    np.testing.assert_allclose(walk.velocity(5.0), [0.3, 0.0])
    np.testing.assert_allclose(walk.velocity(15.0), [-0.3, 0.0])
    np.testing.assert_allclose(walk.velocity(25.0), [0.3, 0.0])
    np.testing.assert_allclose(walk.acceleration(15.0), [0.0, 0.0])


def test_back_and_forth_phase_shifts_the_walk_in_time_exactly():
    walk = BackAndForthMotion([0.0, 0.0], [4.0, 0.0], 2.0, phase_s=1.5)  # 2 s out, 2 s back, 1.5 s in
    assert walk.period_s == 4.0
    assert walk.position(0.0).tolist() == [3.0, 0.0] and walk.velocity(0.0).tolist() == [2.0, 0.0]
    assert walk.position(0.5).tolist() == [4.0, 0.0] and walk.velocity(0.5).tolist() == [-2.0, 0.0]
    assert walk.position(1.5).tolist() == [2.0, 0.0] and walk.velocity(1.5).tolist() == [-2.0, 0.0]
    assert walk.position(2.5).tolist() == [0.0, 0.0] and walk.velocity(2.5).tolist() == [2.0, 0.0]
    half = BackAndForthMotion([0.0, 0.0], [4.0, 0.0], 2.0, phase_s=2.0)
    assert half.position(0.0).tolist() == [4.0, 0.0] and half.velocity(0.0).tolist() == [-2.0, 0.0]
    unshifted = BackAndForthMotion([1.0, 1.0], [4.0, 5.0], 0.7)
    shifted = BackAndForthMotion([1.0, 1.0], [4.0, 5.0], 0.7, phase_s=3.3)
    times = np.array([0.0, 0.3, 3.1, 7.9, 11.2, 16.0])
    assert np.array_equal(shifted.position(times), unshifted.position(times + 3.3))
    assert np.array_equal(shifted.velocity(times), unshifted.velocity(times + 3.3))
    assert np.array_equal(BackAndForthMotion([1.0, 1.0], [4.0, 5.0], 0.7, phase_s=0.0).position(times),
                          unshifted.position(times))
    with pytest.raises(ValueError, match="phase_s"):
        BackAndForthMotion([0, 0], [1, 0], 1.0, phase_s=math.inf)


def test_back_and_forth_velocity_is_the_derivative_of_position():
    walk = BackAndForthMotion([1.0, 1.0], [4.0, 5.0], 0.7)
    times = np.array([0.3, 3.1, 7.9, 11.2, 16.0])
    numeric = (walk.position(times + 1e-6) - walk.position(times - 1e-6)) / 2e-6
    np.testing.assert_allclose(walk.velocity(times), numeric, atol=1e-6)


def test_circle_goes_counterclockwise_round_the_centre_at_constant_speed():
    loop = CircleMotion([3.0, 1.0], [1.0, 1.0], 0.5)  # radius 2 m: a quarter (pi m) in 2 pi s
    assert loop.radius_m == pytest.approx(2.0)
    np.testing.assert_allclose(loop.position(0.0), [3.0, 1.0])
    np.testing.assert_allclose(loop.position(2.0 * math.pi), [1.0, 3.0], atol=1e-12)
    np.testing.assert_allclose(loop.velocity(0.0), [0.0, 0.5], atol=1e-12)
    times = np.array([0.0, 1.7, 4.4, 9.9, 30.0])
    np.testing.assert_allclose(np.hypot(*(loop.position(times) - [1.0, 1.0]).T), 2.0)
    numeric_velocity = (loop.position(times + 1e-6) - loop.position(times - 1e-6)) / 2e-6
    np.testing.assert_allclose(loop.velocity(times), numeric_velocity, atol=1e-6)
    numeric_acceleration = (loop.velocity(times + 1e-6) - loop.velocity(times - 1e-6)) / 2e-6
    np.testing.assert_allclose(loop.acceleration(times), numeric_acceleration, atol=1e-6)
    np.testing.assert_allclose(np.hypot(*loop.acceleration(times).T), 0.5 ** 2 / 2.0)


def test_motion_rejects_bad_values():
    with pytest.raises(ValueError, match="speed_mps"):
        BackAndForthMotion([0, 0], [1, 0], 0.0)
    with pytest.raises(ValueError, match="distinct"):
        BackAndForthMotion([0, 0], [0, 0], 1.0)
    with pytest.raises(ValueError, match="finite"):
        LinearMotion([0, 0], [1, 0]).position(float("nan"))
    with pytest.raises(ValueError, match="off the centre"):
        CircleMotion([1, 1], [1, 1], 0.5)
    with pytest.raises(ValueError, match="speed_mps"):
        CircleMotion([1, 0], [0, 0], -0.5)


def _robot(**limits):
    return UnicycleRobot(0.5, RobotLimits(**{"max_accel_mps2": 100.0, "max_angular_accel_radps2": 100.0,
                                              **limits}), RobotState(0.0, 0.0, 0.0))


def test_straight_line():
    robot = _robot()
    for _ in range(10):
        robot.step(0.5, 0.0, 0.1)
    assert robot.state.x_m == pytest.approx(0.5)
    assert robot.state.y_m == pytest.approx(0.0)
    assert robot.state.yaw_rad == pytest.approx(0.0)


def test_arc_has_radius_v_over_omega():
    robot = _robot()
    points = []
    for _ in range(50):
        robot.step(0.4, 0.5, 0.1)
        points.append(robot.state.xy)
    # Centre of the turning circle is (0, v/omega) = (0, 0.8) for a start at the origin heading +x.
    np.testing.assert_allclose(np.hypot(*(np.array(points) - [0.0, 0.8]).T), 0.8, atol=1e-9)
    assert robot.state.yaw_rad == pytest.approx(2.5, abs=1e-9)


def test_speed_and_turn_rate_saturate():
    robot = _robot(max_speed_mps=0.5, max_turn_rate_radps=1.0)
    state = robot.step(3.0, -4.0, 0.1)
    assert state.v_mps == pytest.approx(0.5)
    assert state.omega_radps == pytest.approx(-1.0)


def test_acceleration_limits():
    robot = UnicycleRobot(0.5, RobotLimits(max_accel_mps2=1.0, max_angular_accel_radps2=2.0),
                          RobotState(0.0, 0.0, 0.0))
    state = robot.step(1.0, 1.0, 0.1)
    assert state.v_mps == pytest.approx(0.1)
    assert state.omega_radps == pytest.approx(0.2)
    assert state.accel_mps2 == pytest.approx(1.0)
    for _ in range(20):
        state = robot.step(1.0, 1.0, 0.1)
    assert state.v_mps == pytest.approx(1.0)


def test_robot_rejects_non_finite_commands():
    with pytest.raises(ValueError, match="finite"):
        _robot().step(float("nan"), 0.0, 0.1)
    with pytest.raises(ValueError, match="dt_s"):
        _robot().step(0.1, 0.0, 0.0)


@pytest.mark.parametrize("motion", [StaticMotion([1.0, 2.0]), LinearMotion([1.0, 2.0], [0.3, -0.1]),
                                    BackAndForthMotion([0.0, 0.0], [3.0, 4.0], 0.7),
                                    CircleMotion([2.0, 0.0], [0.0, 0.0], 0.4)])
def test_a_float_time_gives_the_same_values_as_an_array_of_times(motion):
    times = np.array([0.0, 0.05, 3.3, 7.1428, 12.0])
    for method in (motion.position, motion.velocity, motion.acceleration):
        by_float = np.array([method(float(t)) for t in times])
        assert by_float.shape == (len(times), 2)
        np.testing.assert_array_equal(by_float, method(times))
    with pytest.raises(ValueError):
        motion.position(float("nan"))
