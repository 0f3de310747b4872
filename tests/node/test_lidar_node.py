"""lidar_sim in-process: /clock and /sim/ground_truth in, /scan out (length, ranges to a wall, stamps, frame)."""
import math

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan

from iapf_common.parameters import ParameterError
from uwb_lidar_sim.lidar_node import LidarSimNode

pytestmark = pytest.mark.ros

SCENARIO = """
name: lidar_wall
timeout_s: 10.0
robot: {start: [3.0, 12.0, 0.0], radius_m: 0.3}
world:
  bounds: {x_m: [0.0, 15.5], y_m: [0.0, 25.0]}
  static_obstacles:
    - {type: wall, points: [[5.0, 0.0], [5.0, 25.0]]}
  moving_obstacles:
    - {name: cart, radius_m: 0.5, position: [3.0, 17.0], motion: {type: linear, velocity_mps: [0.0, -1.0]}}
  goal: {position: [1.0, 1.0]}
"""


@pytest.fixture
def scenario_file(tmp_path):
    path = tmp_path / "lidar_wall.yaml"
    path.write_text(SCENARIO)
    return str(path)


def time_msg(t_s):
    seconds = int(math.floor(t_s))
    return seconds, int(round((t_s - seconds) * 1e9))


def ground_truth(t_s, x_m, y_m, yaw_rad):
    message = Odometry()
    message.header.stamp.sec, message.header.stamp.nanosec = time_msg(t_s)
    message.header.frame_id, message.child_frame_id = "map", "base_link"
    message.pose.pose.position.x, message.pose.pose.position.y = x_m, y_m
    message.pose.pose.orientation.z, message.pose.pose.orientation.w = math.sin(yaw_rad / 2), math.cos(yaw_rad / 2)
    return message


def make_lidar(ros_context, **overrides):
    parameters = [Parameter("use_sim_time", value=True)] + [Parameter(k, value=v) for k, v in overrides.items()]
    return LidarSimNode(context=ros_context, parameter_overrides=parameters)


def run_sim(executor, probe, until_s, pose, scans, start_s=1.0, step_s=0.05, min_scans=3):
    clock_pub = probe.create_publisher(Clock, "/clock", 10)
    truth_pub = probe.create_publisher(Odometry, "/sim/ground_truth", 10)
    t_s = start_s
    while t_s <= until_s and len(scans) < min_scans:
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = time_msg(t_s)
        clock_pub.publish(clock)
        truth_pub.publish(ground_truth(t_s, *pose))
        for _ in range(5):
            executor.spin_once(timeout_sec=0.02)
        t_s = round(t_s + step_s, 9)


def test_scan_sees_the_wall_with_sim_stamps_and_metadata(ros_context, executor, scenario_file):
    lidar = make_lidar(ros_context, scenario=scenario_file, range_noise_fraction=0.01, seed=3)
    probe = Node("lidar_probe", context=ros_context)
    scans = []
    probe.create_subscription(LaserScan, "/scan", scans.append, 10)
    executor.add_node(lidar)
    executor.add_node(probe)
    run_sim(executor, probe, until_s=20.0, pose=(3.0, 12.0, 0.0), scans=scans)
    assert len(scans) >= 3
    scan = scans[-1]
    assert scan.header.frame_id == "laser"
    assert len(scan.ranges) == 360
    assert scan.angle_min == pytest.approx(-math.pi)
    assert scan.angle_increment == pytest.approx(math.radians(1.0))
    assert scan.angle_max == pytest.approx(scan.angle_min + 359 * scan.angle_increment)
    assert scan.scan_time == pytest.approx(1.0 / 6.0)
    assert (scan.range_min, scan.range_max) == (pytest.approx(0.15), pytest.approx(5.0))
    ranges = np.array(scan.ranges)
    forward = int(round((0.0 - scan.angle_min) / scan.angle_increment))
    assert ranges[forward] == pytest.approx(2.0, abs=0.08)
    at_40_deg = forward + 40
    assert ranges[at_40_deg] == pytest.approx(2.0 / math.cos(math.radians(40.0)), abs=0.1)
    assert ranges[forward + 180 - 360] == math.inf  # backwards: nothing within 5 m
    stamps_s = np.array([s.header.stamp.sec + 1e-9 * s.header.stamp.nanosec for s in scans])
    # Stamps are sim times the test published on /clock (0.05 s grid); the timer fires every 1/6 s of them.
    np.testing.assert_allclose(stamps_s / 0.05, np.round(stamps_s / 0.05), atol=1e-6)
    assert np.all(np.abs(np.diff(stamps_s) - 1.0 / 6.0) <= 0.05 + 1e-9)
    assert np.all(stamps_s >= 1.0) and np.all(stamps_s <= 20.0)


def test_moving_obstacle_and_moving_robot_are_scanned_at_the_stamp_time(ros_context, executor, scenario_file):
    """The cart's near side is at y = 16.5 - t; the robot, at x = 3 m with ground truth stamped on the 0.05 s
    grid, drives +y at 0.4 m/s, so the range at +90 degrees is 16.5 - t - (12 + 0.4 (t - 1))."""
    lidar = make_lidar(ros_context, scenario=scenario_file, range_noise_fraction=0.0)
    probe = Node("lidar_probe_moving", context=ros_context)
    scans = []
    probe.create_subscription(LaserScan, "/scan", scans.append, 10)
    executor.add_node(lidar)
    executor.add_node(probe)
    clock_pub = probe.create_publisher(Clock, "/clock", 10)
    truth_pub = probe.create_publisher(Odometry, "/sim/ground_truth", 10)
    for step in range(40):
        t_s = 1.0 + 0.05 * step
        truth = ground_truth(t_s - 0.05, 3.0, 12.0 + 0.4 * (t_s - 0.05 - 1.0), math.pi / 2)
        truth.twist.twist.linear.x = 0.4  # body frame: forward = +y here; the node extrapolates 0.05 s
        truth_pub.publish(truth)
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = time_msg(t_s)
        clock_pub.publish(clock)
        for _ in range(5):
            executor.spin_once(timeout_sec=0.02)
    assert len(scans) >= 5
    for scan in scans:
        t_s = scan.header.stamp.sec + 1e-9 * scan.header.stamp.nanosec
        beam = int(round((0.0 - scan.angle_min) / scan.angle_increment))  # robot faces +y: laser 0 deg is +y
        assert scan.ranges[beam] == pytest.approx(16.5 - t_s - (12.0 + 0.4 * (t_s - 1.0)), abs=1e-3)


def test_no_scan_without_ground_truth(ros_context, executor, scenario_file):
    lidar = make_lidar(ros_context, scenario=scenario_file)
    probe = Node("lidar_probe_quiet", context=ros_context)
    scans = []
    probe.create_subscription(LaserScan, "/scan", scans.append, 10)
    clock_pub = probe.create_publisher(Clock, "/clock", 10)
    executor.add_node(lidar)
    executor.add_node(probe)
    for step in range(30):
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = time_msg(1.0 + 0.1 * step)
        clock_pub.publish(clock)
        executor.spin_once(timeout_sec=0.02)
    assert scans == []


def test_bad_parameters_refuse_construction(ros_context, scenario_file):
    with pytest.raises(ParameterError, match="range_min_m .* must be smaller than range_max_m"):
        make_lidar(ros_context, scenario=scenario_file, range_min_m=6.0, range_max_m=5.0)
    with pytest.raises(ParameterError, match="scenario: .*no_such_world"):
        make_lidar(ros_context, scenario="no_such_world")


def test_parameters_are_fixed_after_start(ros_context, scenario_file):
    lidar = make_lidar(ros_context, scenario=scenario_file)
    result = lidar.set_parameters([Parameter("rate_hz", value=1.0)])[0]
    assert not result.successful
    assert lidar.get_parameter("rate_hz").value == 6.0
    assert "REP-117" in lidar.describe_parameter("range_max_m").description
    lidar.destroy_node()


@pytest.mark.parametrize("bad_field", ["pose", "twist"])
def test_a_non_finite_ground_truth_gives_no_scan_then_scanning_resumes_on_a_valid_one(ros_context, executor,
                                                                                      scenario_file, bad_field):
    """Ground truth with NaN in its pose (or its twist, which the lidar extrapolates by): no scan and no crash
    of the timer; the first valid ground truth brings the scans back, with the wall 2 m ahead."""
    lidar = make_lidar(ros_context, scenario=scenario_file, range_noise_fraction=0.0)
    probe = Node("lidar_probe_nan", context=ros_context)
    scans = []
    probe.create_subscription(LaserScan, "/scan", scans.append, 10)
    clock_pub = probe.create_publisher(Clock, "/clock", 10)
    truth_pub = probe.create_publisher(Odometry, "/sim/ground_truth", 10)
    executor.add_node(lidar)
    executor.add_node(probe)
    valid_from_s = 2.0
    for step in range(40):  # 1 s .. 2.95 s of sim time: 1 s of bad ground truth (6 lidar ticks), then 1 s valid
        t_s = round(1.0 + 0.05 * step, 9)
        truth = ground_truth(t_s, 3.0, 12.0, 0.0)
        if t_s < valid_from_s:
            if bad_field == "pose":
                truth.pose.pose.position.x = math.nan
            else:
                truth.twist.twist.linear.x = math.nan
        truth_pub.publish(truth)
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = time_msg(t_s)
        clock_pub.publish(clock)
        for _ in range(5):
            executor.spin_once(timeout_sec=0.02)
    stamps_s = [s.header.stamp.sec + 1e-9 * s.header.stamp.nanosec for s in scans]
    assert len(scans) >= 3, stamps_s  # about 6 ticks in the valid second
    assert min(stamps_s) >= valid_from_s - 1e-9, stamps_s
    forward = int(round((0.0 - scans[-1].angle_min) / scans[-1].angle_increment))
    assert all(s.ranges[forward] == pytest.approx(2.0, abs=1e-3) for s in scans)
